"""Darboux polynomials and invariant densities of Darboux type.

* **Darboux polynomials** (invariant relations g = 0 with a polynomial cofactor) among the
  state variables and the factors of the system's numerators, each with the parameter
  conditions under which g divides dg/dt. A Darboux polynomial times a factor that depends
  on time alone (and on the parameters) is the same invariant relation and is listed once.
* **Invariant densities of Darboux type** rho = exp(eta(t)) * prod g**b with constant
  exponents b and eta' a trigonometric polynomial: the Liouville equation
  eta' + sum b*K_g + div f = 0 is again linear in the unknowns.
"""

from __future__ import annotations

import random

import sympy as sp
from sympy.polys.rings import PolyElement

from derive.algebra.signs import definite_polynomial
from derive.errors import SearchError
from derive.mechanics.model import System
from derive.progress import PROGRESS
from derive.search.coefficients import (
    _TRIG_DEFAULT,
    MAX_CONDITION_TERMS,
    PRIME,
    Finding,
    RationalSubstitution,
    _candidate_conditions,
    _compatible,
    _feasibility,
    _Field,
    _Ring,
    _same_sub,
    _solve_condition,
    solve_screened,
)


def _same_up_to_time(g, h, system: System) -> bool:
    """g = c(t)*h with c free of the state (a function of time and the parameters, not 0):
    the same relation g = 0. A random point (30 digits) screens out most pairs first: the
    ratio g/h must not change with the state."""
    g, h = sp.sympify(g), sp.sympify(h)
    st = set(system.state)
    if (g.free_symbols & st) != (h.free_symbols & st):
        return False
    rng = random.Random(1)
    others = sorted((g.free_symbols | h.free_symbols) - st, key=str)
    base = {s: sp.Rational(rng.randint(3, 97), rng.randint(5, 89)) for s in others}
    ratios = []
    for _ in range(2):
        pt = {**base, **{z: sp.Rational(rng.randint(3, 97), rng.randint(5, 89))
                         for z in system.state}}
        gv, hv = sp.N(g.xreplace(pt), 30), sp.N(h.xreplace(pt), 30)
        if not (gv.is_number and hv.is_number) or hv == 0:
            ratios = None
            break
        ratios.append(gv / hv)
    if ratios and abs(ratios[0] - ratios[1]) > 1e-15 * (abs(ratios[0]) + abs(ratios[1])):
        return False
    try:
        q = sp.cancel(sp.together(g / h))
    except (ZeroDivisionError, sp.PolynomialError):
        return False
    return q != 0 and not (q.free_symbols & st) and q.is_finite is not False


def _candidates(system: System) -> list[sp.Expr]:
    """State variables and the irreducible factors of the numerators of the right-hand side,
    the velocities and the divergence that involve the state (degree <= 2 in it)."""
    out = []

    def add(g):
        g = sp.expand(g)
        if not g.free_symbols & set(system.state):
            return
        try:
            if sp.Poly(g, *system.state).total_degree() > 2:
                return
        except sp.PolynomialError:
            return
        if any(_same_up_to_time(g, h, system) for h in out):
            return
        out.append(g)

    for z in system.state:
        add(z)
    exprs = list(system.rhs) + list(system.velocities.values()) + [system.divergence]
    factored = set()
    for e in exprs:
        num = sp.numer(sp.together(e))
        for f in sp.Mul.make_args(num):
            f = f.base if f.is_Pow and f.exp.is_Integer and f.exp > 0 else f
            if f in factored or sp.count_ops(f) > FACTOR_SIZE_LIMIT:
                continue   # factored already; too large to factor or to test in reasonable time
            factored.add(f)
            for g, _e in sp.factor_list(f)[1]:
                add(g)
    return out


#: factors of the numerators (as sympy writes the product) larger than this many operations
#: are not candidates (factoring a polynomial in a dozen parameters, or testing it, can take
#: minutes); the shipped laws' factors have at most 120
FACTOR_SIZE_LIMIT = 150


