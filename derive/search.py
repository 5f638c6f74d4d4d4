"""Search for tensor invariants of a derived system, without being told them.

* **First integrals** polynomial in the state up to a degree, with coefficients that are
  trigonometric polynomials in time (constants for an autonomous law): unknown
  coefficients, and dF/dt = 0 multiplied by the common denominator of the system becomes a
  linear system for them (the trigonometric normal form of derive.simplify gives one
  equation per monomial in state, sin and cos).
* **Darboux polynomials** (invariant relations g = 0 with a polynomial cofactor) among the
  state variables and the factors of the system's numerators, each with the parameter
  conditions under which g divides dg/dt.
* **Invariant densities of Darboux type** rho = exp(eta(t)) * prod g**b with constant
  exponents b and eta' a trigonometric polynomial: the Liouville equation
  eta' + sum b*K_g + div f = 0 is again linear in the unknowns.
* **Discrete symmetries**: sign changes of the state and t -> +-t + {0, half a period}
  (optionally with sign changes of named parameters).

Each linear system is solved over the field of rational functions of the parameters by
elimination that records its pivots. The rank can only drop where a pivot vanishes, so
the conditions under which more solutions exist are among the factors of the pivots:
each factor that can vanish in the physical region (tried numerically on the region of the
form) is solved for one parameter and the search repeated under it, to a given depth.
"""

from __future__ import annotations

import itertools
import random
from dataclasses import dataclass, field

import sympy as sp

from .model import Model, System
from .simplify import is_zero

_TRIG_DEFAULT = 2


@dataclass(frozen=True)
class Finding:
    """One invariant found: its kind, its expression and the conditions on the parameters
    (a substitution; empty for every parameter value)."""
    kind: str                  # first_integral | darboux_polynomial | invariant_density | symmetry
    form: str
    expr: sp.Expr | None
    conditions: tuple = ()     # ((param, value), ...)
    detail: str = ""
    mapping: tuple = ()        # symmetries: ((name, image), ...)

    def conditions_text(self) -> list[str]:
        """Each condition as a string sympy parses, e.g. ``Eq(delta, 0)``."""
        return [sp.sstr(sp.Eq(p, v, evaluate=False)) for p, v in self.conditions]

    def as_dict(self) -> dict:
        d = {"kind": self.kind, "form": self.form,
             "expression": sp.sstr(self.expr) if self.expr is not None else None,
             "conditions": self.conditions_text(), "detail": self.detail}
        if self.mapping:
            d["map"] = {k: v for k, v in self.mapping}
        return d


@dataclass
class SearchReport:
    law: str
    settings: dict
    findings: list[Finding] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


# ---------------------------------------------------------------- the trigonometric ring
_S, _C = sp.Dummy("S"), sp.Dummy("C")


