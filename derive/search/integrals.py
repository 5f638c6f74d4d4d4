"""First integrals polynomial in the state up to a degree, with coefficients that are
trigonometric polynomials in the law's angle (constants for an autonomous law): unknown
coefficients, and dF/dt = 0 multiplied by the common denominator of the system becomes a
linear system for them, one equation per monomial in the state and the generators of the
functions of time (derive.algebra.timegens); other functions of time in the system are opaque
coefficients of those equations.
"""

from __future__ import annotations

import itertools
import random

import sympy as sp

from derive.algebra.zero import is_zero
from derive.errors import SearchError
from derive.mechanics.model import System
from derive.progress import PROGRESS
from derive.search.coefficients import (
    _TRIG_DEFAULT,
    MAX_CONDITION_TERMS,
    PRIME,
    UNEXPLORED,
    Finding,
    RationalSubstitution,
    _candidate_conditions,
    _debug,
    _feasibility,
    _Field,
    _Modular,
    _nullspace,
    _Ring,
    modular_rank,
    too_large,
)


def _monomials(state, degree):
    out = []
    for d in range(1, degree + 1):
        for combo in itertools.combinations_with_replacement(state, d):
            out.append(sp.Mul(*combo))
    return out


def _integral_system(ring: _Ring, degree: int, order: int):
    """The columns (one per unknown: {monomial: {parameter monomial: rational}}) and their
    labels (monomial times basis function of time)."""
    R = ring.R
    monos = _monomials(ring.state, degree)
    basis = [(lab, sc, ring.poly(sc), ring.poly(dsc)) for lab, sc, dsc in ring.basis(order)]
    kappa = ring.poly(ring.kappa)
    QK = ring.Qp * kappa
    cols, labels = [], []
    for mono in monos:
        mp = ring.poly(mono)
        flow = R.zero
        for z, n in zip(ring.state, ring.Np, strict=True):
            dz = mp.diff(R.gens[ring.R.symbols.index(z)])
            if dz:
                flow += dz * n
        for _lab, sc, b, db in basis:
            e = ring.reduce_p(QK * db * mp + b * flow)
            cols.append(ring.coeffs_p(e))
            labels.append(mono * ring.from_sc(sc))
    return cols, labels


class _Entries:
    """Coefficients {parameter monomial: rational} as field elements under a substitution."""

    def __init__(self, params):
        self.params = tuple(params)

    def convert(self, cols, sub, fld: _Field):
        K = fld.K
        if not sub and fld.params == self.params:
            ring = K.field.ring if fld.params else None
            out = []
            for c in cols:
                d = {}
                for k, terms in c.items():
                    if ring is None:
                        v = sum(terms.values(), sp.QQ(0))
                        x = K.convert(v)
                    else:
                        x = K.field.field_new(ring.from_dict(dict(terms)))
                    if x:
                        d[k] = x
                out.append(d)
            return out
        if all(sp.sympify(v).is_polynomial(*fld.params) and not
               (sp.sympify(v).free_symbols - set(fld.params)) for v in sub.values()):
            return self._compose(cols, sub, fld)
        if fld.params and not any(sp.sympify(v).free_symbols - set(fld.params)
                                  for v in sub.values()):
            try:
                return self._compose_rational(cols, sub, fld)
            except (ZeroDivisionError, sp.PolynomialError, sp.CoercionFailed):
                pass
        out = []
        for c in cols:
            d = {}
            for k, terms in c.items():
                e = sp.Add(*(sp.Rational(v.numerator, v.denominator) *
                             sp.Mul(*(s**n for s, n in zip(self.params, m, strict=True)))
                             for m, v in terms.items()))
                x = fld.of(sp.sympify(e).xreplace(sub))
                if x:
                    d[k] = x
            out.append(d)
        return out

    def _compose_rational(self, cols, sub, fld: _Field):
        """Rational substitutions in the sparse rings (coefficients.RationalSubstitution:
        one numerator over a power of the common denominator, one cancellation per
        entry)."""
        K = fld.K
        rs = RationalSubstitution(self.params, sub, fld.params, K.field.ring,
                                  [fld.of(sub[p]) for p in self.params if p in sub])
        out = []
        for c in cols:
            d = {}
            for k, terms in c.items():
                num, top = rs.numerator(terms)
                if not num:
                    continue
                x = K.field.new(num, rs.dpow(top))
                if x:
                    d[k] = x
            out.append(d)
        return out

    def _compose(self, cols, sub, fld: _Field):
        """Polynomial substitutions, done in sympy's sparse ring of the parameters."""
        R = sp.polys.rings.ring(self.params, sp.QQ)[0]
        pairs = [(R.gens[self.params.index(p)], R.from_expr(sp.sympify(v)) if v != 0 else R.zero)
                 for p, v in sub.items() if p in self.params]
        keep = [i for i, p in enumerate(self.params) if p in fld.params]
        K = fld.K
        ring = K.field.ring if fld.params else None
        out = []
        for c in cols:
            d = {}
            for k, terms in c.items():
                q = R.from_dict(dict(terms))
                if pairs:
                    q = q.compose(pairs)
                if not q:
                    continue
                if ring is None:
                    x = K.convert(q.LC if q.is_ground else q.coeff(1))
                else:
                    x = K.field.field_new(ring.from_dict(
                        {tuple(m[i] for i in keep): v for m, v in q.items()}))
                if x:
                    d[k] = x
            out.append(d)
        return out