def _cofactor(ring: _Ring, g):
    """(K, remainder): Q*dg/dt = K*g when g divides it (remainder 0, K a polynomial in the
    state); otherwise the remainder of Q*dg/dt on g = 0, whose vanishing is the condition."""
    gsc = ring.to_sc(g)
    dt = ring.dt_gens(gsc)
    if dt is None:
        return None, None
    try:
        gp, dtp = ring.poly(gsc), ring.poly(dt)
    except SearchError:
        gp = None
    if gp is not None:
        return _cofactor_poly(ring, gsc, gp, dtp)
    dg = dt * ring.Q
    dg += sum((sp.diff(gsc, z) * n for z, n in zip(ring.state, ring.N, strict=True)),
              sp.Integer(0))
    dg = ring.reduce(dg)
    var = next((z for z in ring.state if gsc.has(z) and sp.degree(gsc, z) == 1), None)
    if var is None:
        return None, None
    root = sp.solve(gsc, var)[0]
    rem = ring.reduce(sp.numer(sp.together(dg.xreplace({var: root}))))
    if rem != 0:
        return None, rem
    K = sp.cancel(sp.together(dg / gsc))
    if sp.denom(K).free_symbols & set(ring.state):
        return None, None
    return ring.reduce(sp.expand(K)) if sp.denom(K) == 1 else K, sp.Integer(0)


def _pw(x, k, R):
    return R.one if k == 0 else x**k


#: a Darboux candidate whose remainder would be larger than this many terms (estimated from
#: the sizes of dg/dt and of the candidate) is not tested, and said so in the search notes
REMAINDER_BUDGET = 5 * 10**6

#: the candidates left untested by the last search (see REMAINDER_BUDGET)
SKIPPED: set = set()


def _cofactor_poly(ring: _Ring, gsc, gp, dtp):
    """_cofactor in sympy's sparse ring: the remainder on g = a*z + b = 0 is the numerator
    sum_k c_k (-b)**k a**(d - k) of dg at z = -b/a."""
    R = ring.R
    dg = dtp * ring.Qp
    for z, n in zip(ring.state, ring.Np, strict=True):
        x = R.gens[R.symbols.index(z)]
        d = gp.diff(x)
        if d:
            dg += d * n
    dg = ring.reduce_p(dg)
    var = None
    for z in ring.state:
        x = R.gens[R.symbols.index(z)]
        if gp.degree(x) == 1:
            var = x
            break
    if var is None:
        return None, None
    a, b = gp.coeff_wrt(var, 1), gp.coeff_wrt(var, 0)
    deg = max(dg.degree(var), 0)
    if len(dg) * max(len(b), 1) ** deg * max(len(a), 1) ** deg > REMAINDER_BUDGET:
        SKIPPED.add(sp.sstr(ring.from_sc(gsc)))
        return None, None
    rem = R.zero
    for k in range(deg + 1):
        c = dg.coeff_wrt(var, k)
        if c:
            rem += c * _pw(-b, k, R) * _pw(a, deg - k, R)
    rem = ring.reduce_p(rem)
    if rem:
        return None, rem
    q, r = dg.div(gp)
    if isinstance(q, list | tuple):
        q = q[0]
    if ring.reduce_p(r):
        K = sp.cancel(sp.together(dg.as_expr() / gsc))
        if sp.denom(K).free_symbols & set(ring.state):
            return None, None
        return ring.reduce(sp.expand(K)) if sp.denom(K) == 1 else K, sp.Integer(0)
    return ring.expr_of(ring.reduce_p(q)), sp.Integer(0)


def darboux_polynomials(system: System, *, depth: int = 1) -> list[tuple]:
    """[(g, cofactor over Q, conditions)] for each candidate factor that divides its own
    derivative, generically or under conditions on the parameters."""
    feasible = _feasibility(system)
    out = []
    base = _Ring.of(system)
    for g in _candidates(system):
        K, rem = _cofactor(base, g)
        if rem is None:
            continue
        if rem == 0:
            out.append((g, K, {}))
            continue
        conds = _conditions_for_zero(base, rem, feasible)
        for cond in conds:
            gg = sp.sympify(g).xreplace(cond)
            if not gg.free_symbols & set(system.state):
                continue
            if fails_screen(system, gg, cond):
                continue        # a witness shows dg/dt does not vanish on g = 0 there
            ring = _Ring.of(system, cond)
            K2, rem2 = _cofactor(ring, gg)
            if K2 is not None and rem2 == 0:
                out.append((gg, K2, cond))
    uniq = []
    for g, K, cond in out:
        if not any(_same_sub(cond, c) and _same_up_to_time(g, h, system) for h, _k, c in uniq):
            uniq.append((g, K, cond))
    return uniq