class _Ring:
    """The system of one form written in symbols S = sin(theta), C = cos(theta) of its single
    angle theta = kappa*t, with a common denominator Q: f_i = N_i/Q."""

    def __init__(self, system: System, sub: dict | None = None):
        self.system = system
        self.state = system.state
        self.time = system.time
        self.sub = dict(sub or {})
        self.params = tuple(p for p in system.parameters if p not in self.sub)
        rhs = [sp.sympify(e).xreplace(self.sub) for e in system.rhs]
        div = sp.sympify(system.divergence).xreplace(self.sub)
        self.S, self.C = _S, _C
        angles = set()
        for e in rhs:
            angles |= {a.args[0] for a in sp.expand_trig(e).atoms(sp.sin, sp.cos)}
        if len(angles) > 1:
            raise ValueError(f"several angles {sorted(map(str, angles))}")
        self.theta = angles.pop() if angles else None
        self.kappa = sp.diff(self.theta, self.time) if self.theta is not None else sp.Integer(0)
        if any(e.has(sp.nan, sp.zoo, sp.oo, -sp.oo) for e in rhs):
            raise ValueError("the system is undefined under this substitution")
        self.f = [self.to_sc(e) for e in rhs]
        self.div = self.to_sc(div)
        dens = [sp.denom(sp.together(e)) for e in self.f]
        Q = sp.Integer(1)
        for d in dens:
            Q = sp.lcm(Q, sp.factor(d))
        self.Q = sp.factor(Q)
        self.N = [sp.expand(sp.cancel(e * self.Q)) for e in self.f]

    def specialise(self, sub: dict) -> _Ring:
        """The same ring with parameters substituted (the common denominator is kept: the
        equations Q*dF/dt = 0 stay valid)."""
        import copy

        r = copy.copy(self)
        r.sub = {**self.sub, **sub}
        r.params = tuple(p for p in self.params if p not in sub)
        r.f = [sp.sympify(e).xreplace(sub) for e in self.f]
        if any(e.has(sp.nan, sp.zoo, sp.oo, -sp.oo) for e in r.f):
            raise ValueError("the system is undefined under this substitution")
        r.N = [sp.expand(sp.sympify(e).xreplace(sub)) for e in self.N]
        r.Q = sp.sympify(self.Q).xreplace(sub)
        if r.Q == 0:
            raise ValueError("the common denominator vanishes under this substitution")
        r.div = sp.sympify(self.div).xreplace(sub)
        return r

    def to_sc(self, e):
        e = sp.expand_trig(sp.sympify(e))
        if self.theta is not None:
            e = e.xreplace({sp.sin(self.theta): self.S, sp.cos(self.theta): self.C})
        return e

    def reduce(self, p):
        """Polynomial in state, S, C with C**2 replaced by 1 - S**2 (expanded and reduced in
        sympy's polynomial rings, with the parameters in the coefficient domain)."""
        gens = (self.C, self.S, *self.state)
        try:
            poly = sp.Poly(p, *gens)
        except sp.PolynomialError:
            poly = None
        if poly is None or not (poly.domain.is_Field or poly.domain.is_Ring) or \
                poly.domain.is_EX:
            p = sp.expand(p)
            if p.has(self.C):
                p = sp.expand(sp.rem(p, self.C**2 + self.S**2 - 1, self.C))
            return p
        if poly.degree(self.C) >= 2:
            poly = poly.rem(sp.Poly(self.C**2 + self.S**2 - 1, *gens, domain=poly.domain))
        return sp.expand(poly.as_expr())

    def basis(self, order: int):
        """(label expression in theta, expression in S, C, its theta-derivative in S, C)."""
        if self.theta is None:
            return [(sp.Integer(1), sp.Integer(1), sp.Integer(0))]
        th = sp.Dummy("th")
        out = [(sp.Integer(1), sp.Integer(1), sp.Integer(0))]
        for j in range(1, order + 1):
            for fn in (sp.cos, sp.sin):
                e = fn(j * th)
                sc = sp.expand_trig(e).xreplace({sp.sin(th): self.S, sp.cos(th): self.C})
                dsc = sp.expand_trig(sp.diff(e, th)).xreplace({sp.sin(th): self.S,
                                                               sp.cos(th): self.C})
                out.append((fn(j * self.theta), sc, dsc))
        return out

    def from_sc(self, e):
        if self.theta is None:
            return e
        return e.xreplace({self.S: sp.sin(self.theta), self.C: sp.cos(self.theta)})

    def coeffs(self, p) -> dict:
        """{monomial in (state, S, C): coefficient in the parameters}."""
        p = self.reduce(p)
        if p == 0:
            return {}
        gens = (*self.state, self.S, self.C)
        poly = sp.Poly(p, *gens)
        return dict(zip(poly.monoms(), poly.coeffs(), strict=True))


# ---------------------------------------------------------------- parametric elimination
class _Field:
    def __init__(self, params):
        self.params = tuple(params)
        self.K = sp.QQ.frac_field(*self.params) if self.params else sp.QQ

    def of(self, e):
        return self.K.from_sympy(sp.sympify(e))

    def expr(self, x):
        return self.K.to_sympy(x)

    def is_ground(self, x) -> bool:
        if not self.params:
            return True
        return x.numer.is_ground and x.denom.is_ground

    def degree(self, x) -> int:
        if not self.params:
            return 0
        return x.numer.total_degree() if hasattr(x.numer, "total_degree") else 0


