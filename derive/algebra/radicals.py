"""Exact zero tests for expressions with square roots (closed forms of averages, printed
solutions with arctan and sqrt).

Parameters are first replaced by charts in positive symbols (derive.algebra.signs), so that
``sqrt(a*b)`` splits into ``sqrt(a)*sqrt(b)``; every square root of a factored radicand
then becomes a symbol ``r`` and the expression is tested as a rational function with
trigonometric coefficients (derive.algebra.zero), reduced by ``r**2 = radicand``. A zero
result is a proof; a non-zero one is confirmed numerically before it is called non-zero.
"""

from __future__ import annotations

import random

import sympy as sp

from derive.algebra import functions
from derive.algebra.signs import Charts
from derive.algebra.zero import EXPANSION_BUDGET, numerically_zero, ops_above, plain_zero, trig_normal
from derive.algebra.zero import zero_test as _zero_test

#: functions that the exact test does not handle (besides square roots): the opaque rows
#: of the one table, derive.algebra.functions
OPAQUE = functions.OPAQUE


def _normalise_roots(expr: sp.Expr) -> sp.Expr:
    def fix(p):
        return sp.Pow(sp.factor(sp.together(p.base)), p.exp)

    return expr.replace(lambda e: e.is_Pow and e.exp.is_Rational and e.exp.q == 2
                        and not e.base.is_number, fix)


def _symbolise_roots(expr: sp.Expr):
    """Replace base**(p/2) by r**p for a symbol r per radicand; the relations r**2 = base."""
    roots = {}

    def sym(base):
        if base not in roots:
            roots[base] = sp.Dummy("r", positive=True)
        return roots[base]

    out = expr.replace(lambda e: e.is_Pow and e.exp.is_Rational and e.exp.q == 2
                       and not e.base.is_number,
                       lambda e: sym(e.base) ** (e.exp * 2))
    return out, roots


def field_element(field, e: sp.Expr):
    """``e`` as an element of the rational function field ``field`` (a sympy FracField, the
    ``.field`` of ``QQ.frac_field(...)``), equal to ``field.from_expr(e)``: each term's
    numerator and denominator are built as polynomials, the terms are brought to the least
    common denominator and the common factor is cancelled once (``from_expr`` rebuilds ``e``
    in the field node by node and cancels a GCD at every node, minutes for a large
    residual). With nested fractions, the numerator and denominator of ``sp.together(e)``
    are taken instead. Where ``e`` is not a rational function of the field's symbols it
    raises as ``from_expr`` does (``from_expr`` decides it)."""
    ring = field.ring
    groups: dict = {}
    try:
        for term in sp.Add.make_args(e):
            n, d = sp.fraction(term)
            pn, pd = ring.from_expr(n), ring.from_expr(d)
            if not pd:
                return field.from_expr(e)
            groups[pd] = groups.get(pd, ring.zero) + pn
    except (ValueError, sp.CoercionFailed, sp.PolynomialError):
        # nested fractions: one numerator and denominator of the whole
        n, d = sp.fraction(sp.together(e))
        try:
            pn, pd = ring.from_expr(n), ring.from_expr(d)
        except (ValueError, sp.CoercionFailed, sp.PolynomialError):
            return field.from_expr(e)
        if not pd:
            return field.from_expr(e)
        groups = {pd: pn}
    den = ring.one
    for d in groups:
        den = den.lcm(d)
    num = ring.zero
    for d, n in groups.items():
        num += n * den.exquo(d)
    return field.new(num, den)


def _numerator(e: sp.Expr):
    """The numerator of ``e`` as a polynomial, with sin and cos of its single angle as
    symbols S, C: (numerator, S, C), computed in a field of rational functions (fast and
    exact); None when ``e`` has several angles or is not rational in its atoms."""
    e = sp.expand_trig(e) if e.has(sp.sin, sp.cos, sp.tan) else e
    if e.has(sp.tan):
        e = e.rewrite(sp.tan, sp.sin)
    args = {a.args[0] for a in e.atoms(sp.sin, sp.cos)}
    S, C = sp.Dummy("S"), sp.Dummy("C")
    if len(args) > 1:
        return None
    if args:
        a = args.pop()
        e = e.xreplace({sp.sin(a): S, sp.cos(a): C})
    if e.has(sp.sin, sp.cos):
        return None
    gens = sorted(e.free_symbols, key=sp.default_sort_key)
    if not gens:
        return sp.nsimplify(e), S, C
    try:
        K = sp.QQ.frac_field(*gens)
        f = field_element(K.field, e)
    except (sp.CoercionFailed, ValueError, sp.PolynomialError):
        return None
    return f.numer.as_expr(), S, C


