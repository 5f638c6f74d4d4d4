"""Zero tests and normal forms for the expressions of this project.

The equations are rational functions of the state whose coefficients are trigonometric
polynomials in time. Such an expression is zero exactly when the numerator of its rational
normal form, with sin and cos of every angle replaced by symbols S, C and reduced modulo
S**2 + C**2 - 1, is the zero polynomial. That is decided here exactly; a high-precision
numeric test is kept only as a last resort for expressions outside that class.
"""

from __future__ import annotations

import random

import sympy as sp


def _trig_to_symbols(expr: sp.Expr):
    """Replace sin(a), cos(a) (after expanding multiple angles) by symbols, tan by S/C.

    Only angles free of trigonometric functions are expanded (sin(3*Omega*t) in powers of
    sin(Omega*t), cos(Omega*t)). A compound angle such as 2*sin(3*Omega*t) is kept whole, so
    that sin and cos of it are one pair of symbols with its own relation: expanding it
    (sin(6*s - 8*s**3) with s = sin(Omega*t)) would turn it into several angles that depend
    on each other (s, s**3, 6*s - 8*s**3), and a normal form that treats those as
    independent would call a zero expression nonzero."""
    expr = expr.rewrite(sp.tan, sp.sin) if expr.has(sp.tan) else expr
    expr = expr.replace(
        lambda f: isinstance(f, (sp.sin, sp.cos)) and not f.args[0].has(sp.sin, sp.cos),
        sp.expand_trig)
    subs = {}
    relations = []
    args = sorted(
        {f.args[0] for f in expr.atoms(sp.sin, sp.cos)}, key=sp.default_sort_key
    )
    for i, a in enumerate(args):
        s, c = sp.Dummy(f"S{i}"), sp.Dummy(f"C{i}")
        subs[sp.sin(a)] = s
        subs[sp.cos(a)] = c
        relations.append((s, c))
    return expr.xreplace(subs), relations


def trig_normal(expr: sp.Expr) -> sp.Expr:
    """Numerator of ``expr`` as a polynomial in (S, C) reduced by S**2 + C**2 = 1 per angle;
    the zero polynomial exactly when ``expr`` vanishes identically."""
    e, relations = _trig_to_symbols(sp.sympify(expr))
    num = sp.numer(sp.together(e))
    num = sp.expand(num)
    for s, c in relations:
        if num.has(c):
            num = sp.rem(num, c**2 + s**2 - 1, c)
            num = sp.expand(num)
    return num


#: above this many operations, exact expansion is replaced by exact evaluation at points
EXPANSION_BUDGET = 400


class Verdict:
    """The answer of the zero test: ``value`` True (zero identically), False (not zero) or
    None (undecided), and ``how`` it was decided ("exact", "exact evaluation", "numeric") or
    why not. It is truthy exactly when the expression was shown zero, and it unpacks as
    ``value, how``, so both ``if zero_test(e)`` and ``ok, how = zero_test(e)`` read."""

    __slots__ = ("value", "how")

    def __init__(self, value: bool | None, how: str):
        self.value, self.how = value, how

    def __bool__(self) -> bool:
        return self.value is True

    def __iter__(self):
        return iter((self.value, self.how))

    def __eq__(self, other) -> bool:
        if isinstance(other, Verdict):
            return (self.value, self.how) == (other.value, other.how)
        if isinstance(other, tuple):
            return (self.value, self.how) == other
        return NotImplemented

    def __hash__(self) -> int:
        return hash((self.value, self.how))

    def __repr__(self) -> str:
        return f"Verdict({self.value!r}, {self.how!r})"