def _nullspace(rows: list[dict], ncols: int, fld: _Field, rhs: list | None = None):
    """Solutions x of rows . x = rhs (rhs None: 0) over the field: (particular or None,
    nullspace basis, pivot values used). Rows are {column: field element}."""
    K = fld.K
    piv: dict[int, dict] = {}        # column -> reduced row (pivot entry 1), RREF
    pivr: dict[int, object] = {}     # column -> right-hand side of that row
    used = []
    inconsistent = False
    for idx, row in enumerate(rows):
        r = {c: v for c, v in row.items() if v}
        b = rhs[idx] if rhs is not None else K.zero
        for c in [c for c in r if c in piv]:
            v = r.get(c)
            if not v:
                continue
            for cc, vv in piv[c].items():
                nv = r.get(cc, K.zero) - v * vv
                if nv:
                    r[cc] = nv
                else:
                    r.pop(cc, None)
            b = b - v * pivr[c]
        r = {c: v for c, v in r.items() if v}
        if not r:
            if b:
                inconsistent = True
            continue
        ground = [c for c, v in r.items() if fld.is_ground(v)]
        col = min(ground) if ground else min(r, key=lambda c: (fld.degree(r[c]), c))
        pv = r[col]
        if not fld.is_ground(pv):
            used.append(pv)
        inv = K.one / pv
        r = {c: v * inv for c, v in r.items()}
        b = b * inv
        for c2, row2 in piv.items():
            v = row2.get(col)
            if v:
                for cc, vv in r.items():
                    nv = row2.get(cc, K.zero) - v * vv
                    if nv:
                        row2[cc] = nv
                    else:
                        row2.pop(cc, None)
                pivr[c2] = pivr[c2] - v * b
        piv[col] = r
        pivr[col] = b
    free = [c for c in range(ncols) if c not in piv]
    basis = []
    for fcol in free:
        vec = [K.zero] * ncols
        vec[fcol] = K.one
        for c, r in piv.items():
            vec[c] = -r.get(fcol, K.zero)
        basis.append(vec)
    particular = None
    if rhs is not None and not inconsistent:
        particular = [K.zero] * ncols
        for c in piv:
            particular[c] = pivr[c]
    return particular, basis, used


#: a parameter condition g = 0 is branched on only when the irreducible factor g has at most
#: this many terms; larger factors (long relations among many parameters) multiply the
#: branches of the search without giving conditions a reader can use, and are listed as
#: not explored
MAX_CONDITION_TERMS = 4


def _candidate_conditions(pivots, fld: _Field, feasible, sub, *,
                          max_terms: int = MAX_CONDITION_TERMS, pruned=None) -> list[dict]:
    """Substitutions param = value from the irreducible factors of the pivots' numerators
    that can vanish in the physical region; factors with more than ``max_terms`` terms are
    added to the set ``pruned`` instead."""
    seen, out = set(), []
    for pv in pivots:
        num = fld.expr(pv.numer) if fld.params else sp.Integer(1)
        for g, _e in sp.factor_list(num)[1]:
            if not g.free_symbols:
                continue
            g = sp.expand(g)
            key = sp.srepr(g)
            if key in seen:
                continue
            seen.add(key)
            if len(sp.Add.make_args(g)) > max_terms:
                if pruned is not None:
                    pruned.add(key)
                continue
            cond = _solve_condition(g, fld.params)
            if cond is None:
                continue
            trial = {k: sp.sympify(v).xreplace(cond) for k, v in sub.items()}
            trial.update(cond)
            if feasible(trial):
                out.append(cond)
    out.sort(key=lambda d: sp.default_sort_key(tuple(d.items())))
    return out


def _solve_condition(g, params) -> dict | None:
    """g = 0 solved for one parameter (the one it is linear in with the simplest
    solution), or None."""
    best = None
    for p in params:
        if not g.has(p):
            continue
        try:
            if sp.degree(g, p) != 1:
                continue
        except sp.PolynomialError:
            continue
        sol = sp.solve(g, p)
        if len(sol) != 1:
            continue
        v = sp.cancel(sol[0])
        score = (sp.count_ops(v), str(p))
        if best is None or score < best[0]:
            best = (score, {p: v})
    return best[1] if best else None