def fails_screen(system: System, g, cond: dict, tries: int = 2) -> bool:
    """The numeric screen of a candidate before its exact test: True when a witness
    (derive.algebra.zero.find_witness: a point where interval arithmetic excludes 0) shows that
    dg/dt does not vanish on g = 0 under ``cond``, so g is no Darboux polynomial there and
    the exact work can be skipped. False (test it exactly) otherwise, or when g is not
    linear in a state variable."""
    from derive.algebra.zero import find_witness

    g = sp.sympify(g)
    for z in system.state:
        try:
            p = sp.Poly(g, z)
        except sp.PolynomialError:
            continue
        if p.degree() != 1:
            continue
        a, b = p.all_coeffs()
        if a.free_symbols & set(system.state):
            continue
        flow = [sp.sympify(f).xreplace(cond) for f in system.rhs]
        dg = sp.diff(g, system.time) + sum((sp.diff(g, v) * f for v, f in
                                            zip(system.state, flow, strict=True)),
                                           sp.Integer(0))
        return find_witness(dg.xreplace({z: -b / a}), tries=tries) is not None
    return False


def _conditions_for_zero(ring: _Ring, rem, feasible) -> list[dict]:
    """Parameter substitutions under which the polynomial ``rem`` (in state, S, C) vanishes."""
    if isinstance(rem, PolyElement):
        uniq: dict = {}
        for terms in ring.coeffs_p(rem).values():
            lc = terms[max(terms)]
            key = tuple(sorted((m, c / lc) for m, c in terms.items()))
            uniq.setdefault(key, terms)
        dicts = list(uniq.values())
        if sum(len(d) for d in dicts) > SOLVE_TERMS_LIMIT:
            sols = _conditions_by_factors(dicts, ring.params)
            return _feasible_sorted(sols, feasible)
        rem = sp.Add(*(_expr(d, ring.params) for d in dicts))
        coeffs = [_expr(d, ring.params) for d in dicts]
        if any(c.is_number for c in coeffs):
            return []
        return _solve_coeffs(coeffs, ring, feasible)
    coeffs = []
    seen = set()
    for c in ring.coeffs(rem).values():
        c = sp.sympify(c)
        if c == 0:
            continue
        if c.is_number:
            return []
        key = sp.srepr(sp.Poly(c).monic().as_expr()) if c.is_polynomial() else sp.srepr(c)
        if key not in seen:
            seen.add(key)
            coeffs.append(c)
    if not coeffs:
        return [{}]
    return _solve_coeffs(coeffs, ring, feasible)


def _expr(terms: dict, params) -> sp.Expr:
    return sp.Add(*(sp.Rational(int(c.numerator), int(c.denominator)) *
                    sp.Mul(*(p**k for p, k in zip(params, m, strict=True)))
                    for m, c in terms.items()))


def _feasible_sorted(sols, feasible) -> list[dict]:
    out = []
    for s in sols:
        s = {k: sp.cancel(v) for k, v in s.items() if k != v}
        if s and feasible(s):
            out.append(s)
    out.sort(key=lambda d: sp.default_sort_key(tuple(d.items())))
    return out


def _solve_coeffs(coeffs, ring: _Ring, feasible) -> list[dict]:
    coeffs.sort(key=sp.count_ops)
    params = [p for p in ring.params if any(c.has(p) for c in coeffs)]
    if not params:
        return []
    if _no_admissible_zero(coeffs, params):
        # sympy's solve takes a minute on a dozen parameters to find only solutions that its
        # check then drops
        return []
    try:
        sols = sp.solve(coeffs, params, dict=True)
    except NotImplementedError:
        return []
    return _feasible_sorted(sols, feasible)


def _no_admissible_zero(coeffs, params) -> bool:
    """True when the polynomials ``coeffs`` of the parameters ``params`` have no common zero
    at which the positive ones are > 0 and the others real (see :func:`_no_common_zero`);
    False when that is not shown, or when a coefficient is not a polynomial in them."""
    if not all(c.is_polynomial(*params) for c in coeffs):
        return False
    try:
        return _no_common_zero(coeffs, {p for p in params if p.is_positive})
    except (sp.PolynomialError, sp.CoercionFailed, ZeroDivisionError):
        return False


