"""Signs of expressions over regions of state, time and parameters.

The expressions of this project are rational functions of the state and the parameters
whose coefficients are polynomials in sin and cos of one angle. This module decides the
sign of such an expression on a region given by relations (``Z1 > 0``,
``Abs(Z2) > mu*Abs(alpha)``) under assumptions on the parameters (``delta > 0``,
``0 < mu < 1``), and splits the line of one parameter into intervals on which the sign is
definite (the four alpha cases after eq31 (4.3)).

Method (sufficient, exact when it succeeds):

* every constrained variable is replaced by a *chart* in fresh positive symbols: a
  half-line ``x > a`` by ``a + s``, ``x < b`` by ``b - s``, an interval ``a < x < b`` by
  ``a + (b - a) s/(1 + s)``; a region with ``Abs`` is split into cases on the sign of each
  argument, and a variable with several lower bounds is charted from the largest, the
  interval being subdivided where two bounds cross;
* the time is handled by charts of the angle: ``u = sin(tau)**2`` on [0, 1] when only
  squares occur, ``cos(tau)`` on [-1, 1] when sin occurs squared only (and vice versa), the
  half-angle substitution on (0, pi) and (pi, 2 pi) otherwise, and the end points exactly;
* a rational function of positive symbols whose numerator and denominator each have
  coefficients of one sign (factor by factor) has that sign.

A sign is one of ``positive``, ``negative``, ``zero``, ``indefinite`` (proved to take both
signs), ``undecided``. ``positive`` allows zeros on a lower-dimensional set (an even power
of a factor, an end point of the angle); those sets are listed with the result.
"""

from __future__ import annotations

import ast
import itertools
from dataclasses import dataclass, field

import sympy as sp

POSITIVE, NEGATIVE, ZERO = "positive", "negative", "zero"
INDEFINITE, UNDECIDED = "indefinite", "undecided"
SIGNS = (POSITIVE, NEGATIVE, ZERO, INDEFINITE, UNDECIDED)
#: signs a claim may state; "nonnegative" and "nonpositive" read as positive / negative
CLAIMABLE = {"positive": POSITIVE, "negative": NEGATIVE, "nonnegative": POSITIVE,
             "nonpositive": NEGATIVE, "zero": ZERO, "indefinite": INDEFINITE}

_OPS = {ast.Gt: ">", ast.Lt: "<", ast.GtE: ">=", ast.LtE: "<="}


class Undecided(Exception):
    """The engine cannot order two bounds or decide a sign it needs."""


# ---------------------------------------------------------------- relations
@dataclass(frozen=True)
class Relation:
    """``lhs op rhs`` with op one of > < >= <=."""
    lhs: sp.Expr
    op: str
    rhs: sp.Expr

    @property
    def margin(self) -> sp.Expr:
        """An expression that is > 0 (>= 0) exactly where the relation holds."""
        return self.lhs - self.rhs if self.op in (">", ">=") else self.rhs - self.lhs

    def subs(self, sub) -> Relation:
        return Relation(self.lhs.subs(sub), self.op, self.rhs.subs(sub))

    def __str__(self) -> str:
        return f"{sp.sstr(self.lhs)} {self.op} {sp.sstr(self.rhs)}"


# ---------------------------------------------------------------- charts
class Charts:
    """Substitutions of constrained symbols by expressions in fresh positive symbols."""

    def __init__(self, subs: dict | None = None, positives: frozenset = frozenset()):
        self.subs = dict(subs or {})
        self.positives = set(positives)

    def copy(self) -> Charts:
        return Charts(self.subs, frozenset(self.positives))

    def fresh(self, name: str = "s") -> sp.Symbol:
        s = sp.Dummy(name, positive=True)
        self.positives.add(s)
        return s

    def bound(self, sym: sp.Symbol, lower=None, upper=None) -> None:
        """Chart ``sym`` on (lower, upper); either end may be None (unbounded)."""
        if lower is None and upper is None:
            return
        s = self.fresh()
        if upper is None:
            self.subs[sym] = lower + s
        elif lower is None:
            self.subs[sym] = upper - s
        else:
            self.subs[sym] = lower + (upper - lower) * s / (1 + s)

    def apply(self, expr: sp.Expr) -> sp.Expr:
        expr = sp.sympify(expr)
        for _ in range(12):
            new = expr.xreplace(self.subs)
            if new == expr:
                return expr
            expr = new
        return expr