def _feasibility(system: System, seed: int = 3):
    """A test whether parameters with a substitution applied can lie in the physical
    region (random points; used only to prune branches of the search)."""
    region = [c for c in system.region]
    cache: dict = {}

    def feasible(sub: dict) -> bool:
        exprs = [sp.sympify(c.expr).xreplace(sub) for c in region]
        if any(e.is_number and not (e.is_finite and e.is_extended_real and e > 0)
               for e in exprs):
            return False
        exprs = [e for e in exprs if not e.is_number]
        if not exprs:
            return True
        free = sorted(set().union(*(e.free_symbols for e in exprs)), key=str)
        key = (tuple(free), tuple(sp.srepr(e) for e in exprs))
        if key not in cache:
            cache[key] = [sp.lambdify(free, e, "math") for e in exprs]
        fns = cache[key]
        rng = random.Random(seed)
        for _ in range(400):
            vals = [rng.uniform(-3, 3) for _ in free]
            try:
                if all(fn(*vals) > 0 for fn in fns):
                    return True
            except (ZeroDivisionError, ValueError, OverflowError):
                continue
        return False

    return feasible


_DEBUG = []


def _debug(msg: str) -> None:
    if _DEBUG:
        print(msg)


# ---------------------------------------------------------------- first integrals
def _monomials(state, degree):
    out = []
    for d in range(1, degree + 1):
        for combo in itertools.combinations_with_replacement(state, d):
            out.append(sp.Mul(*combo))
    return out


def _integral_system(ring: _Ring, degree: int, order: int):
    monos = _monomials(ring.state, degree)
    basis = ring.basis(order)
    cols, labels = [], []
    for mono in monos:
        grads = [sp.diff(mono, z) for z in ring.state]
        flow = sp.expand(sum((g * n for g, n in zip(grads, ring.N, strict=True)), sp.Integer(0)))
        for _lab, b, db in basis:
            e = ring.kappa * db * mono * ring.Q + b * flow
            cols.append(ring.coeffs(e))
            labels.append(mono * ring.from_sc(b))
    return cols, labels


def _rows(cols, fld: _Field):
    keys = sorted({k for c in cols for k in c})
    index = {k: i for i, k in enumerate(keys)}
    rows = [dict() for _ in keys]
    for j, c in enumerate(cols):
        for k, v in c.items():
            rows[index[k]][j] = fld.of(v)
    return rows, index


def _vector_expr(vec, labels, fld: _Field, ring: _Ring):
    e = sum((fld.expr(x) * lab for x, lab in zip(vec, labels, strict=True) if x), sp.Integer(0))
    gens = list(ring.state)
    if ring.theta is not None:
        gens += [sp.sin(ring.theta), sp.cos(ring.theta)]
        gens += [f(j * ring.theta) for j in range(2, 9) for f in (sp.sin, sp.cos)
                 if e.has(f(j * ring.theta))]
    return _primitive(e, gens)


def _primitive(e, gens):
    """``e`` with denominators cleared, divided by the content of its coefficients (as a
    polynomial in ``gens``) and with a positive leading coefficient."""
    num = sp.expand(sp.numer(sp.together(sp.expand(e))))
    if num == 0:
        return num
    gens = [g for g in gens if num.has(g)]
    if not gens:
        return sp.Integer(1)
    poly = sp.Poly(num, *gens)
    content = poly.content() if poly.domain.is_Ring else 1
    num = sp.expand(sp.cancel(num / poly.domain.to_sympy(content))) if content != 1 else num
    lc = sp.Poly(num, *gens).LC()
    if sp.sympify(lc).could_extract_minus_sign():
        num = -num
    return sp.expand(num)


def _span_rank(vectors, fld):
    rows = [dict((i, x) for i, x in enumerate(v) if x) for v in vectors]
    _p, basis, _u = _nullspace(rows, len(vectors[0]) if vectors else 0, fld)
    return (len(vectors[0]) - len(basis)) if vectors else 0


