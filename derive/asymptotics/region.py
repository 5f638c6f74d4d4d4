"""Signs for the large-speed expansion: the assumptions a form's parameters carry, the sign
of the slaving rate and of the averaged coefficient, and the region where that coefficient
is positive, as intervals of one parameter where they can be ordered (docs/asymptotics.md).

Everything here is exact or says it is not: a sign is decided by derive.algebra.signs under
the assumptions, and a factor whose sign it cannot decide stays in the stated condition.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from derive.algebra import signs
from derive.algebra.signs import NEGATIVE, POSITIVE, Relation
from derive.algebra.zero import trig_symbols


# ---------------------------------------------------------------- assumptions
def declared_relations(parameters) -> list[Relation]:
    """``p > 0`` / ``p >= 0`` / ``p < 0`` for the parameters declared positive,
    nonnegative or negative (their sympy assumptions)."""
    out = []
    for p in parameters:
        if p.is_positive:
            out.append(Relation(p, ">", sp.Integer(0)))
        elif p.is_negative:
            out.append(Relation(p, "<", sp.Integer(0)))
        elif p.is_nonnegative:
            out.append(Relation(p, ">=", sp.Integer(0)))
    return out


def form_assumptions(model, system) -> list[Relation]:
    """The bounds a form's parameters are known to obey: for the dimensional form their
    declared signs; for the dimensionless form, for each parameter ``p = e(dimensional)``
    of the law's ``[dimensionless] parameters``, ``p > 0`` (``p >= 0`` where it depends on
    a nonnegative parameter), ``p < 0`` and ``p < 1`` where derive.algebra.signs proves
    them under the declared signs (mu = m_p/m gives 0 < mu < 1, J > 0; alpha and delta
    none)."""
    if system.form == "dimensional":
        return declared_relations(system.parameters)
    dim = model.dimensional
    known = declared_relations(dim.parameters)
    strict = [Relation(r.lhs, ">" if r.op == ">=" else r.op, r.rhs) for r in known]
    weak = {r.lhs for r in known if r.op == ">="}
    values = model.reserved_values()
    out = []
    for p, definition in model.law.dimensionless.parameters:
        if p not in system.parameters:
            continue
        e = sp.sympify(definition).xreplace(values)
        if e.has(dim.time) or e.free_symbols - set(dim.parameters):
            continue
        e = sp.cancel(e)
        if _positive(e, strict, dim.parameters):
            out.append(Relation(p, ">=" if e.free_symbols & weak else ">", sp.Integer(0)))
            if _positive(1 - e, strict, dim.parameters):
                out.append(Relation(p, "<", sp.Integer(1)))
        elif _positive(-e, strict, dim.parameters):
            out.append(Relation(p, "<", sp.Integer(0)))
    return out


def _positive(e, assumptions, params) -> bool:
    try:
        return signs.positive_under(e, assumptions, params)
    except (signs.Undecided, TypeError, ValueError, sp.PolynomialError):
        return False


def charts_for(assumptions, params) -> signs.Charts:
    return signs.chart_assumptions(list(assumptions), list(params))


def charts_with(assumptions, added, params, charts) -> signs.Charts:
    """Charts of ``assumptions`` and the relations ``added`` (``f > 0`` with f any
    expression of the parameters): each added one is read as a bound on a parameter it
    holds to the first degree with a coefficient of known sign (``a*m_p + d1*m_s > 0`` as
    ``d1 > -a*m_p/m_s``)."""
    bounds = []
    for rel in added:
        g = sp.expand(rel.margin)
        for p in params:
            a = sp.diff(g, p)
            if a == 0 or a.has(p):
                continue
            s = definite_sign(a, charts)
            if s not in (POSITIVE, NEGATIVE):
                continue
            bound = sp.cancel(-(g - a * p) / a)
            trial = Relation(p, ">" if s == POSITIVE else "<", bound)
            try:
                charts_for(list(assumptions) + bounds + [trial], params)
            except signs.Undecided:
                continue
            bounds.append(trial)
            break
        else:
            raise signs.Undecided(f"cannot use {rel} as a bound on one parameter")
    return charts_for(list(assumptions) + bounds, params)


def normal_form(e: sp.Expr) -> sp.Expr:
    """A canonical form: a rational function of the sines and cosines of the base angles
    and the parameters, multiple angles expanded (sin(2*Omega*t) in sin(Omega*t) and
    cos(Omega*t), as the zero tests do: derive.algebra.zero.trig_symbols), numerator and
    denominator reduced by cos(a)**2 = 1 - sin(a)**2 for every angle a (so a zero
    coefficient becomes 0 exactly, also where it is zero only by a multiple-angle
    identity)."""
    e = sp.sympify(e)
    if e == 0:
        return sp.Integer(0)
    x, pairs, back = trig_symbols(e)
    r = sp.cancel(sp.together(x))
    num, den = sp.fraction(r)
    for S, C in pairs:
        rel = C**2 + S**2 - 1
        num = sp.rem(sp.expand(num), rel, C) if num.has(C) else num
        den = sp.rem(sp.expand(den), rel, C) if den.has(C) else den
    if num == 0:
        return sp.Integer(0)
    out = sp.cancel(num / den)
    return out.xreplace(back)


def reduced_inertia(model, system) -> sp.Expr | None:
    """I - m*c2**2, the moment of inertia about the contact point less the part the knife
    edge takes (the denominator of eq004 (1.8)): positive, since the kinetic energy is
    positive definite. In the form's own parameters and time (the dimensionless form
    keeps the scales, b and m_p for the transverse law, which are positive)."""
    e = model.I - model.m * model.c2**2
    if system.form == "dimensional":
        return e
    tau, expr = model.law.dimensionless.time
    t = model.dimensional.time
    inv = sp.solve(sp.Eq(tau, expr), t)
    if len(inv) != 1:
        return None
    return e.xreplace(system.substitution).xreplace({t: inv[0]})


def inertia_sign(f, inertia, time, charts) -> str:
    """The sign of ``f`` where ``f`` is the reduced inertia times a factor free of the
    time whose sign is known (its scales counted positive where they are declared so)."""
    if inertia is None:
        return signs.UNDECIDED
    ratio = normal_form(f / inertia)
    if ratio.has(time):
        return signs.UNDECIDED
    local = charts.copy()
    local.positives |= {s for s in ratio.free_symbols if s.is_positive}
    return definite_sign(ratio, local)


# ---------------------------------------------------------------- signs of factors
@dataclass(frozen=True)
class Factor:
    expr: sp.Expr
    power: int
    sign: str


def factor_signs(expr, charts, time=None) -> tuple[sp.Expr, list[Factor]]:
    """``expr`` factored as ``const * prod(f**power)``: the numeric constant and each
    factor with its sign under ``charts`` (over every value of ``time``)."""
    e = sp.factor(sp.cancel(sp.together(sp.sympify(expr))))
    const, factors = e.as_coeff_mul()
    out = []
    for f in factors:
        base, power = (f.base, f.exp) if f.is_Pow and f.exp.is_Integer else (f, sp.Integer(1))
        try:
            s = signs.sign_of(base, charts, time)
        except (signs.Undecided, TypeError, ValueError, sp.PolynomialError):
            s = signs.UNDECIDED
        if s == signs.UNDECIDED and base.is_Pow and base.exp.is_Rational \
                and definite_sign(base.base, charts, time) == POSITIVE:
            s = POSITIVE                       # a real root of a positive base
        elif s == signs.UNDECIDED and time is None:
            s = _root_sign(base, charts)
        out.append(Factor(base, int(power), s))
    return const, out


def _root_sign(f, charts) -> str:
    """The sign of ``A + C*sqrt(B)`` (one square root; A, B, C free of roots): that of A
    when C*sqrt(B) has A's sign, else that of A times the sign of A**2 - C**2*B."""
    roots = [z for z in f.atoms(sp.Pow) if z.exp == sp.Rational(1, 2)]
    if len(roots) != 1:
        return signs.UNDECIDED
    (r,) = roots
    e = sp.expand(f)
    C = e.coeff(r)
    A = sp.expand(e - C * r)
    if A.has(r) or C.has(r) or any(z.exp.q != 1 for z in (A + C).atoms(sp.Pow)
                                   if z.exp.is_Rational):
        return signs.UNDECIDED
    sa, sc = definite_sign(A, charts), definite_sign(C, charts)
    if sa not in (POSITIVE, NEGATIVE) or sc not in (POSITIVE, NEGATIVE):
        return signs.UNDECIDED
    if sa == sc:
        return sa
    d = definite_sign(sp.expand(A**2 - C**2 * r.base), charts)
    if d not in (POSITIVE, NEGATIVE):
        return signs.UNDECIDED
    return sa if d == POSITIVE else (NEGATIVE if sa == POSITIVE else POSITIVE)