# ---------------------------------------------------------------- positivity
_POLYA_MAX = 8


def _terms_sign(terms, free_idx) -> int | None:
    """Sign from the coefficients of a polynomial given as (monomial, coefficient) pairs:
    one sign for every coefficient, generators at ``free_idx`` (not known positive) only to
    even powers, and one monomial free of them (so the sign is strict)."""
    if not terms:
        return 0
    if free_idx:
        if any(m[i] % 2 for m, _c in terms for i in free_idx):
            return None
        if not any(all(m[i] == 0 for i in free_idx) for m, _c in terms):
            return None
    signs = {1 if c > 0 else -1 for _m, c in terms}
    return signs.pop() if len(signs) == 1 else None


def definite_polynomial(expr, positives) -> int | None:
    """+1 / -1 when the polynomial ``expr`` in the symbols ``positives`` (each > 0) and in
    real symbols occurring to even powers only has that strict sign wherever it is defined
    (see :func:`_terms_sign`: one sign for every coefficient and a monomial in ``positives``
    only), else None. Cheap: no factoring, so a definite product of indefinite factors is
    not seen. A system of equations with such a member has no solution in that region."""
    e = sp.sympify(expr)
    gens = sorted(e.free_symbols, key=sp.default_sort_key)
    if not all(g in positives or g.is_real for g in gens):
        return None
    if not gens:
        return None if e == 0 or not e.is_Rational else (1 if e > 0 else -1)
    try:
        terms = sp.Poly(e, *gens).terms()
    except sp.PolynomialError:
        return None
    return _terms_sign(terms, [i for i, g in enumerate(gens) if g not in positives]) or None


def _ring_sign(p, free_idx, polya_gens) -> int | None:
    """Sign of a polynomial ring element in positive generators (see _terms_sign),
    factor by factor, each failing factor retried multiplied by (1 + r)**n for the
    generators r of ``polya_gens`` (Polya's theorem)."""
    if not p:
        return 0
    direct = _terms_sign(p.terms(), free_idx)
    if direct is not None:
        return direct
    c, factors = p.factor_list()
    sign = 1 if c > 0 else -1
    one = p.ring.one
    for f, e in factors:
        sf = _terms_sign(f.terms(), free_idx)
        for r in polya_gens:
            if sf is not None or f.degree(r) <= 0:
                continue
            g = f
            for _ in range(_POLYA_MAX):
                g = g * (one + r)
                sf = _terms_sign(g.terms(), free_idx)
                if sf is not None:
                    break
        if sf is None:
            return None
        sign *= sf**e
    return sign


def _rational_sign(e: sp.Expr, positives, polya=()) -> int | None:
    """+1 / -1 when the rational function ``e`` of positive symbols (and of real symbols
    occurring to even powers) has that sign everywhere, 0 when it is zero, else None."""
    e = sp.sympify(e)
    if e.is_number:
        e = sp.nsimplify(e) if not e.is_Rational else e
        if e == 0:
            return 0
        try:
            return 1 if e > 0 else -1 if e < 0 else None
        except TypeError:
            return None
    gens = sorted(e.free_symbols, key=sp.default_sort_key)
    if not all(g in positives or g.is_real for g in gens):
        return None
    try:
        K = sp.QQ.frac_field(*gens)
        f = K.from_sympy(e)
    except (sp.CoercionFailed, ValueError, sp.PolynomialError):
        return None
    R = f.numer.ring
    free_idx = [i for i, g in enumerate(gens) if g not in positives]
    polya_gens = [R.gens[gens.index(r)] for r in polya if r in gens]
    sn = _ring_sign(f.numer, free_idx, polya_gens)
    if sn is None or sn == 0:
        return sn
    sd = _ring_sign(f.denom, free_idx, polya_gens)
    if not sd:
        return None
    return sn * sd