def rational_zero(expr: sp.Expr) -> bool | None:
    """Exact test for a rational function of symbols and of sin, cos of one angle: True
    when it vanishes identically, False when not, None when outside that class."""
    got = _numerator(sp.sympify(expr))
    if got is None:
        return None
    num, S, C = got
    if num == 0:
        return True
    if num.has(C):
        num = sp.rem(sp.expand(num), C**2 + S**2 - 1, C)
    return sp.expand(num) == 0


def zero_test(expr: sp.Expr, charts: Charts | None = None, **options):
    """The zero test with square roots and parameter charts: derive.algebra.zero.zero_test (the
    one zero test, with its witness rule) with :func:`charted_zero` as its exact decision. A
    :class:`derive.algebra.zero.Verdict`, which unpacks as (value, how): (True, how) when
    ``expr`` vanishes identically, (False, how) with a witness when it does not, and
    (None, why) when neither could be shown. ``options``: those of zero_test."""
    charts = charts if charts is not None else _NO_CHARTS
    return _zero_test(expr, exact=lambda e: charted_zero(e, charts), **options)


#: the same test, by the name the yes/no families use
is_zero = zero_test


def charted_zero(e: sp.Expr, charts) -> tuple[bool | None, str]:
    """The exact decision for a claim's residual, with the parameters' charts (no witness):
    rational trigonometric expressions by their normal form, others with their square roots
    as symbols (:func:`decide`)."""
    irrational = e.has(*OPAQUE) or any(not p.exp.is_Integer for p in e.atoms(sp.Pow))
    if not irrational:
        if ops_above(e, EXPANSION_BUDGET):
            # too large to bring to one numerator (two points on two frequencies):
            # exact rational evaluation at random points (Schwartz-Zippel)
            return plain_zero(e, False).value is True, "exact evaluation"
        fast = rational_zero(e)
        if fast is not None:
            return fast, "exact"
        try:
            return plain_zero(e, False).value is True, "exact"
        except (sp.PolynomialError, NotImplementedError):
            pass
    return decide(e, charts)


def decide(expr: sp.Expr, charts) -> tuple[bool | None, str]:
    """The exact test with square roots under ``charts`` (no witness; derive.algebra.zero.
    zero_test adds the witness rule): (value, how)."""
    return _decide(expr, charts if charts is not None else _NO_CHARTS)


class _NoCharts:
    """No parameter charts: the expression as it is."""

    @staticmethod
    def apply(e):
        return e


_NO_CHARTS = _NoCharts()


def _decide(expr: sp.Expr, charts) -> tuple[bool | None, str]:
    expr = sp.sympify(expr)
    if charts is not None:
        expr = charts.apply(expr)
    if expr == 0:
        return True, "exact"
    if expr.has(*OPAQUE):
        return _numeric(expr)
    e = _normalise_roots(expr)
    e, roots = _symbolise_roots(e)
    got = _numerator(e)
    if got is None:
        try:
            num = trig_normal(e)
        except (sp.PolynomialError, sp.polys.polyerrors.PolificationFailed):
            return _numeric(expr)
        S = C = None
    else:
        num, S, C = got
        if C is not None and num.has(C):
            num = sp.rem(sp.expand(num), C**2 + S**2 - 1, C)
    num = sp.expand(num)
    if num != 0 and roots:
        for base, r in roots.items():
            if num.has(r):
                b_num, b_den = sp.fraction(sp.together(base))
                num = sp.rem(num, b_den * r**2 - b_num, r)
                num = sp.expand(sp.numer(sp.together(num)))
    if num == 0:
        return True, "exact"
    ok, how = _numeric(expr)
    if ok:
        return None, "numerically zero but not shown exactly"
    return False, how


def _numeric(expr) -> tuple[bool, str]:
    return (True, "numeric") if numerically_zero(expr) else (False, "numeric")


def sample(charts: Charts, symbols, seed: int = 7) -> dict:
    """Exact rational values of ``symbols`` inside the charted region (positive symbols of
    the charts drawn at random), for numeric evidence."""
    rng = random.Random(seed)
    vals = {}
    for s in sorted(charts.positives, key=lambda d: d.dummy_index):
        vals[s] = sp.Rational(rng.randint(3, 17), rng.randint(4, 12))
    out = {}
    for s in symbols:
        if s in charts.subs:
            out[s] = sp.nsimplify(charts.apply(s).xreplace(vals))
        else:
            v = sp.Rational(rng.randint(3, 17), rng.randint(4, 12))
            if not (s.is_positive or s.is_nonnegative) and rng.random() < 0.5:
                v = -v
            out[s] = v
    return out


__all__ = ["OPAQUE", "charted_zero", "decide", "field_element", "is_zero", "sample", "zero_test"]
