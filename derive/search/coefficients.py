"""What the searches of derive.search share: the findings, the ring of a system's
equations (its functions of time as generators, derive.algebra.timegens), elimination over the
field of rational functions of the parameters that records its pivots, a modular rank
screening, and the parameter conditions to branch on.

Each linear system is solved over the field of rational functions of the parameters by
elimination that records its pivots. The rank can only drop where a pivot vanishes, so
the conditions under which more solutions exist are among the factors of the pivots:
each factor that can vanish in the physical region (tried numerically on the region of the
form) is solved for one parameter and the search repeated under it, to a given depth.
Before the exact elimination the system is evaluated at a random parameter point modulo a
prime: a full rank there proves that there is no solution for generic parameters (a leaf of
the search needs nothing more), and the rows independent there are the only ones the exact
elimination needs (its solutions are then checked against every row, exactly).
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass, field

import sympy as sp

from derive.algebra.radicals import field_element
from derive.algebra.timegens import TimeGens
from derive.algebra.zero import more_nodes_than
from derive.errors import SearchError
from derive.mechanics.model import System

_TRIG_DEFAULT = 2
_S, _C = sp.Dummy("S"), sp.Dummy("C")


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
    #: stages a --timeout budget stopped ("FORM: first integrals", ...), never finished
    unfinished: list[str] = field(default_factory=list)
    #: {"form", "reason"} for each form a search left out whole (e.g. too large)
    skipped: list[dict] = field(default_factory=list)


# ---------------------------------------------------------------- the ring of the system
class _Ring:
    """The system of one form written in the generators of its functions of time
    (derive.algebra.timegens: a pair S = sin, C = cos per independent angle, opaque coefficients
    for the rest), with a common denominator Q: f_i = N_i/Q. ``theta`` is the law's own
    angle kappa*t (the one the trigonometric coefficients of the search are built on) and
    S, C its pair. Polynomials are kept in sympy's sparse rings (``R``: state, generators,
    parameters over QQ), where expansion and the reduction by S**2 + C**2 = 1 are fast."""

    def __init__(self, system: System, sub: dict | None = None):
        self.system = system
        self._polys: dict = {}         # expression -> PolyElement, from expr_of
        self._reduced_memo: dict = {}  # expression -> reduced PolyElement (_reduced)
        self._Qdiv = None
        self.state = system.state
        self.time = system.time
        self.sub = dict(sub or {})
        self.params = tuple(p for p in system.parameters if p not in self.sub)
        rhs = [sp.sympify(e).xreplace(self.sub) for e in system.rhs]
        div = sp.sympify(system.divergence).xreplace(self.sub)
        if any(e.has(sp.nan, sp.zoo, sp.oo, -sp.oo) for e in rhs):
            raise ValueError("the system is undefined under this substitution")
        self.tg = TimeGens([*rhs, div], self.time)
        main = self.tg.main
        self.theta = main.angle if main is not None else None
        self.S, self.C = (main.S, main.C) if main is not None else (_S, _C)
        self.kappa = main.rate if main is not None else sp.Integer(0)
        self.tgens = self.tg.symbols
        self.f = [self.to_sc(e) for e in rhs]
        self.div = self.to_sc(div)
        extra = tuple(s for s in set().union(*(e.free_symbols for e in [*self.f, self.div]))
                      - set(self.state) - set(self.tgens) - set(self.params))
        self.params = self.params + tuple(sorted(extra, key=str))
        self.R = sp.polys.rings.ring((*self.state, *self.tgens, *self.params), sp.QQ)[0]
        self._n = len(self.state) + len(self.tgens)
        # (index of C, index of S) in the monomials, per angle, for reduce_p
        self._rel_index = [(self.R.symbols.index(C), self.R.symbols.index(S))
                           for S, C in self.tg.relations()]
        self._Qf: dict = {}            # monic reduced factor of Q -> exponent
        fracs = [self._fraction(e) for e in self.f]
        for _n, _c, fac in fracs:
            for key, k in fac.items():
                self._Qf[key] = max(self._Qf.get(key, 0), k)
        # the divergence's denominator, where sympy writes it with factors of its own (it
        # keeps a factor the right-hand side cancelled), is a part of Q too
        self._divfrac = self._fraction(self.to_sc(self.div))
        for key, k in self._divfrac[2].items():
            self._Qf[key] = max(self._Qf.get(key, 0), k)
        self.Qp = self.R.one
        for key, k in self._Qf.items():
            self.Qp *= key**k
        self.Np = [self._times_Q(n, c, fac) for n, c, fac in fracs]
        self._Q = self._N = None

    def expr_of(self, p):
        """The expression of a PolyElement of R, remembered so that :meth:`poly` of it is
        the element itself (not a new expansion of a large expression)."""
        e = p.as_expr()
        self._polys[e] = p
        return e

    def _fraction(self, e):
        """(numerator PolyElement, constant, {monic reduced factor: exponent}) of e: e is
        numerator / (constant * prod factor**exponent). An expression of more than
        WRITTEN_NODES nodes is read as written (:meth:`_written_fraction`)."""
        e = sp.sympify(e)
        if more_nodes_than(e, WRITTEN_NODES):
            return self._written_fraction(e)
        num, den = _as_fraction(e)
        const = sp.QQ(1)
        fac: dict = {}
        for b, k in _factor_powers(den).items():
            if b.is_Number:
                const *= sp.QQ.convert(b) ** k
                continue
            const *= self._key(self.poly(b), k, fac)
        return self._reduced(sp.sympify(num)), const, fac

    def _key(self, p, k: int, fac: dict):
        """The constant that p**k contributes to a denominator, its monic form entered in
        ``fac`` with exponent k (nothing where p is a constant)."""
        f = self.reduce_p(p)
        if f.is_ground:
            return f.LC ** k
        key = f.monic()
        fac[key] = fac.get(key, 0) + k
        return f.LC ** k

    def _written_fraction(self, e):
        """:meth:`_fraction` of a large expression, built in R from its tree: sums and
        products of fractions are combined with the denominators' factors as written
        (a sum's denominator is the largest power of each factor among its terms), so no
        sympy ``together`` runs over it (on a right-hand side with 60 harmonics, whose
        multiple-angle expansions have thousands of terms, that takes a minute)."""
        R = self.R
        memo: dict = {}

        def walk(x):
            if x in memo:
                return memo[x]
            if not _has_inverse(x):
                r = (self._reduced(x), sp.QQ(1), {})
            elif x.is_Mul or (x.is_Pow and x.exp.is_Integer and x.exp > 0):
                parts = [walk(a) for a in x.args] if x.is_Mul else [walk(x.base)] * int(x.exp)
                num, const, fac = R.one, sp.QQ(1), {}
                for n, c, f in parts:
                    num = self.reduce_p(num * n)
                    const *= c
                    for key, k in f.items():
                        fac[key] = fac.get(key, 0) + k
                r = (num, const, fac)
            elif x.is_Pow and x.exp.is_Integer and x.exp < 0:
                # (n / (c prod key**j))**-k = c**k prod key**(j k) / n**k
                n, c, f = walk(x.base)
                k = int(-x.exp)
                num = R(c ** k)
                for key, j in f.items():
                    num = self.reduce_p(num * key ** (j * k))
                fac: dict = {}
                r = (num, self._key(n, k, fac), fac)
            elif x.is_Add:
                parts = [walk(a) for a in x.args]
                common: dict = {}
                for _n, _c, f in parts:
                    for key, k in f.items():
                        common[key] = max(common.get(key, 0), k)
                num = R.zero
                for n, c, f in parts:
                    num += self._over(n, c, f, common)
                r = (num, sp.QQ(1), common)
            else:
                raise SearchError(f"{self.system.form}: not a rational function of the state "
                                  f"and the functions of time: {_short(x)}")
            memo[x] = r
            return r

        num, const, fac = walk(e)
        return self.reduce_p(num), const, fac

    def _reduced(self, e):
        """poly(e) reduced by the relations, reduced after every product too: a product
        of sums of multiple-angle expansions keeps C**k, k <= 1, on its way (the normal form
        is the same as reducing once at the end). Remembered per ring: a written
        right-hand side holds the same long sums many times."""
        if not self._rel_index:
            return self.poly(e)
        hit = self._reduced_memo.get(e)
        if hit is None:
            hit = self._reduced_memo[e] = self._reduced_new(e)
        return hit

    def _reduced_new(self, e):
        R = self.R
        if e.is_Add:
            acc = R.zero
            for a in e.args:
                acc += self._reduced(a)
            return acc
        if e.is_Mul:
            parts = [self._reduced(a) for a in e.args]
            parts.sort(key=len)
            acc = parts[0]
            for q in parts[1:]:
                acc = acc * q
                if len(acc) > 64:
                    acc = self.reduce_p(acc)
            return self.reduce_p(acc)
        if e.is_Pow and e.exp.is_Integer and e.exp > 1:
            base = self._reduced(e.base)
            acc = base
            for _ in range(int(e.exp) - 1):
                acc = self.reduce_p(acc * base)
            return acc
        return self.poly(e)

    def _times_Q(self, num, const, fac):
        return self._over(num, const, fac, self._Qf)

    def _over(self, num, const, fac, common: dict):
        """The numerator of num / (const * prod key**fac[key]) over the denominator
        prod key**common[key], reduced (a denominator that does not divide it is an error)."""
        rest = num * (1 / const) if const != 1 else num
        for key, k in common.items():
            d = k - fac.get(key, 0)
            if d < 0:
                raise ValueError("a denominator does not divide the common denominator")
            if d:
                rest *= key**d
        if any(key not in common for key in fac):
            raise ValueError("a denominator does not divide the common denominator")
        return self.reduce_p(rest)

    def Q_div(self):
        """Q times the divergence, reduced (a PolyElement of R; built once)."""
        if self._Qdiv is None:
            self._Qdiv = self._times_Q(*self._divfrac)
        return self._Qdiv

    # sympy views of the common denominator and numerators (for the Darboux search)
    @property
    def Q(self):
        if self._Q is None:
            self._Q = self.Qp.as_expr()
        return self._Q

    @property
    def N(self):
        if self._N is None:
            self._N = [p.as_expr() for p in self.Np]
        return self._N

    def poly(self, e):
        """``e`` (a polynomial in the state, the generators and the parameters) in R."""
        e = sp.sympify(e)
        hit = self._polys.get(e)
        if hit is not None:
            return hit
        try:
            return self.R.from_expr(e) if not e.is_Number else self.R(e)
        except (ValueError, sp.CoercionFailed) as exc:
            raise SearchError(f"{self.system.form}: not a polynomial in the state and the "
                              f"functions of time: {_short(e)}") from exc

    def reduce_p(self, p):
        """p with C**2 replaced by 1 - S**2 for every angle (a PolyElement of R), term by
        term: C**k = C**(k % 2) * sum_l binomial(h, l) * (-S**2)**l with h = k // 2."""
        for i, j in self._rel_index:
            if not any(m[i] >= 2 for m in p.keys()):
                continue
            acc: dict = {}
            for m, c in p.items():
                k = m[i]
                if k < 2:
                    acc[m] = acc.get(m, 0) + c
                    continue
                h = k // 2
                base = list(m)
                base[i] = k % 2
                for l_ in range(h + 1):
                    mm = list(base)
                    mm[j] += 2 * l_
                    key = tuple(mm)
                    acc[key] = acc.get(key, 0) + c * (math.comb(h, l_) * (-1) ** l_)
            p = self.R.from_dict({m: self.R.domain.convert(c) for m, c in acc.items() if c})
        return p

    def specialise(self, sub: dict) -> _Ring:
        """The same system with parameters substituted (a fresh ring)."""
        return _Ring(self.system, {**{k: sp.sympify(v).xreplace(sub) for k, v in self.sub.items()},
                                   **sub})

    @classmethod
    def of(cls, system: System, sub: dict | None = None) -> _Ring:
        """The ring of ``system`` under ``sub``, built once per search (:data:`_RINGS`): the
        stages of one search (integrals, Darboux polynomials, densities) share it, and a
        ring is never changed once built."""
        key = (id(system), tuple(sorted((str(k), sp.srepr(sp.sympify(v)))
                                        for k, v in (sub or {}).items())))
        hit = _RINGS.get(key)
        if hit is not None and hit[0] is system:
            return hit[1]
        ring = cls(system, sub)
        _RINGS[key] = (system, ring)
        return ring

    def to_sc(self, e):
        return self.tg.to_gens(e)

    def reduce(self, p):
        """A sympy polynomial in state, generators (and parameters) reduced by the relations,
        as an expression."""
        p = sp.sympify(p)
        try:
            pp = self.poly(p)
        except SearchError:
            num, den = sp.fraction(sp.together(p))
            if den.free_symbols & (set(self.state) | set(self.tgens)):
                raise
            return sp.expand(self.reduce_p(self.poly(num)).as_expr() / den)
        return self.reduce_p(pp).as_expr()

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
        return self.tg.from_gens(e)

    def dt_gens(self, e):
        """d/dt of ``e`` through the functions of time it holds (None when one of them has
        no polynomial rate)."""
        return self.tg.dt(e)

    def coeffs_p(self, p) -> dict:
        """{monomial in (state, generators): PolyElement in the parameters} of a reduced
        PolyElement of R."""
        n = self._n
        out: dict = {}
        for m, c in p.items():
            out.setdefault(m[:n], {})[m[n:]] = c
        return out

    def coeffs_field(self, p, fld: _Field) -> dict:
        """{monomial in (state, generators): element of ``fld``} of a polynomial (a
        PolyElement of R or an expression), its coefficients taken from the sparse ring
        without an expression in between; as ``fld.of`` of :meth:`coeffs`."""
        e = p
        if not isinstance(p, sp.polys.rings.PolyElement):
            try:
                p = self.poly(p)
            except SearchError:
                p = None
        if p is None or fld.params != self.params:
            if p is not None:
                e = p.as_expr()
            return {k: x for k, v in self.coeffs(e).items() if (x := fld.of(v))}
        p = self.reduce_p(p)
        K = fld.K
        ring = K.field.ring if fld.params else None
        out = {}
        for k, terms in self.coeffs_p(p).items():
            if ring is None:
                x = K.convert(sum(terms.values(), sp.QQ(0)))
            else:
                x = K.field.field_new(ring.from_dict(dict(terms)))
            if x:
                out[k] = x
        return out

    def coeffs(self, p) -> dict:
        """{monomial in (state, generators): coefficient expression in the parameters}."""
        p = sp.sympify(p)
        if p == 0:
            return {}
        try:
            pp = self.reduce_p(self.poly(p))
            den = sp.Integer(1)
        except SearchError:
            num, den = sp.fraction(sp.together(p))
            pp = self.reduce_p(self.poly(num))
        syms = self.params
        out = {}
        for m, terms in self.coeffs_p(pp).items():
            e = sp.Add(*(sp.Rational(c.numerator, c.denominator) *
                         sp.Mul(*(s**k for s, k in zip(syms, mm, strict=True)))
                         for mm, c in terms.items()))
            out[m] = e / den if den != 1 else e
        return out


#: the rings built by the search now running ({(id(system), sub): (system, ring)}; the
#: system is held so that its id is not reused), emptied when a search starts
_RINGS: dict = {}

#: a right-hand side (in the generators) of more nodes than this is made a fraction in the
#: ring from its tree (:meth:`_Ring._written_fraction`) rather than by sympy's together; the
#: shipped laws' have fewer than 5000
WRITTEN_NODES = 20000


def _as_fraction(e):
    """(numerator, denominator) of e: read off a product of polynomials and inverse powers
    of polynomials as it stands (the derived right-hand sides are written so), else by
    sympy's together."""
    if e.is_Mul:
        num, den = [], []
        for f in e.args:
            if f.is_Pow and f.exp.is_Integer and f.exp < 0:
                if _has_inverse(f.base):
                    break
                den.append(f.base ** -f.exp)
            elif _has_inverse(f):
                break
            else:
                num.append(f)
        else:
            return sp.Mul(*num), sp.Mul(*den)
    return sp.fraction(sp.together(e))


def _has_inverse(e) -> bool:
    return any(not (p.exp.is_Integer and p.exp > 0) for p in e.atoms(sp.Pow))


def _factor_powers(d) -> dict:
    """A denominator as {factor: exponent} (as sympy writes the product, no factoring)."""
    out: dict = {}
    for f in sp.Mul.make_args(d):
        if f.is_Number:
            out[f] = out.get(f, 0) + 1
            continue
        b, k = (f.base, f.exp) if f.is_Pow and f.exp.is_Integer else (f, 1)
        out[b] = out.get(b, 0) + int(k)
    return out


def _short(e, width: int = 60) -> str:
    s = sp.sstr(e)
    return s if len(s) <= width else s[: width - 3] + "..."


# ---------------------------------------------------------------- modular screening
#: the prime of the modular rank screening
PRIME = 2**61 - 1


class _Modular:
    """Evaluation of coefficient polynomials at one random point of the parameters modulo a
    prime: ranks there are lower bounds of the generic rank (so a full rank there proves a
    full rank for generic parameters) and select generically independent rows."""

    def __init__(self, params, seed: int = 17):
        rng = random.Random(seed)
        self.params = tuple(params)
        self.vals = [rng.randrange(2, PRIME - 1) for _ in self.params]

    def of_field(self, x, fld) -> int | None:
        if not fld.params:
            return self._rat(x)
        n = self._poly(x.numer)
        d = self._poly(x.denom)
        if d == 0:
            return None
        return n * pow(d, PRIME - 2, PRIME) % PRIME

    def _rat(self, c) -> int:
        c = sp.QQ.convert(c) if not hasattr(c, "numerator") else c
        return int(c.numerator) % PRIME * pow(int(c.denominator) % PRIME, PRIME - 2, PRIME) % PRIME

    def _poly(self, p) -> int:
        syms = p.ring.symbols
        idx = [self.params.index(s) for s in syms]
        vals = [self.vals[i] for i in idx]
        tot = 0
        for m, c in p.items():
            v = self._rat(c)
            for x, k in zip(vals, m, strict=True):
                if k:
                    v = v * pow(x, k, PRIME) % PRIME
            tot += v
        return tot % PRIME


def modular_rank(rows: list[dict], order=None):
    """Rank of rows {column: int mod PRIME}, processing them in ``order``; the indices of
    the rows that raised the rank."""
    piv: dict[int, dict] = {}
    chosen = []
    for idx in (order if order is not None else range(len(rows))):
        r = {c: v % PRIME for c, v in rows[idx].items() if v % PRIME}
        while r:
            col = min(r)
            if col not in piv:
                inv = pow(r[col], PRIME - 2, PRIME)
                piv[col] = {c: v * inv % PRIME for c, v in r.items()}
                chosen.append(idx)
                break
            f = r[col]
            for c, v in piv[col].items():
                nv = (r.get(c, 0) - f * v) % PRIME
                if nv:
                    r[c] = nv
                else:
                    r.pop(c, None)
    return len(piv), chosen


# ---------------------------------------------------------------- rational substitution
class RationalSubstitution:
    """Parameters p = n_p/d_p (elements of the field of the ``kept`` parameters, ``values``
    in the order of ``params``) put into polynomials {monomial in ``params``: rational},
    in sympy's sparse ring ``ring`` of the kept parameters: over the common denominator D,
    sum_mu c_mu(kept) * prod p**mu is sum_mu c_mu * prod (n_p D/d_p)**mu_p * D**(d - |mu|)
    over D**d, d its largest degree in the substituted parameters. The polynomial vanishes
    under the substitution exactly when that numerator is 0."""

    def __init__(self, params, sub, kept, ring, values):
        self.ring = ring
        self.subbed = [i for i, p in enumerate(params) if p in sub]
        keep = [i for i, p in enumerate(params) if p in kept]
        self.at = list(zip(keep, [list(kept).index(params[i]) for i in keep], strict=True))
        self.nkept = len(kept)
        D = ring.one
        for v in values:
            D = D.lcm(v.denom)
        self.nums = [v.numer * D.quo(v.denom) for v in values]
        self.D = D
        self._pows: dict = {}
        self._dpow = [ring.one]

    def power(self, mu):
        if mu not in self._pows:
            acc = self.ring.one
            for n, k in zip(self.nums, mu, strict=True):
                if k:
                    acc *= n**k
            self._pows[mu] = acc
        return self._pows[mu]

    def dpow(self, j):
        while len(self._dpow) <= j:
            self._dpow.append(self._dpow[-1] * self.D)
        return self._dpow[j]

    def numerator(self, terms: dict):
        """(numerator, d) of the polynomial ``terms`` under the substitution: it equals
        numerator / D**d."""
        groups: dict = {}
        for m, v in terms.items():
            mu = tuple(m[i] for i in self.subbed)
            mono = [0] * self.nkept
            for i, j in self.at:
                mono[j] = m[i]
            g = groups.setdefault(mu, {})
            t = tuple(mono)
            g[t] = g.get(t, 0) + v
        top = max((sum(mu) for mu in groups), default=0)
        num = self.ring.zero
        for mu, g in groups.items():
            num += self.ring.from_dict(g) * self.power(mu) * self.dpow(top - sum(mu))
        return num, top


# ---------------------------------------------------------------- parametric elimination
class _Field:
    def __init__(self, params):
        self.params = tuple(params)
        self.K = sp.QQ.frac_field(*self.params) if self.params else sp.QQ

    def of(self, e):
        if not self.params:
            return self.K.from_sympy(sp.sympify(e))
        # numerator and denominator once as polynomials, one cancellation (derive.algebra.radicals)
        return field_element(self.K.field, sp.sympify(e))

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


def _compatible(cond, sub) -> bool:
    return all(k in sub and sp.cancel(sp.sympify(sub[k]) - v) == 0 for k, v in cond.items())


def _same_sub(a, b) -> bool:
    return set(map(str, a)) == set(map(str, b)) and all(
        sp.cancel(sp.sympify(a[k]) - b[k]) == 0 for k in a)


#: linear systems whose entries hold more terms than this in all are solved with the modular
#: screening (solve_screened); smaller ones, the shipped laws' densities among them, by
#: elimination of every row
SCREEN_TERMS = 20000

#: above this many terms in all, a linear system is not eliminated exactly just to find the
#: conditions to branch on (a 15-parameter law at the root of the search): the branch is
#: searched for generic parameters only and counted in UNEXPLORED, which the search notes
EXACT_TERMS = 30000
UNEXPLORED: list = []

#: with more parameters than this, the exact elimination for conditions is limited to
#: EXACT_TERMS_MANY terms (rational functions in many parameters swell fast)
MANY_PARAMS = 8
EXACT_TERMS_MANY = 2000


def too_large(total: int, fld: _Field) -> bool:
    """Whether a system of ``total`` terms is too large to eliminate exactly for conditions."""
    return total > (EXACT_TERMS if len(fld.params) <= MANY_PARAMS else EXACT_TERMS_MANY)


def _entry_size(x, fld) -> int:
    if not fld.params:
        return 1
    return len(x.numer) + len(x.denom)


def solve_screened(rows, ncols: int, fld: _Field, rhs, *, need_pivots: bool):
    """Like _nullspace(rows, ncols, fld, rhs) for large systems: the augmented system at a
    random point modulo a prime selects the rows to eliminate exactly. When A has full
    column rank there and [A | b] a larger one, the system has no solution for generic
    parameters (exactly: ranks at a point are lower bounds), which is all a leaf needs. The
    exact elimination runs on the rows independent at that point; an inconsistent subsystem
    is an inconsistent system, and a solution of it is checked against every row."""
    total = sum(_entry_size(v, fld) for r in rows for v in r.values())
    if total <= SCREEN_TERMS and len(fld.params) <= MANY_PARAMS:
        return _nullspace(rows, ncols, fld, rhs)
    mod = _Modular(fld.params)
    mA, mAb = [], []
    for r, b in zip(rows, rhs, strict=True):
        m = {}
        for c, v in r.items():
            x = mod.of_field(v, fld)
            if x is None:
                return _nullspace(rows, ncols, fld, rhs)
            if x:
                m[c] = x
        xb = mod.of_field(b, fld) if b else 0
        if xb is None:
            return _nullspace(rows, ncols, fld, rhs)
        mA.append(m)
        mAb.append({**m, ncols: xb} if xb else dict(m))
    order = sorted(range(len(rows)),
                   key=lambda i: sum(_entry_size(v, fld) for v in rows[i].values()))
    rA, _ = modular_rank(mA, order)
    rAb, chosen = modular_rank(mAb, order)
    if need_pivots and too_large(total, fld):
        UNEXPLORED.append(total)
        need_pivots = False
    if rA == ncols and rAb > rA and not need_pivots:
        return None, [], []
    idx = sorted(chosen)
    part, basis, used = _nullspace([rows[i] for i in idx], ncols, fld, [rhs[i] for i in idx])
    if part is None:
        return None, basis, used
    K = fld.K
    chosen_set = set(idx)
    for i, r in enumerate(rows):
        if i in chosen_set:
            continue
        tot = K.zero
        for c, v in r.items():
            if part[c]:
                tot += v * part[c]
        ok = tot == rhs[i]
        for vec in basis:
            if not ok:
                break
            t2 = K.zero
            for c, v in r.items():
                if vec[c]:
                    t2 += v * vec[c]
            ok = not t2
        if not ok:
            return _nullspace(rows, ncols, fld, rhs)
    return part, basis, used