# ---------------------------------------------------------------- the angle
def _angle(expr: sp.Expr, time: sp.Symbol):
    """The single angle of the trigonometric atoms of ``expr`` (after expanding multiple
    angles), or None when there is none; raises Undecided for several angles."""
    expr = sp.expand_trig(expr)
    args = {a.args[0] for a in expr.atoms(sp.sin, sp.cos, sp.tan)}
    if not args:
        return expr, None
    if len(args) > 1:
        raise Undecided(f"several angles {sorted(map(str, args))}")
    return expr, args.pop()


def _time_pieces(expr: sp.Expr, time: sp.Symbol, charts: Charts, refine: bool = False):
    """Pieces (label, expression free of the angle) that together cover every value of the
    angle: charts of the open parts and the end points. With ``refine`` the range of the
    chart variable is also split at its middle (cos = 0, sin**2 = 1/2, ...), which lets the
    coefficient test pass for terms like cos(tau)**2 that vanish inside the range."""
    expr, theta = _angle(expr, time)
    if theta is None:
        if expr.has(time):
            raise Undecided(f"depends on {time} other than through sin and cos")
        return [("", expr)]
    S, C = sp.Dummy("S"), sp.Dummy("C")
    e = expr.rewrite(sp.tan, sp.sin) if expr.has(sp.tan) else expr
    e = e.xreplace({sp.sin(theta): S, sp.cos(theta): C})
    if e.has(time) or e.has(theta):
        raise Undecided(f"depends on {time} other than through sin and cos")
    num, den = sp.fraction(sp.together(e))

    def reduce(p, keep, drop):      # eliminate drop**2 = 1 - keep**2
        p = sp.expand(p)
        return sp.expand(sp.rem(p, drop**2 + keep**2 - 1, drop)) if p.has(drop) else p

    def only_even(p, v):
        return all(m[0] % 2 == 0 for m in sp.Poly(p, v).monoms()) if p.has(v) else True

    def interval(f, var, lo, hi, name):
        """Charts of var on (lo, hi), split at the middle when refining, and the ends."""
        r = charts.fresh("r")
        if not refine:
            pieces = [(f"{lo} < {name} < {hi}", f.xreplace({var: lo + (hi - lo) * r / (1 + r)}))]
        else:
            mid = (lo + hi) / 2
            r2 = charts.fresh("r")
            pieces = [(f"{lo} < {name} < {mid}", f.xreplace({var: lo + (mid - lo) / (1 + r)})),
                      (f"{mid} < {name} < {hi}", f.xreplace({var: hi - (hi - mid) / (1 + r2)})),
                      (f"{name} = {mid}", f.xreplace({var: mid}))]
        return pieces + [(f"{name} = {lo}", f.xreplace({var: lo})),
                         (f"{name} = {hi}", f.xreplace({var: hi}))]

    nC, dC = reduce(num, S, C), reduce(den, S, C)      # polynomials in S and C (deg_C <= 1)
    if not nC.has(C) and not dC.has(C):                 # a function of sin only
        if only_even(nC, S) and only_even(dC, S):
            U = sp.Dummy("U")
            f = sp.together((nC / dC).xreplace({S: sp.sqrt(U)}))
            return interval(f, U, sp.Integer(0), sp.Integer(1), f"sin({theta})**2")
        return interval(nC / dC, S, sp.Integer(-1), sp.Integer(1), f"sin({theta})")
    nS, dS = reduce(num, C, S), reduce(den, C, S)
    if not nS.has(S) and not dS.has(S):                 # a function of cos only
        return interval(nS / dS, C, sp.Integer(-1), sp.Integer(1), f"cos({theta})")
    f = num / den
    out = []
    for sgn, label in ((1, f"0 < {theta} < pi"), (-1, f"pi < {theta} < 2*pi")):
        rho = charts.fresh("r")
        if refine:           # tan(theta/2) in (0, 1) and (1, oo)
            for part, rv in (("a", 1 / (1 + rho)), ("b", 1 + rho)):
                sv, cv = 2 * rv / (1 + rv**2), (1 - rv**2) / (1 + rv**2)
                out.append((f"{label} ({part})", f.xreplace({S: sgn * sv, C: cv})))
            out.append((f"{theta} = {sgn}*pi/2", f.xreplace({S: sgn, C: 0})))
        else:
            sv, cv = 2 * rho / (1 + rho**2), (1 - rho**2) / (1 + rho**2)
            out.append((label, f.xreplace({S: sgn * sv, C: cv})))
    return out + [(f"{theta} = 0", f.xreplace({S: 0, C: 1})),
                  (f"{theta} = pi", f.xreplace({S: 0, C: -1}))]


