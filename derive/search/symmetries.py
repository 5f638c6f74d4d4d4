"""Discrete symmetries: sign changes of the state and t -> +-t + {0, half a period}
(optionally with sign changes of named parameters). Each candidate is first evaluated at a
random point (the right-hand side compiled once, 50 digits), which rejects almost all of
them; the rest are checked at a second point with 30 digits and decided by the exact zero
test.
"""

from __future__ import annotations

import itertools
import random

import sympy as sp

from derive.algebra.zero import is_zero
from derive.mechanics.model import System
from derive.search.coefficients import Finding


def _clearly_nonzero(e, symbols, rng) -> bool:
    """True when ``e`` at a random point is far from 0 (30 significant digits): then it is
    not identically zero. False proves nothing."""
    vals = {s: sp.Rational(rng.randint(3, 40), rng.randint(7, 23)) *
            (-1 if (not s.is_positive and rng.random() < 0.5) else 1) for s in symbols}
    try:
        v = sp.N(e.xreplace(vals), 30)
    except (TypeError, ValueError, ZeroDivisionError):
        return False
    if not v.is_number or v.has(sp.zoo, sp.nan, sp.oo):
        return False
    try:
        return abs(v) > 1e-12
    except TypeError:
        return False


class _Screen:
    """The right-hand side compiled once (lambdify, mpmath at 50 digits) and evaluated at
    one random rational point and at its images under each candidate map: a candidate
    whose two sides differ there by more than the rounding of 50 digits can allow is not a
    symmetry. ``rejects`` is False (the exact test decides) when the point is a pole or the
    right-hand side cannot be compiled."""

    DIGITS = 50
    #: a difference above this times (1 + |sides|) rejects a candidate (50-digit rounding is
    #: 25 orders of magnitude below it)
    RELATIVE = sp.Rational(1, 10**25)

    def __init__(self, system: System, syms, rng):
        import mpmath

        self.mp = mpmath
        self.args = [*system.state, system.time, *system.parameters]
        self.vals = {s: sp.Rational(rng.randint(3, 40), rng.randint(7, 23)) *
                     (-1 if (not s.is_positive and rng.random() < 0.5) else 1) for s in syms}
        try:
            self.fn = sp.lambdify(self.args, list(system.rhs), modules="mpmath")
            self.base = self._at({})
        except Exception:  # noqa: BLE001  (no screen: every candidate goes to the exact test)
            self.fn = self.base = None

    def _at(self, sub: dict):
        with self.mp.workdps(self.DIGITS):
            point = [self.mp.mpf(sp.N(sp.sympify(sub.get(a, a)).xreplace(self.vals),
                                      self.DIGITS + 10)) for a in self.args]
            return [self.mp.mpmathify(v) for v in self.fn(*point)]

    def rejects(self, ssigns, tsign, sub) -> bool:
        if self.fn is None:
            return False
        try:
            image = self._at(sub)
        except Exception:  # noqa: BLE001  (a pole or a domain error: decide exactly)
            return False
        with self.mp.workdps(self.DIGITS):
            tol = self.mp.mpf(self.RELATIVE.p) / self.RELATIVE.q
            for s, a, b in zip(ssigns, self.base, image, strict=True):
                d = abs(s * a / tsign - b)
                if d > tol * (1 + abs(a) + abs(b)):
                    return True
        return False


def symmetries(system: System, *, flips=()) -> list[Finding]:
    """Maps Z_i -> +-Z_i, t -> +-t + {0, period/2} (and p -> -p for the parameters in
    ``flips``) that carry solutions to solutions, other than the identity."""
    state, time = system.state, system.time
    half = system.period / 2 if system.period is not None else None
    shifts = [sp.Integer(0)] + ([half] if half is not None else [])
    out = []
    rng = random.Random(5)
    syms = sorted(set(state) | {time} | set(system.parameters), key=str)
    screen = _Screen(system, syms, rng)
    for ssigns in itertools.product((1, -1), repeat=len(state)):
        for tsign in (1, -1):
            for shift in shifts:
                for psigns in itertools.product((1, -1), repeat=len(flips)):
                    if all(s == 1 for s in ssigns) and tsign == 1 and shift == 0 and \
                            all(p == 1 for p in psigns):
                        continue
                    amap = {z: s * z for z, s in zip(state, ssigns, strict=True)}
                    pmap = {p: s * p for p, s in zip(flips, psigns, strict=True)}
                    tmap = tsign * time + shift
                    sub = {**amap, time: tmap, **pmap}
                    if screen.rejects(ssigns, tsign, sub):
                        continue
                    ok = True
                    diffs = [s * f / tsign - f.xreplace(sub)
                             for s, f in zip(ssigns, system.rhs, strict=True)]
                    if any(_clearly_nonzero(d, syms, rng) for d in diffs):
                        continue
                    for d in diffs:
                        if not is_zero(d, numeric_fallback=False):
                            ok = False
                            break
                    if ok:
                        mapping = tuple((str(k), sp.sstr(v)) for k, v in sub.items() if k != v)
                        desc = ", ".join(f"{k} -> {v}" for k, v in mapping)
                        out.append(Finding("symmetry", system.form, None, (), desc, mapping))
    return out