def _no_common_zero(coeffs, positives, depth: int = 2) -> bool:
    """True when the polynomials ``coeffs`` of the parameters have no common zero at which
    the parameters of ``positives`` are > 0 and the others real (a proof; False says
    nothing). One of them of a strict sign there (:func:`definite_polynomial`) proves it;
    else each factor of the smallest one that is not of one sign and is linear in a
    parameter with a leading coefficient of one sign is solved for that parameter, and the
    others, with the solution put in, are tried again (``depth`` times): every common zero
    makes the smallest vanish, so one of those factors."""
    if any(definite_polynomial(c, positives) for c in coeffs):
        return True
    if depth <= 0 or not coeffs:
        return False
    small, rest = coeffs[0], coeffs[1:]
    for f, _k in sp.factor_list(small)[1]:
        if definite_polynomial(f, positives):
            continue
        branch = None
        for p in sorted(f.free_symbols, key=sp.default_sort_key):
            poly = sp.Poly(f, p)
            if poly.degree() != 1:
                continue
            a, b = poly.all_coeffs()
            if a.is_number or definite_polynomial(a, positives):
                branch = {p: -b / a}
                break
        if branch is None:
            return False
        others = [sp.numer(sp.together(c.xreplace(branch))) for c in rest]
        others = sorted((sp.expand(c) for c in others), key=sp.count_ops)
        if any(c.is_number and c != 0 for c in others):
            continue
        if not _no_common_zero([c for c in others if c != 0], positives - set(branch),
                               depth - 1):
            return False
    return True


#: coefficient systems with more terms than this are not handed to sympy's solve (a
#: Groebner basis in a dozen parameters takes minutes, and one of 38 equations with 1674
#: terms in 6 parameters, a two-harmonic ellipse, did not finish in 5); their conditions
#: are looked for among the short factors of the smallest coefficient instead (see
#: _conditions_by_factors), the scope the report states. The shipped laws' systems have
#: at most 208 terms.
SOLVE_TERMS_LIMIT = 500


def _conditions_by_factors(dicts, params, depth: int = 2) -> list[dict]:
    """Substitutions (up to ``depth`` conditions) under which every coefficient (a dict
    {parameter monomial: rational}) vanishes, each condition a factor of the smallest
    remaining coefficient, of at most MAX_CONDITION_TERMS terms and linear in one
    parameter: at a common zero the smallest coefficient vanishes, so one of its factors
    does. Whether a coefficient vanishes under a substitution is screened modulo a prime
    at random points and then decided exactly."""
    out: list[dict] = []
    rng = random.Random(23)

    def value_mod(d, vals):
        tot = 0
        for m, c in d.items():
            v = int(c.numerator) % PRIME * pow(int(c.denominator) % PRIME, PRIME - 2, PRIME)
            for x, k in zip(vals, m, strict=True):
                if k:
                    v = v * pow(x, k, PRIME) % PRIME
            tot += v
        return tot % PRIME

    def point(sub):
        free = {p: rng.randrange(2, PRIME - 1) for p in params if p not in sub}
        vals = []
        for p in params:
            if p in free:
                vals.append(free[p])
                continue
            num, den = sp.fraction(sp.together(sp.sympify(sub[p])))
            n = _mod_expr(num, free)
            d = _mod_expr(den, free)
            if d == 0:
                return None
            vals.append(n * pow(d, PRIME - 2, PRIME) % PRIME)
        return vals

    substitutions: dict = {}

    def substitution(sub):
        """The RationalSubstitution of ``sub`` (None where the values are not rational
        functions of the free parameters, or none is free)."""
        key = tuple(sorted((str(k), sp.srepr(sp.sympify(v))) for k, v in sub.items()))
        if key not in substitutions:
            free = tuple(p for p in params if p not in sub)
            rs = None
            if free and not any(sp.sympify(v).free_symbols - set(free) for v in sub.values()):
                fld = _Field(free)
                try:
                    rs = RationalSubstitution(params, sub, free, fld.K.field.ring,
                                              [fld.of(sub[p]) for p in params if p in sub])
                except (ZeroDivisionError, sp.PolynomialError, sp.CoercionFailed,
                        ValueError, TypeError):
                    rs = None
            substitutions[key] = rs
        return substitutions[key]

    def vanishes(d, sub) -> bool:
        if not sub:
            return False
        for _ in range(2):
            vals = point(sub)
            if vals is not None and value_mod(d, vals):
                return False
        rs = substitution(sub)
        if rs is not None:
            return not rs.numerator(d)[0]
        e = sp.expand(sp.numer(sp.together(_expr(d, params).xreplace(sub))))
        return e == 0

    def rec(ds, sub, level):
        rest = [d for d in ds if not vanishes(d, sub)]
        if not rest:
            if sub and not any(_same_sub(sub, o) for o in out):
                out.append(sub)
            return
        if level == 0:
            return
        c0 = min(rest, key=len)
        e0 = _expr(c0, params)
        if sub:
            e0 = sp.numer(sp.together(e0.xreplace(sub)))
        if sp.sympify(e0).is_number:
            return
        free = [p for p in params if p not in sub]
        for g, _e in sp.factor_list(sp.expand(e0))[1]:
            if not g.free_symbols or len(sp.Add.make_args(sp.expand(g))) > MAX_CONDITION_TERMS:
                continue
            cond = _solve_condition(g, free)
            if cond is None:
                continue
            new = {k: sp.sympify(v).xreplace(cond) for k, v in sub.items()}
            new.update(cond)
            rec(rest, new, level - 1)

    rec(dicts, {}, depth)
    return out