def zero_test(expr: sp.Expr, *, numeric_fallback: bool = True) -> Verdict:
    """The one zero test of derive: whether ``expr`` vanishes identically (for every value
    of its free symbols).

    * Rational-trigonometric expressions (any number of angles, sin and cos of each one a
      pair of symbols with S**2 + C**2 = 1) are decided exactly: small ones by the reduced
      normal form (:func:`trig_normal`), large ones by exact rational evaluation at random
      points of the variety (:func:`rational_zero`, "exact evaluation").
    * With parameter charts (derive.signs) and square roots: :func:`derive.radicals.is_zero`,
      the same test on top of this one, with the same :class:`Verdict` (square roots become
      symbols reduced by their squares; what is not shown exactly is settled numerically,
      "numeric", or left undecided, None). It lives there so that this module does not
      import derive.radicals, which imports it.
    * Otherwise a high-precision numeric test is the last resort when ``numeric_fallback``
      is set; else the verdict is False."""
    expr = sp.sympify(expr)
    if expr == 0:
        return Verdict(True, "exact")
    irrational = expr.has(sp.exp, sp.log, sp.Abs, sp.atan2, sp.sinh, sp.cosh, sp.tanh,
                          sp.atan, sp.sign) or any(not p.exp.is_Integer
                                                   for p in expr.atoms(sp.Pow))
    e = sp.expand(expr) if sp.count_ops(expr) <= EXPANSION_BUDGET else expr
    if e == 0:
        return Verdict(True, "exact")
    rational = not irrational
    if rational and sp.count_ops(e) > EXPANSION_BUDGET:
        return Verdict(rational_zero(e), "exact evaluation")
    try:
        if trig_normal(e) == 0:
            return Verdict(True, "exact")
        exact = rational
    except (sp.PolynomialError, sp.polys.polyerrors.PolificationFailed):
        exact = False
    if exact:
        return Verdict(False, "exact")
    if not numeric_fallback:
        return Verdict(False, "not shown exactly")
    return Verdict(numerically_zero(e), "numeric")


def is_zero(expr: sp.Expr, *, numeric_fallback: bool = True) -> bool:
    """True when ``expr`` is identically zero: ``bool(zero_test(expr))`` (see
    :func:`zero_test`, the one zero test; this is its yes/no view)."""
    return zero_test(expr, numeric_fallback=numeric_fallback).value is True


def rational_zero(expr: sp.Expr, *, points: int = 3, seed: int = 11) -> bool:
    """Schwartz-Zippel test in exact arithmetic: replace sin(a), cos(a) of every angle by a
    rational point (2u/(1+u^2), (1-u^2)/(1+u^2)) of the unit circle and every symbol by a
    random rational (of the sign its assumptions require); zero at every point means zero
    identically, up to a probability far below 1e-30 for these degrees."""
    e, relations = _trig_to_symbols(sp.sympify(expr))
    rng = random.Random(seed)
    circle = {s for pair in relations for s in pair}
    free = sorted(e.free_symbols - circle, key=sp.default_sort_key)
    tried = 0
    while tried < points:
        vals = {}
        for s in free:
            v = sp.Rational(rng.randrange(1, 10**12), rng.randrange(1, 10**12))
            if s.is_negative or (not (s.is_positive or s.is_nonnegative) and rng.random() < 0.5):
                v = -v
            vals[s] = v
        for s, c in relations:
            u = sp.Rational(rng.randrange(1, 10**12), rng.randrange(1, 10**12))
            vals[s], vals[c] = 2 * u / (1 + u**2), (1 - u**2) / (1 + u**2)
        value = e.xreplace(vals)
        if value.has(sp.zoo, sp.nan, sp.oo):
            continue  # hit a pole: draw again
        if value != 0:
            return False
        tried += 1
    return True


def sample_point(symbols, rng: random.Random) -> dict:
    """Random values that respect each symbol's sign assumptions."""
    vals = {}
    for s in symbols:
        v = rng.uniform(0.3, 1.7)
        if s.is_negative:
            v = -v
        elif not (s.is_positive or s.is_nonnegative) and rng.random() < 0.5:
            v = -v
        vals[s] = sp.Float(v, 40)
    return vals


def numerically_zero(expr: sp.Expr, *, points: int = 4, seed: int = 1) -> bool:
    """Evaluate at random points with 40 digits; zero where every value is below 1e-25
    relative to the size of the terms."""
    rng = random.Random(seed)
    syms = sorted(expr.free_symbols, key=sp.default_sort_key)
    scale_terms = sp.Add.make_args(expr)   # no expansion: it can cost minutes
    for _ in range(points):
        vals = sample_point(syms, rng)
        v = sp.N(expr.xreplace(vals), 40)
        scale = max(abs(sp.N(term.xreplace(vals), 40)) for term in scale_terms)
        if not v.is_number or abs(v) > sp.Float(1e-25) * max(scale, 1):
            return False
    return True


def tidy(expr: sp.Expr) -> sp.Expr:
    """A compact, readable form: rational normal form with factored numerator and
    denominator, trigonometric identities applied only where they shorten."""
    expr = sp.sympify(expr)
    e = sp.factor(sp.cancel(sp.together(expr)))
    alt = sp.factor(sp.trigsimp(e))
    return alt if sp.count_ops(alt) < sp.count_ops(e) else e