def first_integrals(system: System, *, degree: int = 2, trig_order: int = _TRIG_DEFAULT,
                    depth: int = 2, max_terms: int = MAX_CONDITION_TERMS,
                    pruned: set | None = None) -> list[Finding]:
    """Polynomial first integrals up to ``degree`` with trigonometric coefficients up to
    ``trig_order`` (in the law's angle), and the parameter conditions for each (conditions
    from factors of at most ``max_terms`` terms; the others go to ``pruned``)."""
    feasible = _feasibility(system)
    found = []
    seen_subs = set()
    ring0 = _Ring(system)
    cols0, labels0 = _integral_system(ring0, degree, trig_order)

    def run(sub: dict, level: int, parent_dim: int, parent_vecs):
        key = tuple(sorted((str(k), sp.srepr(v)) for k, v in sub.items()))
        if key in seen_subs:
            return
        seen_subs.add(key)
        try:
            ring = ring0.specialise(sub)
            fld = _Field(ring.params)
            cols = [{k: sp.sympify(v).xreplace(sub) for k, v in c.items()} for c in cols0]
            labels = [lab.xreplace(sub) for lab in labels0]
            rows, _ = _rows(cols, fld)
        except (ValueError, ZeroDivisionError, sp.PolynomialError) as exc:
            _debug(f"skipped {sub}: {exc}")
            return
        _debug(f"branch {sub}: {len(rows)} x {len(cols)}")
        _p, basis, used = _nullspace(rows, len(cols), fld)
        if len(basis) > parent_dim:
            new = _new_directions(basis, parent_vecs, fld, sub)
            for vec in new:
                F = _vector_expr(vec, labels, fld, ring)
                found.append(Finding("first_integral", system.form, F,
                                     tuple(sorted(sub.items(), key=lambda kv: str(kv[0]))),
                                     f"degree <= {degree}, trigonometric order <= {trig_order}"))
        if level <= 0:
            return
        for cond in _candidate_conditions(used, fld, feasible, sub, max_terms=max_terms,
                                          pruned=pruned):
            child = {k: sp.sympify(v).xreplace(cond) for k, v in sub.items()}
            child.update(cond)
            run(child, level - 1, len(basis), [[_spec(x, fld, cond) for x in v] for v in basis])

    run({}, depth, 0, [])
    found.sort(key=lambda f: len(f.conditions))
    return _minimal_integrals(found, system)


def _spec(x, fld, cond):
    return sp.sympify(fld.expr(x)).xreplace(cond)


def _new_directions(basis, parent_vecs, fld: _Field, sub):
    """Basis vectors not in the span of the parent's (specialised) solutions."""
    if not parent_vecs:
        return basis
    K = fld.K
    par = []
    for v in parent_vecs:
        try:
            par.append([fld.of(sp.cancel(x)) for x in v])
        except (ZeroDivisionError, sp.PolynomialError, sp.CoercionFailed):
            continue
    rank = _span_rank(par, fld) if par else 0
    out = []
    current = list(par)
    for v in basis:
        trial = current + [v]
        r = _span_rank(trial, fld)
        if r > rank:
            out.append(v)
            current = trial
            rank = r
    del K
    return out


def _minimal_integrals(found: list[Finding], system) -> list[Finding]:
    """Drop integrals that are polynomials in integrals found under the same or weaker
    conditions (Z2**2 when Z2 is one), keeping the first of each."""
    out = []
    for f in found:
        cond = dict(f.conditions)
        lower = [g for g in out if set(dict(g.conditions).items()) <= set(cond.items())]
        if lower and _is_function_of(f.expr, [g.expr.xreplace(cond) for g in lower],
                                     system.state):
            continue
        out.append(f)
    return out


def _jac2(F, G, state):
    return sp.diff(F, state[0]) * sp.diff(G, state[1]) - sp.diff(F, state[1]) * sp.diff(G, state[0])


def _is_function_of(F, Gs, state) -> bool:
    """True (for a 2-D state) when F is functionally dependent on the integrals Gs: its
    gradient is parallel to one of theirs, or two of them are already independent (then
    every function of the state is a function of them)."""
    if len(state) != 2:
        return False
    for G in Gs:
        if is_zero(_jac2(F, G, state), numeric_fallback=False):
            return True
    for G, H in itertools.combinations(Gs, 2):
        if not is_zero(_jac2(G, H, state), numeric_fallback=False):
            return True
    return False