def _combine_pieces(signs: list[int | None]) -> str:
    decided = [s for s in signs if s is not None]
    if 1 in decided and -1 in decided:
        return INDEFINITE
    if len(decided) < len(signs):
        return UNDECIDED
    if all(s == 0 for s in decided):
        return ZERO
    if 1 in decided:
        return POSITIVE
    return NEGATIVE


def sign_of(expr: sp.Expr, charts: Charts, time: sp.Symbol | None = None) -> str:
    """The sign of ``expr`` for every value of the charted symbols and of the angle."""
    e = charts.apply(expr)
    if time is None or not e.has(time):
        return _combine_pieces([_rational_sign(e, charts.positives)])
    result = UNDECIDED
    for refine in (False, True):
        local = charts.copy()
        try:
            pieces = _time_pieces(e, time, local, refine)
        except Undecided:
            return UNDECIDED
        polya = [v for v in local.positives - charts.positives]
        signs = [_rational_sign(p, local.positives, polya) for _, p in pieces]
        result = _combine_pieces(signs)
        if result != UNDECIDED:
            return result
    return result


# ---------------------------------------------------------------- factor by factor
@dataclass(frozen=True)
class Sign:
    """A sign with the sets where an otherwise strict sign may vanish, and how it was
    obtained (one line per case)."""
    sign: str
    zero_sets: tuple[str, ...] = ()
    cases: tuple[str, ...] = ()

    def describe(self) -> str:
        s = self.sign
        if self.zero_sets and s in (POSITIVE, NEGATIVE):
            s += f" (vanishing only on {'; '.join(self.zero_sets)})"
        return s


def factor_sign(expr: sp.Expr, charts: Charts, time, free=()) -> Sign:
    """Sign of ``expr`` from the signs of its factors; ``free`` are unconstrained
    variables (an even power of a factor containing one is >= 0)."""
    expr = sp.together(sp.sympify(expr))
    if expr == 0:
        return Sign(ZERO)
    num, den = sp.fraction(expr)
    cn, fn = sp.factor_list(num)
    cd, fd = sp.factor_list(den)
    coeff = cn / cd
    merged: dict = {}
    for f, e in [(f, e) for f, e in fn] + [(f, -e) for f, e in fd]:
        if -f in merged:                   # the same factor up to sign
            coeff *= (-1) ** e
            f = -f
        merged[f] = merged.get(f, 0) + e
    factors = [(f, e) for f, e in merged.items() if e != 0]
    total = 1 if coeff > 0 else -1
    zero_sets, indefinite, undecided = [], 0, 0
    free = set(free)
    for f, e in factors:
        f_free = f.free_symbols & free
        if f_free:
            if e % 2 == 0:
                zero_sets.append(f"{sp.sstr(f)} = 0")
                continue
            if any(sp.degree(f, v) % 2 == 1 for v in f_free if f.is_polynomial(v)):
                indefinite += 1
                continue
            undecided += 1
            continue
        s = sign_of(f, charts, time)
        if e % 2 == 0:
            if s in (POSITIVE, NEGATIVE):
                continue
            if s == ZERO:
                return Sign(ZERO)
            zero_sets.append(f"{sp.sstr(f)} = 0")
            continue
        if s == POSITIVE:
            continue
        if s == NEGATIVE:
            total = -total
        elif s == ZERO:
            return Sign(ZERO)
        elif s == INDEFINITE:
            indefinite += 1
        else:
            undecided += 1
    if undecided:
        return Sign(UNDECIDED)
    if indefinite == 1:
        return Sign(INDEFINITE)
    if indefinite:
        return Sign(UNDECIDED)
    return Sign(POSITIVE if total > 0 else NEGATIVE, tuple(zero_sets))


