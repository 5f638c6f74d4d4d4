"""Means over one period of rational functions of sin and cos, in closed form.

For ``R(sin theta, cos theta)`` with theta the angle of the period: the parts odd in sin
(theta -> -theta) or odd in cos (theta -> pi - theta) have mean zero; the rest is a
rational function of ``u = sin(theta)**2``, split into partial fractions in u. The mean
of ``u**n`` is ``binomial(2n, n)/4**n``; the mean of ``1/(u + c)`` is
``1/sqrt(c*(1 + c))`` for c > 0 and ``-1/sqrt(c*(1 + c))`` for c < -1 (where u + c keeps
its sign), higher powers by differentiating in c. The sign of c is decided under the
claim's assumptions by derive.algebra.signs; any other term makes the mean not checkable.
"""

from __future__ import annotations

import sympy as sp

from derive.algebra.signs import NEGATIVE, POSITIVE, Charts, sign_of


class NotCheckable(Exception):
    """The mean is outside the class handled here; the message says why."""


def mean(expr: sp.Expr, time: sp.Symbol, period: sp.Expr, charts: Charts) -> sp.Expr:
    """The mean of ``expr`` over ``0 <= time <= period``, other symbols held fixed."""
    theta = sp.Dummy("theta")
    e = sp.expand_trig(sp.sympify(expr).subs(time, period * theta / (2 * sp.pi)))
    if e.has(time):
        raise NotCheckable(f"depends on {time} other than periodically")
    args = {a.args[0] for a in e.atoms(sp.sin, sp.cos, sp.tan)}
    if args - {theta}:
        raise NotCheckable(f"contains angles {sorted(map(str, args - {theta}))} that are not "
                           f"multiples of 2*pi*{time}/({period})")
    if e.has(theta) and not args:
        raise NotCheckable(f"not a periodic function of {time}")
    if e.has(sp.tan):
        e = e.rewrite(sp.tan, sp.sin)
    S, C, u = sp.Dummy("S"), sp.Dummy("C"), sp.Dummy("u")
    R = e.xreplace({sp.sin(theta): S, sp.cos(theta): C})
    if R.has(theta):
        raise NotCheckable("not a rational function of sin and cos")
    even = (R + R.xreplace({S: -S}) + R.xreplace({C: -C}) + R.xreplace({S: -S, C: -C})) / 4
    Ru = sp.cancel(sp.together(even.xreplace({S: sp.sqrt(u), C: sp.sqrt(1 - u)})))
    if Ru.has(S, C) or any(p.exp.q != 1 for p in Ru.atoms(sp.Pow) if p.base.has(u)):
        raise NotCheckable("the even part is not a rational function of sin**2")
    total = sp.Integer(0)
    for term in sp.Add.make_args(sp.apart(Ru, u)):
        total += _mean_term(term, u, charts)
    return total


def _mean_term(term, u, charts: Charts) -> sp.Expr:
    if not term.has(u):
        return term
    num, den = sp.fraction(sp.together(term))
    if not den.has(u):
        poly = sp.Poly(sp.expand(num / den), u)
        return sum((c * sp.binomial(2 * m[0], m[0]) / sp.Integer(4) ** m[0]
                    for m, c in zip(poly.monoms(), poly.coeffs(), strict=True)), sp.Integer(0))
    if num.has(u):
        raise NotCheckable(f"partial fraction {term} has a numerator in sin**2")
    base, power = den, 1
    if den.is_Pow and den.exp.is_Integer:
        base, power = den.base, int(den.exp)
    elif den.is_Mul:
        facs = [f for f in den.args if f.has(u)]
        rest = sp.Mul(*[f for f in den.args if not f.has(u)])
        if len(facs) != 1:
            raise NotCheckable(f"partial fraction {term} is not a power of one linear factor")
        f = facs[0]
        base, power = (f.base, int(f.exp)) if f.is_Pow else (f, 1)
        num = num / rest
    p = sp.Poly(base, u)
    if p.degree() != 1:
        raise NotCheckable(f"a factor {base} of degree {p.degree()} in sin**2")
    a, b = p.all_coeffs()
    c = sp.cancel(b / a)
    cs = sign_of(c, charts)
    k = sp.Dummy("k")
    if cs == POSITIVE:
        m1 = 1 / sp.sqrt(k * (1 + k))
    else:
        cs2 = sign_of(c + 1, charts)
        if cs == NEGATIVE and cs2 == NEGATIVE:
            m1 = -1 / sp.sqrt(k * (1 + k))
        else:
            raise NotCheckable(f"cannot show that sin**2 + {sp.sstr(c)} keeps its sign")
    mj = sp.diff(m1, k, power - 1) * (-1) ** (power - 1) / sp.factorial(power - 1)
    return num / a**power * mj.subs(k, c)


__all__ = ["NotCheckable", "mean"]
