"""Notes on a law that is accepted but probably not what its author meant (docs/laws.md,
"Notes"): a parameter that enters none of the derived equations, and a declared period
that is not the smallest one. Each note is one line starting with the file and the key;
``sleigh derive`` and ``sleigh generate`` print them on stderr.

The period is decided exactly: every function of time of the law (the positions ρ, the
rotors' centres and the bodies' positions, the rates of their angles) is written in
z = exp(2πi t/T) for the declared period T; when each is a rational function of z, the
smallest common period is T/q with q the greatest common divisor of the exponents of z
(for R(z) = z^a N(z)/D(z), N and D without the factor z, R(ωz) = R(z) exactly when ω^q = 1
for q = gcd(a, the exponents of N and D)). A function that is not rational in z is
tested for the half, third, fifth and seventh of the period only.
"""

from __future__ import annotations

from math import gcd

import sympy as sp

from derive.law.format import Law
from derive.law.names import path_text
from derive.law.symbols import t
from derive.mechanics.model import Model

#: the fractions of the period tested for a function of time not rational in exp(2πi t/T)
_FALLBACK_PRIMES = (2, 3, 5, 7)


def unused_parameters(model: Model) -> list[str]:
    """The free parameters of the law (declaration order) that appear in none of the
    derived equations of the dimensional form: the right-hand sides, the velocities and
    the configuration equations and the actuators other than the prescribed angles (a
    rotor's motor torque uses its inertia), e.g. a rotor's constant phase offset, since only
    its rate enters."""
    system = model.dimensional
    used = set()
    # the prescribed angles themselves are shown, not used: a constant offset stays unused
    actuators = [e for name, e in getattr(system, "actuators", ()) if not name.endswith(".angle")]
    for e in (*system.rhs, *system.velocities.values(), *system.configuration, *actuators):
        used |= sp.sympify(e).free_symbols
    return [p.name for p in model.law.parameters if p.symbol is not None and p.symbol not in used]


def functions_of_time(law: Law) -> list[tuple[str, sp.Expr]]:
    """Every prescribed function of time of ``law`` that the period must repeat, with the
    key it comes from."""
    out = []
    for i, p in enumerate(law.points):
        out += [(f"[[points]][{i}] rho[{j}]", r) for j, r in enumerate(p.rho)]
    for key, parts in (("rotors", law.rotors), ("bodies", law.bodies)):
        what = "center" if key == "rotors" else "position"
        for i, b in enumerate(parts):
            out += [(f"[[{key}]][{i}] {what}[{j}]", r) for j, r in enumerate(b.position)]
            out.append((f"[[{key}]][{i}] angle (its rate)", sp.diff(b.angle, t)))
    return [(w, e) for w, e in out if t in e.free_symbols]


def _harmonic(term: sp.Expr, s: sp.Symbol) -> int | None:
    """n when ``term`` is a factor free of s times sin or cos of n*s + (free of s), n an
    integer; None otherwise."""
    atoms = [f for f in sp.Mul.make_args(term) if s in f.free_symbols]
    if len(atoms) != 1 or not isinstance(atoms[0], (sp.sin, sp.cos)):
        return None
    arg = sp.expand(atoms[0].args[0])
    n = arg.coeff(s)
    if not n.is_Integer or s in (arg - n * s).free_symbols:
        return None
    return abs(int(n))


def _trig_polynomial_gcd(f: sp.Expr, s: sp.Symbol) -> int | None:
    """For a sum of harmonics (each term a constant times sin or cos of n*s + phase), the
    gcd of the n whose terms do not cancel; None for anything else. The fast case of
    :func:`_exponent_gcd`: a sum of many harmonics is not rewritten as a whole."""
    groups: dict[int, list] = {}
    for term in sp.Add.make_args(f):
        if s not in term.free_symbols:
            continue
        n = _harmonic(term, s)
        if n is None:
            return None
        groups.setdefault(n, []).append(term)
    q = 0
    for n, terms in groups.items():
        if len(terms) > 1 and sp.expand(sp.Add(*terms).rewrite(sp.exp)) == 0:
            continue          # the terms of this harmonic cancel
        q = gcd(q, n)
    return q