# ---------------------------------------------------------------- regions
def _bare_bound(rel: Relation, syms) -> tuple[sp.Symbol, str, sp.Expr] | None:
    """(symbol, '>' or '<', bound) when ``rel`` bounds one of ``syms`` directly or
    linearly with a numeric coefficient."""
    g = sp.expand(rel.margin)                 # g > 0
    for s in syms:
        if not g.has(s):
            continue
        a = sp.diff(g, s)
        if a.has(s) or not a.is_number or a == 0:
            continue
        b = sp.expand(g - a * s)
        if b.has(s):
            continue
        bound = sp.cancel(-b / a)
        return (s, ">" if a > 0 else "<", bound)
    return None


def _collect_bounds(relations, syms):
    bounds = {}
    for rel in relations:
        hit = _bare_bound(rel, syms)
        if hit is None:
            raise Undecided(f"cannot read {rel} as a bound on one of "
                            f"{', '.join(map(str, syms))}")
        s, op, b = hit
        lo, up = bounds.setdefault(s, ([], []))
        (lo if op == ">" else up).append(b)
    return bounds


def _pick(bounds: list, charts: Charts, largest: bool, split=None):
    """The largest (smallest) of ``bounds`` under ``charts``; raises Undecided with the
    pair that could not be ordered."""
    if not bounds:
        return None
    best = bounds[0]
    for b in bounds[1:]:
        s = sign_of(sp.cancel(b - best), charts)
        if s == POSITIVE:
            best = b if largest else best
        elif s == NEGATIVE:
            best = best if largest else b
        elif s == ZERO:
            continue
        else:
            raise Undecided((best, b))
    return best


def chart_assumptions(assumptions: list[Relation], params) -> Charts:
    """Charts of the parameters from assumptions that bound them by numbers or by
    parameters charted before them (``delta > 0``, ``0 < mu < 1``, ``k_plus > 1``)."""
    charts = Charts()
    bounds = _collect_bounds(assumptions, list(params))
    for s in params:
        if s not in bounds:
            continue
        lo, up = bounds[s]
        lower = _pick(lo, charts, True)
        upper = _pick(up, charts, False)
        charts.bound(s, lower, upper)
    return charts


def _abs_cases(exprs, state, params):
    """Abs atoms of the state (split into cases on the sign of the variable) and of the
    parameters (their arguments, to be decided or split on)."""
    state_abs, param_abs = set(), set()
    for e in exprs:
        for a in e.atoms(sp.Abs) | {sp.Abs(s.args[0]) for s in e.atoms(sp.sign)}:
            arg = a.args[0]
            if arg.free_symbols & set(state):
                if arg in state:
                    state_abs.add(arg)
                elif -arg in state:
                    state_abs.add(-arg)
                else:
                    raise Undecided(f"Abs of {arg}: only Abs of a state variable is handled")
            else:
                param_abs.add(arg)
    return sorted(state_abs, key=sp.default_sort_key), sorted(param_abs, key=sp.default_sort_key)