def _rows(cols):
    keys = sorted({k for c in cols for k in c})
    index = {k: i for i, k in enumerate(keys)}
    rows = [dict() for _ in keys]
    for j, c in enumerate(cols):
        for k, v in c.items():
            rows[index[k]][j] = v
    return rows, index


def _size(x, fld) -> int:
    if not fld.params:
        return 1
    return len(x.numer) + len(x.denom)


def _solve_screened(rows, ncols, fld: _Field, *, need_pivots: bool):
    """(basis, pivots) of the nullspace of ``rows`` over the field, or None for the basis
    when a full rank at a random point modulo a prime shows there is none and no pivots are
    needed. The exact elimination runs on the rows independent at that point (the simplest
    first); its basis is then checked against every row exactly, and the whole system is
    eliminated when the check fails (the point was special)."""
    mod = _Modular(fld.params)
    mrows = []
    for r in rows:
        m = {}
        for c, v in r.items():
            x = mod.of_field(v, fld)
            if x is None:
                mrows = None
                break
            if x:
                m[c] = x
        if mrows is None:
            break
        mrows.append(m)
    if mrows is None:                 # a pole at the point: no screening
        _p, basis, used = _nullspace(rows, ncols, fld)
        return basis, used
    order = sorted(range(len(rows)), key=lambda i: sum(_size(v, fld) for v in rows[i].values()))
    rank, chosen = modular_rank(mrows, order)
    total = sum(_size(v, fld) for r in rows for v in r.values())
    if need_pivots and too_large(total, fld):
        UNEXPLORED.append(total)
        need_pivots = False
    if rank == ncols and not need_pivots:
        return [], []
    sub_rows = [rows[i] for i in sorted(chosen)]
    _p, basis, used = _nullspace(sub_rows, ncols, fld)
    if basis and len(chosen) < len(rows):
        chosen_set = set(chosen)
        for i, r in enumerate(rows):
            if i in chosen_set:
                continue
            for vec in basis:
                tot = fld.K.zero
                for c, v in r.items():
                    if vec[c]:
                        tot += v * vec[c]
                if tot:
                    _p, basis, used = _nullspace(rows, ncols, fld)
                    return basis, used
    return basis, used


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
    ring0 = _Ring.of(system)
    if ring0.params:
        # the root system's entries hold at least the terms of the numerators N_i (the
        # columns z_i * 1); above the exact-elimination bound the root needs only its rank
        lower = sum(len(n) for n in ring0.Np)
        big = too_large(lower, _Field(ring0.params))
        if (big or depth <= 0) and _full_rank_at_a_point(system, ring0, degree, trig_order):
            if big and depth > 0:
                UNEXPLORED.append(lower)
            return []
    cols0, labels0 = _integral_system(ring0, degree, trig_order)
    entries = _Entries(ring0.params)
    branches = [0]

    def run(sub: dict, level: int, parent_dim: int, parent_vecs):
        key = tuple(sorted((str(k), sp.srepr(v)) for k, v in sub.items()))
        if key in seen_subs:
            return
        seen_subs.add(key)
        branches[0] += 1
        PROGRESS.say(f"{system.form}: first integrals, degree <= {degree}: branch "
                     f"{branches[0]} ({len(sub)} condition(s))")
        try:
            params = tuple(p for p in ring0.params if p not in sub)
            fld = _Field(params)
            cols = entries.convert(cols0, sub, fld)
            labels = [lab.xreplace(sub) for lab in labels0]
            rows, _ = _rows(cols)
        except (ValueError, ZeroDivisionError, sp.PolynomialError) as exc:
            _debug(f"skipped {sub}: {exc}")
            return
        _debug(f"branch {sub}: {len(rows)} x {len(cols)}")
        basis, used = _solve_screened(rows, len(cols), fld, need_pivots=level > 0)
        if len(basis) > parent_dim:
            new = _new_directions(basis, parent_vecs, fld, sub)
            for vec in new:
                F = _vector_expr(vec, labels, fld, ring0)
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


def _full_rank_at_a_point(system: System, ring0: _Ring, degree: int, order: int,
                          seed: int = 23) -> bool:
    """True when the system of the integrals has full column rank modulo PRIME at a random
    integer point of the parameters, built there from the start (a ring without parameters,
    a few terms where the generic one has 10**5): the rank at a point is a lower bound of
    the generic rank, as the system at the point is the generic one evaluated there up to a
    factor of the common denominator, so no integral exists for generic parameters. False
    when the point is a pole or its functions of time are not the generic ones specialised
    (the caller then builds the generic system)."""
    rng = random.Random(seed)
    sub = {p: sp.Integer(rng.randrange(2, 2**31)) for p in ring0.params}
    try:
        ring = _Ring(system, sub)
    except (ValueError, ZeroDivisionError, sp.PolynomialError, SearchError):
        return False
    if ring.params or len(ring.tgens) != len(ring0.tgens) or (
            (ring.theta is None) != (ring0.theta is None)) or (
            ring.theta is not None and sp.expand(ring.theta - ring0.theta.xreplace(sub)) != 0):
        return False
    cols, _labels = _integral_system(ring, degree, order)
    mod = _Modular(())
    rows: dict = {}
    for j, c in enumerate(cols):
        for k, terms in c.items():
            v = sum(terms.values(), sp.QQ(0))
            if int(v.denominator) % PRIME == 0:
                return False          # not a residue modulo the prime: no proof here
            x = mod._rat(v)
            if x:
                rows.setdefault(k, {})[j] = x
    rank, _chosen = modular_rank(list(rows.values()))
    return rank == len(cols)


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


