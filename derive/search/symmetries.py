"""Discrete symmetries: sign changes of the state and t -> +-t + {0, half a period}
(optionally with sign changes of named parameters). Each candidate is first evaluated at a
random point with 30 digits, which rejects almost all of them; the rest are decided by the
exact zero test.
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


def symmetries(system: System, *, flips=()) -> list[Finding]:
    """Maps Z_i -> +-Z_i, t -> +-t + {0, period/2} (and p -> -p for the parameters in
    ``flips``) that carry solutions to solutions, other than the identity."""
    state, time = system.state, system.time
    half = system.period / 2 if system.period is not None else None
    shifts = [sp.Integer(0)] + ([half] if half is not None else [])
    out = []
    rng = random.Random(5)
    syms = sorted(set(state) | {time} | set(system.parameters), key=str)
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
                    ok = True
                    diffs = [s * f / tsign - f.xreplace(sub)
                             for s, f in zip(ssigns, system.rhs, strict=True)]
                    if any(_clearly_nonzero(d, syms, rng) for d in diffs):
                        continue
                    for s, f in zip(ssigns, system.rhs, strict=True):
                        if not is_zero(s * f / tsign - f.xreplace(sub), numeric_fallback=False):
                            ok = False
                            break
                    if ok:
                        mapping = tuple((str(k), sp.sstr(v)) for k, v in sub.items() if k != v)
                        desc = ", ".join(f"{k} -> {v}" for k, v in mapping)
                        out.append(Finding("symmetry", system.form, None, (), desc, mapping))
    return out