def _resolve_abs(expr, arg, positive: bool):
    sgn = 1 if positive else -1
    return expr.xreplace({sp.Abs(arg): sgn * arg, sp.Abs(-arg): sgn * arg,
                          sp.sign(arg): sgn, sp.sign(-arg): -sgn})


def region_sign(expr, *, time, state, params, relations=(), assumptions=(), split=None,
                split_interval=(None, None)) -> Sign:
    """Sign of ``expr`` on the region ``relations`` (bounds on state variables, possibly
    with Abs) for all parameters satisfying ``assumptions`` and every time. ``split``, a
    parameter, may be bounded by ``split_interval`` and is subdivided where the cases of
    an Abs of parameters or the order of two bounds change."""
    state, params = tuple(state), tuple(params)
    exprs = [sp.sympify(expr)] + [r.lhs for r in relations] + [r.rhs for r in relations]
    try:
        state_abs, param_abs = _abs_cases(exprs, state, params)
        base = chart_assumptions(list(assumptions), [p for p in params if p != split])
    except Undecided as exc:
        return Sign(UNDECIDED, cases=(f"undecided: {exc}",))
    cells = []
    for signs in itertools.product((True, False), repeat=len(state_abs)):
        e, rels = sp.sympify(expr), list(relations)
        extra = []
        for z, pos in zip(state_abs, signs, strict=True):
            e = _resolve_abs(e, z, pos)
            rels = [Relation(_resolve_abs(r.lhs, z, pos), r.op, _resolve_abs(r.rhs, z, pos))
                    for r in rels]
            extra.append(Relation(z, ">" if pos else "<", sp.Integer(0)))
        label = ", ".join(map(str, extra))
        cells += _split_cells(e, rels + extra, label, time=time, state=state, params=params,
                              base=base, param_abs=param_abs, split=split,
                              interval=split_interval, depth=0)
    return _combine_cells(cells)


def _combine_cells(cells) -> Sign:
    signs = {c[1].sign for c in cells}
    lines = tuple(f"{c[0] or 'everywhere'}: {c[1].describe()}" for c in cells)
    zero_sets = tuple(dict.fromkeys(z for c in cells for z in c[1].zero_sets))
    if UNDECIDED in signs:
        return Sign(UNDECIDED, cases=lines)
    if signs == {POSITIVE}:
        return Sign(POSITIVE, zero_sets, lines)
    if signs == {NEGATIVE}:
        return Sign(NEGATIVE, zero_sets, lines)
    if signs == {ZERO}:
        return Sign(ZERO, cases=lines)
    return Sign(INDEFINITE, cases=lines)


def _interval_charts(base: Charts, split, lo, up) -> Charts:
    ch = base.copy()
    if split is not None:
        ch.bound(split, lo, up)
    return ch