def definite_sign(expr, charts, time=None) -> str:
    """POSITIVE / NEGATIVE when every factor of ``expr`` has a definite sign or is an even
    power of a factor free of the time (positive off the set where it vanishes), else
    ``undecided``."""
    const, factors = factor_signs(expr, charts, time)
    sign = 1 if const > 0 else -1
    for f in factors:
        if f.sign not in (POSITIVE, NEGATIVE) and f.power % 2 == 0 and not f.expr.has(time or 0):
            continue          # an even power of a parameter factor: > 0 off its zero set
        if f.sign not in (POSITIVE, NEGATIVE):
            return signs.UNDECIDED
        if f.sign == NEGATIVE and f.power % 2:
            sign = -sign
    return POSITIVE if sign > 0 else NEGATIVE


# ---------------------------------------------------------------- the region
@dataclass(frozen=True)
class Region:
    """Where the averaged coefficient ``c`` is positive: ``condition > 0`` (``condition``
    the product of the factors of ``c`` whose sign is not fixed by the assumptions, times
    the sign of the rest), and, where every such factor is of degree one in one parameter
    with a coefficient of fixed sign, the open intervals of that parameter (``parameter``,
    ``intervals``: (low, high) pairs, -oo/oo for unbounded) with ``boundary`` its roots.
    ``always`` is ``"positive"`` / ``"negative"`` when the sign does not depend on the
    parameters at all."""
    condition: sp.Expr
    always: str | None = None
    parameter: sp.Symbol | None = None
    intervals: tuple[tuple[sp.Expr, sp.Expr], ...] = ()
    boundary: tuple[sp.Expr, ...] = ()

    def text(self) -> str:
        if self.always:
            return f"c is {self.always} wherever the assumptions hold"
        cond = f"{sp.sstr(self.condition)} > 0"
        if self.parameter is None:
            return cond
        p = sp.sstr(self.parameter)
        parts = []
        for lo, hi in self.intervals:
            if lo == -sp.oo:
                parts.append(f"{p} < {sp.sstr(hi)}")
            elif hi == sp.oo:
                parts.append(f"{p} > {sp.sstr(lo)}")
            else:
                parts.append(f"{sp.sstr(lo)} < {p} < {sp.sstr(hi)}")
        if not parts:
            return f"{cond} nowhere"
        said = " or ".join(parts)
        return cond if said == cond else f"{cond}, i.e. {said}"

    def as_dict(self) -> dict:
        return {"condition": f"{sp.sstr(self.condition)} > 0" if not self.always else None,
                "always": self.always,
                "parameter": None if self.parameter is None else str(self.parameter),
                "intervals": [[sp.sstr(lo), sp.sstr(hi)] for lo, hi in self.intervals],
                "boundary": [sp.sstr(b) for b in self.boundary],
                "text": self.text()}