def _exponent_gcd(e: sp.Expr, period: sp.Expr) -> int | None:
    """q such that the smallest period of ``e`` (a function of t with period ``period``)
    is period/q, when ``e`` is a rational function of z = exp(2πi t/period); None when it
    is not (0 for a constant)."""
    z = sp.Dummy("z")
    s = sp.Dummy("s", real=True)       # t = period*s/(2π): z = exp(i s)
    f = sp.expand(e.subs(t, period * s / (2 * sp.pi)), trig=False)
    fast = _trig_polynomial_gcd(f, s)
    if fast is not None:
        return fast
    f = f.rewrite(sp.exp)
    f = sp.expand(sp.powsimp(sp.expand(f), combine="exp"))

    def to_z(ex):
        arg = sp.expand(ex.args[0])
        a = sp.expand(arg.coeff(s))
        rest = sp.expand(arg - a * s)
        if s in rest.free_symbols:
            raise ValueError
        n = sp.nsimplify(a / sp.I)
        if not (n.is_Integer and sp.expand(a - n * sp.I) == 0):
            raise ValueError
        return z**int(n) * sp.exp(rest)

    try:
        g = f.replace(lambda x: isinstance(x, sp.exp) and s in x.free_symbols, to_z)
    except ValueError:
        return None
    if s in g.free_symbols:
        return None
    num, den = sp.fraction(sp.cancel(sp.together(g)))
    if num == 0:
        return 0
    q, a = 0, 0
    try:
        for part in (num, den):
            poly = sp.Poly(sp.expand(part), z)
            exps = [m[0] for m, c in zip(poly.monoms(), poly.coeffs(), strict=True) if sp.expand(c) != 0]
            if not exps:
                continue
            low = min(exps)
            for x in exps:
                q = gcd(q, x - low)
            if part is num:
                a = low
            else:
                q = gcd(q, a - low)
    except sp.PolynomialError:
        return None
    return q


def smaller_period(law: Law) -> tuple[sp.Expr, bool] | None:
    """A period of every function of time of ``law`` smaller than the declared one, and
    whether it is shown to be the smallest; None when the declared period is the smallest
    (or the law declares none, or has no function of time)."""
    if law.period is None:
        return None
    from derive.algebra.zero import is_zero

    funcs = [e for _w, e in functions_of_time(law)]
    if not funcs:
        return None
    q, exact = 0, True
    for e in funcs:
        qe = _exponent_gcd(e, law.period)
        if qe is None:
            exact = False
            continue
        q = gcd(q, qe)
    if exact:
        return (sp.simplify(law.period / q), True) if q > 1 else None
    # some function is not rational in z: only small fractions of the period, tested
    # (a difference seen at a point, to 30 digits, rules a shift out without a proof)
    point = {s: sp.Rational(7 + 3 * i, 11) for i, s in enumerate(sorted(
        {x for e in funcs for x in e.free_symbols}, key=str))}
    for p in _FALLBACK_PRIMES:
        if q and q % p:
            continue      # the rational functions already exclude period/p
        shift = law.period / p
        diffs = [e.subs(t, t + shift) - e for e in funcs]
        if any(abs(sp.N(d.xreplace(point), 30)) > 1e-12 for d in diffs):
            continue
        if all(is_zero(sp.expand(d)) for d in diffs):
            return sp.simplify(shift), False
    return None


def law_notes(law: Law, model: Model | None = None) -> list[str]:
    """The notes on ``law`` (one line each, starting with the file); ``model`` is its
    derived Model (derive.derive), needed for the unused parameters."""
    notes = []
    if model is not None:
        for name in unused_parameters(model):
            notes.append(f"{path_text(law.path)}: [parameters] {name}: enters none of the derived "
                         "equations (motion, velocities, configuration, motor torques), e.g. a "
                         "constant angle offset, since only the rates of angles enter; remove "
                         "it or check the law")
    found = smaller_period(law)
    if found is not None:
        shorter, smallest = found
        what = "the smallest period" if smallest else "a period"
        notes.append(f"{path_text(law.path)}: [law] period: {sp.sstr(law.period)} is not the smallest "
                     f"period; {sp.sstr(shorter)} is {what} of every function of time of the "
                     "law")
    return notes


__all__ = ["functions_of_time", "law_notes", "smaller_period", "unused_parameters"]