def _mod_expr(e, vals: dict) -> int:
    """A polynomial expression with rational coefficients at integer values mod PRIME."""
    e = sp.expand(e)
    if e.is_number:
        q = sp.Rational(e)
        return int(q.p) % PRIME * pow(int(q.q) % PRIME, PRIME - 2, PRIME) % PRIME
    syms = sorted(e.free_symbols, key=str)
    tot = 0
    for m, c in sp.Poly(e, *syms).terms():
        q = sp.Rational(c)
        v = int(q.p) % PRIME * pow(int(q.q) % PRIME, PRIME - 2, PRIME)
        for s, k in zip(syms, m, strict=True):
            v = v * pow(vals[s], k, PRIME) % PRIME
        tot += v
    return tot % PRIME


def invariant_densities(system: System, *, trig_order: int = _TRIG_DEFAULT, depth: int = 1,
                        integrals=(), max_terms: int = MAX_CONDITION_TERMS,
                        pruned: set | None = None) -> tuple[list[Finding], list[Finding]]:
    """Densities rho = exp(eta(t)) * prod g**b over the Darboux polynomials g found (and
    the polynomial first ``integrals`` given, cofactor 0), and the Darboux polynomials
    themselves as invariant relations: (densities, relations)."""
    feasible = _feasibility(system)
    dps = darboux_polynomials(system)
    for F in integrals:
        cond = dict(F.conditions)
        try:
            ring = _Ring.of(system, cond)
        except ValueError:
            continue
        K, rem = _cofactor(ring, F.expr)
        if K is not None and rem == 0 and not any(
                _same_sub(c, cond) and _same_up_to_time(F.expr, g, system)
                for g, _k, c in dps):
            dps.append((F.expr, K, cond))
    relations = []
    for g, K, cond in dps:
        if K == 0:                   # a first integral, reported as such
            continue
        relations.append(Finding("darboux_polynomial", system.form, g,
                                 tuple(sorted(cond.items(), key=lambda kv: str(kv[0]))),
                                 "invariant relation g = 0, d g/dt = K*g with K = "
                                 f"{sp.sstr(sp.factor(_cofactor_expr(system, K, cond)))}"))
    branches = [{}] + [c for _g, _K, c in dps if c]
    uniq = []
    for b in branches:
        if not any(_same_sub(b, u) for u in uniq):
            uniq.append(b)
    found = []
    done = []

    def run(sub, level):
        if any(_same_sub(sub, d) for d in done):
            return
        done.append(sub)
        ring = _Ring.of(system, sub)
        fld = _Field(ring.params)
        gs = [(g, K) for g, K, c in dps if _compatible(c, sub)]
        gs = [(sp.sympify(g).xreplace(sub), K) for g, K in gs]
        gs = [(g, _cofactor(ring, g)[0]) for g, _ in gs if g.free_symbols & set(system.state)]
        gs = [(g, K) for g, K in gs if K is not None]
        basis = ring.basis(trig_order)
        cols, labels = [], []
        for g, K in gs:
            cols.append(ring.coeffs_field(K, fld))
            labels.append(("b", g))
        for lab, b, _db in basis:
            cols.append(ring.coeffs_field(ring.poly(b) * ring.Qp, fld))
            labels.append(("eta", lab))
        target = ring.coeffs_field(-ring.Q_div(), fld)
        keys = sorted({k for c in cols for k in c} | set(target))
        index = {k: i for i, k in enumerate(keys)}
        rows = [dict() for _ in keys]
        for j, c in enumerate(cols):
            for k, v in c.items():
                rows[index[k]][j] = v
        rhs = [target.get(k, fld.K.zero) for k in keys]
        part, nbasis, used = solve_screened(rows, len(cols), fld, rhs, need_pivots=level > 0)
        if part is not None:
            rho, free = _density_expr(part, nbasis, labels, fld, ring)
            free = list(dict.fromkeys(free))
            conds = tuple(sorted(sub.items(), key=lambda kv: str(kv[0])))
            if rho == 1 and free:
                found.append(Finding("invariant_density", system.form, rho, conds,
                                     "div f = 0: phase volume is preserved; any function of "
                                     + ", ".join(sp.sstr(f) for f in free)
                                     + " (first integrals) times it is a density too"))
            elif rho != 1:
                detail = "Darboux type: exp(eta(t)) * prod g**b"
                if free:
                    detail += "; times any function of " + ", ".join(sp.sstr(f) for f in free)
                found.append(Finding("invariant_density", system.form, rho, conds, detail))
        if level > 0:
            for cond in _candidate_conditions(used, fld, feasible, sub, max_terms=max_terms,
                                              pruned=pruned):
                child = {k: sp.sympify(v).xreplace(cond) for k, v in sub.items()}
                child.update(cond)
                run(child, level - 1)

    for b in uniq:
        PROGRESS.say(f"{system.form}: densities, branch {len(done) + 1}")
        run(b, depth)
    found.sort(key=lambda f: len(f.conditions))
    kept = []
    for f in found:
        cond = dict(f.conditions)
        if any(set(dict(k.conditions).items()) <= set(cond.items())
               and sp.simplify(k.expr.xreplace(cond) - f.expr) == 0 for k in kept):
            continue
        kept.append(f)
    return kept, relations