def _split_cells(e, rels, label, *, time, state, params, base, param_abs, split, interval,
                 depth):
    """Cells (label, Sign): resolve the Abs of parameters, order the bounds of each state
    variable, chart and decide."""
    lo, up = interval
    charts = _interval_charts(base, split, lo, up)
    where = label
    if split is not None and (lo is not None or up is not None):
        rng = f"{sp.sstr(lo) if lo is not None else '-oo'} < {split} < " \
              f"{sp.sstr(up) if up is not None else 'oo'}"
        where = f"{rng}, {label}" if label else rng
    # Abs of parameters: decide the sign of the argument, or split the interval at its roots
    for arg in param_abs:
        marks = (sp.Abs(arg), sp.sign(arg))
        if not any(x.has(m) for x in [e, *(r.lhs for r in rels), *(r.rhs for r in rels)]
                   for m in marks):
            continue
        s = sign_of(arg, charts)
        if s in (POSITIVE, NEGATIVE):
            pos = s == POSITIVE
            e = _resolve_abs(e, arg, pos)
            rels = [Relation(_resolve_abs(r.lhs, arg, pos), r.op, _resolve_abs(r.rhs, arg, pos))
                    for r in rels]
            continue
        return _subdivide(e, rels, label, [arg], time=time, state=state, params=params,
                          base=base, param_abs=param_abs, split=split, interval=interval,
                          depth=depth, where=where)
    try:
        bounds = _collect_bounds(rels, list(state))
    except Undecided as exc:
        return [(where, Sign(UNDECIDED, cases=(str(exc),)))]
    free = [z for z in state if z not in bounds]
    for z in state:
        if z not in bounds:
            continue
        lows, ups = bounds[z]
        try:
            lower = _pick(lows, charts, True)
            upper = _pick(ups, charts, False)
        except Undecided as exc:
            pair = exc.args[0]
            if isinstance(pair, tuple):
                return _subdivide(e, rels, label, [pair[1] - pair[0]], time=time, state=state,
                                  params=params, base=base, param_abs=param_abs, split=split,
                                  interval=interval, depth=depth, where=where)
            return [(where, Sign(UNDECIDED, cases=(str(exc),)))]
        charts.bound(z, lower, upper)
    return [(where, factor_sign(e, charts, time, free))]


def _subdivide(e, rels, label, exprs, *, time, state, params, base, param_abs, split, interval,
               depth, where):
    if split is None or depth > 3:
        return [(where, Sign(UNDECIDED, cases=(f"cannot order or decide {exprs[0]}",)))]
    roots = []
    for x in exprs:
        roots += _real_roots(x, split)
    lo, up = interval
    charts = _interval_charts(base, None, None, None)
    inside = []
    for r in roots:
        ok = True
        if lo is not None:
            ok = ok and sign_of(sp.cancel(r - lo), charts) == POSITIVE
        if up is not None:
            ok = ok and sign_of(sp.cancel(up - r), charts) == POSITIVE
        if ok:
            inside.append(r)
    if not inside:
        return [(where, Sign(UNDECIDED, cases=(f"cannot order or decide {exprs[0]}",)))]
    try:
        ordered = order_values(inside, charts)
    except Undecided:
        return [(where, Sign(UNDECIDED, cases=(f"cannot order {inside}",)))]
    ends = [lo, *ordered, up]
    cells = []
    for a, b in itertools.pairwise(ends):
        cells += _split_cells(e, rels, label, time=time, state=state, params=params, base=base,
                              param_abs=param_abs, split=split, interval=(a, b), depth=depth + 1)
    return cells


def _real_roots(expr, sym) -> list[sp.Expr]:
    num = sp.numer(sp.together(expr))
    if not num.has(sym):
        return []
    try:
        sols = sp.solve(num, sym)
    except NotImplementedError:
        return []
    return [sp.cancel(s) for s in sols if not s.has(sp.I)]


def order_values(values, charts: Charts) -> list[sp.Expr]:
    """Distinct values sorted increasingly under ``charts``; raises Undecided when two
    cannot be compared."""
    distinct = []
    for v in values:
        if not any(sp.cancel(v - w) == 0 for w in distinct):
            distinct.append(v)

    def less(a, b):
        s = sign_of(sp.cancel(b - a), charts)
        if s not in (POSITIVE, NEGATIVE):
            raise Undecided((a, b))
        return s == POSITIVE

    out = []
    for v in distinct:
        i = 0
        while i < len(out) and less(out[i], v):
            i += 1
        out.insert(i, v)
    return out


# ---------------------------------------------------------------- cases of one parameter
@dataclass(frozen=True)
class Case:
    """An open interval of the split parameter and the sign on each state case."""
    lower: sp.Expr | None
    upper: sp.Expr | None
    signs: dict = field(default_factory=dict)        # state-case label -> Sign

    def interval(self, name: str) -> str:
        lo = sp.sstr(self.lower) if self.lower is not None else "-oo"
        up = sp.sstr(self.upper) if self.upper is not None else "oo"
        return f"{lo} < {name} < {up}"