def positive_region(c, charts, params) -> Region:
    """The :class:`Region` where ``c`` (free of the state and the time) is > 0."""
    const, factors = factor_signs(c, charts)
    sign = 1 if const > 0 else -1
    kept = []
    for f in factors:
        if f.sign in (POSITIVE, NEGATIVE):
            if f.sign == NEGATIVE and f.power % 2:
                sign = -sign
        elif f.power % 2:
            kept.append(f.expr)
        # an even power of an undecided factor is >= 0: it only adds a zero set
    if not kept:
        return Region(sp.Integer(sign), always=POSITIVE if sign > 0 else NEGATIVE)
    condition = sign * sp.Mul(*kept)
    for p in params:
        got = _intervals(kept, sign, p, charts)
        if got is not None:
            intervals, roots = got
            return Region(condition, parameter=p, intervals=intervals, boundary=roots)
    return Region(condition)


def _intervals(kept, sign, p, charts):
    """Intervals of ``p`` where ``sign * prod(kept) > 0``, when each factor is
    ``a*p + b`` with a of fixed sign and the roots can be ordered; else None."""
    roots, lead = [], sign
    for f in kept:
        if not f.has(p):
            return None
        try:
            poly = sp.Poly(f, p)
        except sp.PolynomialError:
            return None
        if poly.degree() != 1:
            return None
        a, b = poly.all_coeffs()
        s = definite_sign(a, charts)
        if s not in (POSITIVE, NEGATIVE):
            return None
        lead *= 1 if s == POSITIVE else -1
        roots.append(sp.cancel(-b / a))
    try:
        ordered = signs.order_values(roots, charts)
    except (signs.Undecided, TypeError, ValueError):
        return None
    if len(ordered) != len(roots):   # a double root: the sign does not change there
        return None
    edges = [-sp.oo, *ordered, sp.oo]
    out = []
    for i in range(len(edges) - 1):
        above = len(ordered) - i          # roots above this interval
        if lead * (-1) ** above > 0:
            out.append((edges[i], edges[i + 1]))
    return tuple(out), tuple(ordered)


__all__ = ["Factor", "Region", "charts_for", "declared_relations", "definite_sign",
           "charts_with", "factor_signs", "form_assumptions", "inertia_sign", "normal_form",
           "positive_region", "reduced_inertia"]