def _cofactor_expr(system, K, cond):
    ring = _Ring.of(system, cond)
    return ring.from_sc(K) / ring.from_sc(ring.Q)


def _density_expr(part, nbasis, labels, fld, ring):
    """exp(eta) * prod g**b for the particular solution; the Darboux factors left free by the
    nullspace (each an integral when its exponent is free)."""
    rho = sp.Integer(1)
    eta_dot = sp.Integer(0)
    for x, (kind, obj) in zip(part, labels, strict=True):
        if not x:
            continue
        v = fld.expr(x)
        if kind == "b":
            rho *= obj ** v
        else:
            eta_dot += v * obj
    free = []
    for vec in nbasis:
        gs = [obj for x, (kind, obj) in zip(vec, labels, strict=True) if x and kind == "b"]
        if len(gs) == 1 and all(not x for x, (kind, _o) in zip(vec, labels, strict=True)
                                if kind == "eta"):
            free.append(gs[0])
    if eta_dot != 0:
        th = ring.time
        rho *= sp.exp(sp.integrate(eta_dot, th))
    return sp.powsimp(rho), free




def _implied(f: Finding, others, system: System) -> bool:
    """A Darboux polynomial found under conditions that a weaker-conditioned one (the same
    polynomial after substitution, up to a factor that depends on time alone) already
    covers."""
    cond = dict(f.conditions)
    for g in others:
        if g is f or len(g.conditions) >= len(f.conditions):
            continue
        if set(dict(g.conditions).items()) <= set(cond.items()) and \
                _same_up_to_time(sp.sympify(g.expr).xreplace(cond), f.expr, system):
            return True
    return False