def critical_values(expr, split, time, state) -> list[sp.Expr]:
    """Values of ``split`` where a factor of ``expr`` free of the state can change its sign
    at some time: roots of the factor at the end points and interior extrema of the
    angle chart."""
    num, den = sp.fraction(sp.together(expr))
    factors = sp.factor_list(num)[1] + sp.factor_list(den)[1]
    out = []
    for f, _e in factors:
        if f.free_symbols & set(state) or not f.has(split):
            continue
        for v in _extreme_values(f, time):
            out += _real_roots(v, split)
    return out


def _extreme_values(f, time):
    if time is None or not f.has(time):
        return [f]
    f, theta = _angle(f, time)
    if theta is None:
        return [f]
    S, C = sp.Dummy("S"), sp.Dummy("C")
    g = f.xreplace({sp.sin(theta): S, sp.cos(theta): C})
    g = sp.expand(sp.rem(sp.expand(g), C**2 + S**2 - 1, C)) if g.has(C) else g
    if not g.has(C):
        u = sp.Dummy("u")
        if all(m[0] % 2 == 0 for m in sp.Poly(g, S).monoms()):
            h = sp.expand(g.xreplace({S: sp.sqrt(u)}))
            cands = [sp.Integer(0), sp.Integer(1)]
            cands += [r for r in sp.solve(sp.diff(h, u), u) if r.is_number and 0 < r < 1]
            return [h.subs(u, c) for c in cands]
        cands = [sp.Integer(-1), sp.Integer(1)]
        cands += [r for r in sp.solve(sp.diff(g, S), S) if r.is_number and -1 < r < 1]
        return [g.subs(S, c) for c in cands]
    gc = sp.expand(sp.rem(sp.expand(f.xreplace({sp.sin(theta): S, sp.cos(theta): C})),
                          C**2 + S**2 - 1, S))
    if not gc.has(S):
        cands = [sp.Integer(-1), sp.Integer(1)]
        cands += [r for r in sp.solve(sp.diff(gc, C), C) if r.is_number and -1 < r < 1]
        return [gc.subs(C, c) for c in cands]
    pts = [0, sp.pi / 2, sp.pi, 3 * sp.pi / 2]
    return [f.subs(theta, p) for p in pts]


def sign_cases(expr, *, time, state, params, split, state_cases, assumptions=()) -> list[Case]:
    """Split the line of ``split`` at the critical values of ``expr`` and give, on each open
    interval, the sign of ``expr`` for each state case (a list of relations, e.g.
    ``[Z1 > 0]``) and every time. Raises Undecided when the critical values cannot be
    ordered under the assumptions."""
    others = [p for p in params if p != split]
    base = chart_assumptions(list(assumptions), others)
    values = critical_values(expr, split, time, state)
    ordered = order_values(values, base)
    ends = [None, *ordered, None]
    out = []
    for lo, up in itertools.pairwise(ends):
        signs = {}
        for rels in state_cases:
            label = ", ".join(map(str, rels))
            signs[label] = region_sign(expr, time=time, state=state, params=params,
                                       relations=rels, assumptions=assumptions, split=split,
                                       split_interval=(lo, up))
        out.append(Case(lo, up, signs))
    return out


def positive_under(expr, assumptions, params) -> bool:
    """True when ``expr`` (free of the state and the time) is > 0 under ``assumptions``."""
    try:
        charts = chart_assumptions(list(assumptions), list(params))
    except Undecided:
        return False
    return sign_of(expr, charts) == POSITIVE


__all__ = [
    "CLAIMABLE", "Case", "Charts", "Relation", "Sign", "Undecided", "chart_assumptions",
    "critical_values", "definite_polynomial", "factor_sign", "order_values", "positive_under",
    "region_sign", "sign_cases", "sign_of",
]