# ---------------------------------------------------------------- Darboux polynomials
def _candidates(system: System) -> list[sp.Expr]:
    """State variables and the irreducible factors of the numerators of the right-hand side,
    the velocities and the divergence that involve the state (degree <= 2 in it)."""
    out = []

    def add(g):
        g = sp.expand(g)
        if not g.free_symbols & set(system.state):
            return
        if any(sp.cancel(g / h).is_number for h in out):
            return
        try:
            if sp.Poly(g, *system.state).total_degree() > 2:
                return
        except sp.PolynomialError:
            return
        out.append(g)

    for z in system.state:
        add(z)
    exprs = list(system.rhs) + list(system.velocities.values()) + [system.divergence]
    for e in exprs:
        num = sp.numer(sp.together(e))
        for g, _e in sp.factor_list(num)[1]:
            add(g)
    return out


def _cofactor(ring: _Ring, g):
    """(K, remainder): Q*dg/dt = K*g when g divides it (remainder 0, K a polynomial in the
    state); otherwise the remainder of Q*dg/dt on g = 0, whose vanishing is the condition."""
    gsc = ring.to_sc(g)
    dg = (sp.diff(gsc, ring.S) * ring.C - sp.diff(gsc, ring.C) * ring.S) * ring.kappa * ring.Q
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


def darboux_polynomials(system: System, *, depth: int = 1) -> list[tuple]:
    """[(g, cofactor over Q, conditions)] for each candidate factor that divides its own
    derivative, generically or under conditions on the parameters."""
    feasible = _feasibility(system)
    out = []
    base = _Ring(system)
    for g in _candidates(system):
        K, rem = _cofactor(base, g)
        if rem is None:
            continue
        if rem == 0:
            out.append((g, K, {}))
            continue
        conds = _conditions_for_zero(base, rem, feasible)
        for cond in conds:
            ring = _Ring(system, cond)
            gg = sp.sympify(g).xreplace(cond)
            if not gg.free_symbols & set(system.state):
                continue
            K2, rem2 = _cofactor(ring, gg)
            if K2 is not None and rem2 == 0:
                out.append((gg, K2, cond))
    uniq = []
    for g, K, cond in out:
        if not any(sp.expand(g - h) == 0 and _same_sub(cond, c) for h, _k, c in uniq):
            uniq.append((g, K, cond))
    return uniq


def _conditions_for_zero(ring: _Ring, rem, feasible) -> list[dict]:
    """Parameter substitutions under which the polynomial ``rem`` (in state, S, C) vanishes."""
    coeffs = list(ring.coeffs(rem).values())
    if not coeffs:
        return [{}]
    params = [p for p in ring.params if any(c.has(p) for c in coeffs)]
    if not params:
        return []
    try:
        sols = sp.solve(coeffs, params, dict=True)
    except NotImplementedError:
        return []
    out = []
    for s in sols:
        s = {k: sp.cancel(v) for k, v in s.items() if k != v}
        if s and feasible(s):
            out.append(s)
    out.sort(key=lambda d: sp.default_sort_key(tuple(d.items())))
    return out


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
            ring = _Ring(system, cond)
        except ValueError:
            continue
        K, rem = _cofactor(ring, F.expr)
        if K is not None and rem == 0 and not any(
                sp.cancel(sp.sympify(F.expr) / g).is_number and _same_sub(c, cond)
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
        ring = _Ring(system, sub)
        fld = _Field(ring.params)
        gs = [(g, K) for g, K, c in dps if _compatible(c, sub)]
        gs = [(sp.sympify(g).xreplace(sub), K) for g, K in gs]
        gs = [(g, _cofactor(ring, g)[0]) for g, _ in gs if g.free_symbols & set(system.state)]
        gs = [(g, K) for g, K in gs if K is not None]
        basis = ring.basis(trig_order)
        cols, labels = [], []
        for g, K in gs:
            cols.append(ring.coeffs(K))
            labels.append(("b", g))
        for lab, b, _db in basis:
            cols.append(ring.coeffs(b * ring.Q))
            labels.append(("eta", lab))
        target = ring.coeffs(-ring.reduce(sp.cancel(ring.div * ring.Q)))
        keys = sorted({k for c in cols for k in c} | set(target))
        index = {k: i for i, k in enumerate(keys)}
        rows = [dict() for _ in keys]
        for j, c in enumerate(cols):
            for k, v in c.items():
                rows[index[k]][j] = fld.of(v)
        rhs = [fld.of(target.get(k, 0)) for k in keys]
        part, nbasis, used = _nullspace(rows, len(cols), fld, rhs)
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


def _compatible(cond, sub) -> bool:
    return all(k in sub and sp.cancel(sp.sympify(sub[k]) - v) == 0 for k, v in cond.items())


def _same_sub(a, b) -> bool:
    return set(map(str, a)) == set(map(str, b)) and all(
        sp.cancel(sp.sympify(a[k]) - b[k]) == 0 for k in a)


def _cofactor_expr(system, K, cond):
    ring = _Ring(system, cond)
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


# ---------------------------------------------------------------- symmetries
def symmetries(system: System, *, flips=()) -> list[Finding]:
    """Maps Z_i -> +-Z_i, t -> +-t + {0, period/2} (and p -> -p for the parameters in
    ``flips``) that carry solutions to solutions, other than the identity."""
    state, time = system.state, system.time
    half = system.period / 2 if system.period is not None else None
    shifts = [sp.Integer(0)] + ([half] if half is not None else [])
    out = []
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
                    for s, f in zip(ssigns, system.rhs, strict=True):
                        if not is_zero(s * f / tsign - f.xreplace(sub), numeric_fallback=False):
                            ok = False
                            break
                    if ok:
                        mapping = tuple((str(k), sp.sstr(v)) for k, v in sub.items() if k != v)
                        desc = ", ".join(f"{k} -> {v}" for k, v in mapping)
                        out.append(Finding("symmetry", system.form, None, (), desc, mapping))
    return out


def _implied(f: Finding, others) -> bool:
    """A Darboux polynomial found under conditions that a weaker-conditioned one (the same
    polynomial after substitution) already covers."""
    cond = dict(f.conditions)
    for g in others:
        if g is f or len(g.conditions) >= len(f.conditions):
            continue
        if set(dict(g.conditions).items()) <= set(cond.items()) and \
                sp.cancel(sp.sympify(g.expr).xreplace(cond) / f.expr).is_number:
            return True
    return False


# ---------------------------------------------------------------- everything
#: forms whose right-hand side has more operations than this are not searched by
#: ``report_settings`` (the search would take minutes); ``sleigh invariants`` still can
REPORT_SIZE_LIMIT = 100


def report_settings(model: Model) -> dict:
    """The search that REPORT.md shows: degree 2, trigonometric order 2, depth 2 on every
    form small enough (see REPORT_SIZE_LIMIT); a pure function of the model."""
    forms = []
    for s in model.forms:
        if sum(sp.count_ops(e) for e in s.rhs) <= REPORT_SIZE_LIMIT:
            forms.append(s.form)
    return {"degree": 2, "trig_order": _TRIG_DEFAULT, "depth": 2, "forms": forms,
            "max_terms": MAX_CONDITION_TERMS}

def search(model: Model, *, degree: int = 2, trig_order: int = _TRIG_DEFAULT, depth: int = 2,
           forms=None, flips=(), max_terms: int = MAX_CONDITION_TERMS) -> SearchReport:
    """Run every search on the law's forms (the dimensionless one when there is one, and the
    dimensional one for laws without it): integrals, Darboux polynomials, densities and
    symmetries."""
    if forms is None:
        forms = ["dimensionless"] if model.dimensionless is not None else ["dimensional"]
    rep = SearchReport(model.law.name, {"degree": degree, "trig_order": trig_order,
                                        "depth": depth, "forms": list(forms),
                                        "max_terms": max_terms})
    for form in forms:
        system = model.form(form)
        fl = tuple(p for p in system.parameters if str(p) in set(map(str, flips)))
        pruned: set = set()
        ints = first_integrals(system, degree=degree, trig_order=trig_order, depth=depth,
                               max_terms=max_terms, pruned=pruned)
        rep.findings += ints
        dens, rels = invariant_densities(system, trig_order=trig_order, depth=1,
                                         integrals=ints, max_terms=max_terms, pruned=pruned)
        rep.findings += [r for r in rels if not _implied(r, rels)] + dens
        rep.findings += symmetries(system, flips=fl)
        if pruned:
            rep.notes.append(f"{form}: {len(pruned)} parameter condition(s) g = 0 with more "
                             f"than {max_terms} terms in g were not explored (max_terms)")
    return rep


__all__ = ["Finding", "SearchReport", "darboux_polynomials", "first_integrals",
           "invariant_densities", "search", "symmetries"]


