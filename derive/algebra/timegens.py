"""The functions of time in a law's equations as generators of a polynomial ring.

Every angle a(t) whose sine or cosine occurs becomes one generator pair S = sin(a),
C = cos(a) with the relation S**2 + C**2 = 1:

* angles linear in time, k*t + c, are grouped by commensurate frequencies: sin(k*t) and
  sin(2*k*t) share the pair of the angle k*t (multiple angles are expanded), and an offset
  c becomes a constant pair of its own;
* other angles (compound arguments such as A*sin(Omega*t), or constants) get a pair per
  angle up to rational multiples, with the rate da/dt written in the ring;
* any other function of time (exp(sin(t)), a square root of a trigonometric polynomial,
  ...) is an opaque periodic coefficient: one more generator, with no relation.

Distinct pairs and opaque generators are treated as algebraically independent, which is
exact for the laws' functions (a nonlinear angle is transcendental over the harmonics of
the linear ones): an expression is zero when its numerator reduced modulo the relations is
the zero polynomial. Treating a generator as independent when it is not could only hide a
zero, never invent one.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from derive.errors import SearchError

_TRIG = (sp.sin, sp.cos)

#: one pair of symbols per angle, and one symbol per opaque function, shared by every
#: TimeGens (so that expressions written in the generators of one ring can be read back by
#: another ring of the same system)
_PAIRS: dict = {}
_OPAQUE: dict = {}
_REWRITE = (sp.tan, sp.cot, sp.sec, sp.csc)


@dataclass
class Pair:
    """sin and cos of one angle: symbols S, C; ``rate`` is d(angle)/dt in the ring (None
    when it is not a polynomial in the generators)."""
    angle: sp.Expr
    S: sp.Dummy
    C: sp.Dummy
    rate: sp.Expr | None = None
    linear: bool = False


@dataclass
class Opaque:
    """A function of time treated as an independent periodic coefficient."""
    func: sp.Expr
    sym: sp.Dummy
    rate: sp.Expr | None = None


def _rewrite(e: sp.Expr) -> sp.Expr:
    if e.has(*_REWRITE):
        e = e.rewrite(sp.sin) if not e.has(sp.cos) else e.rewrite(sp.cos)
        e = e.replace(lambda x: isinstance(x, _REWRITE), lambda x: x.rewrite(sp.sin))
    return e


def _ratio(a, b):
    """a/b when it is a rational number, else None."""
    try:
        q = sp.cancel(a / b)
    except (ZeroDivisionError, sp.PolynomialError):
        return None
    return q if q.is_Rational and q != 0 else None


def _rational_gcd(qs) -> sp.Rational:
    num = 0
    den = 1
    for q in qs:
        q = sp.Rational(q)
        num = sp.igcd(num, abs(q.p))
        den = sp.ilcm(den, q.q)
    return sp.Rational(num, den)


class TimeGens:
    """The generators of the functions of ``time`` that occur in ``exprs``."""

    def __init__(self, exprs, time: sp.Symbol):
        self.time = time
        self.pairs: list[Pair] = []
        self.opaque: list[Opaque] = []
        self._linear: list[tuple[Pair, sp.Expr]] = []   # (pair of base angle w*t, w)
        self._other: list[Pair] = []                    # base angles of the other pairs
        self._images: dict = {}
        exprs = [_rewrite(sp.sympify(e)) for e in exprs]
        for e in exprs:
            self._collect(e)
        for p in self.pairs:
            if not p.linear:
                p.rate = self._polynomial_rate(sp.diff(p.angle, time))
            else:
                p.rate = sp.diff(p.angle, time)
        for o in self.opaque:
            o.rate = self._polynomial_rate(sp.diff(o.func, time))

    # ------------------------------------------------------------ collection
    def _collect(self, e: sp.Expr) -> None:
        """Register the angles and opaque functions of ``e`` (inner ones first, so that the
        rate of a compound angle can be written in the ring)."""
        if not e.has(self.time) and not e.has(*_TRIG):
            return
        for a in e.args:
            self._collect(a)
        if isinstance(e, _TRIG):
            self._angle(e.args[0])
        elif e.has(self.time) and self._is_opaque(e):
            if not any(o.func == e for o in self.opaque):
                if e not in _OPAQUE:
                    _OPAQUE[e] = sp.Dummy(f"F{len(_OPAQUE)}")
                self.opaque.append(Opaque(e, _OPAQUE[e]))

    def _is_opaque(self, e) -> bool:
        if e.is_Pow:
            return not (e.exp.is_Integer)
        return isinstance(e, sp.Function) and not isinstance(e, _TRIG)

    def _angle(self, a: sp.Expr) -> None:
        a = sp.expand(a)
        if a.has(self.time):
            k = sp.diff(a, self.time)
            if not k.has(self.time):
                c = sp.expand(a - k * self.time)
                self._linear_angle(k)
                if c != 0:
                    self._other_angle(c)
                return
        self._other_angle(a)

    def _linear_angle(self, k) -> None:
        for i, (p, w) in enumerate(self._linear):
            q = _ratio(k, w)
            if q is not None:
                g = _rational_gcd([1, q])
                if g != 1:   # a finer base angle: w*g*t
                    self._linear[i] = (self._rebase(p, w * g * self.time), w * g)
                return
        p = Pair(k * self.time, *self._new_pair(k * self.time), linear=True)
        self.pairs.append(p)
        self._linear.append((p, k))

    def _other_angle(self, a) -> None:
        if a.is_number and (sp.sin(a).is_number and not sp.sin(a).has(sp.sin, sp.cos)):
            return   # sin and cos evaluate (a = pi/2 and the like)
        for i, p in enumerate(self._other):
            q = _ratio(a, p.angle)
            if q is not None:
                g = _rational_gcd([1, q])
                if g != 1:
                    self._other[i] = self._rebase(p, p.angle * g)
                return
        p = Pair(a, *self._new_pair(a))
        self.pairs.append(p)
        self._other.append(p)

    def _rebase(self, p: Pair, angle) -> Pair:
        p.angle = angle
        p.S, p.C = self._new_pair(angle)
        self._images.clear()
        return p

    def _new_pair(self, angle):
        if angle not in _PAIRS:
            i = len(_PAIRS)
            _PAIRS[angle] = (sp.Dummy(f"S{i}"), sp.Dummy(f"C{i}"))
        return _PAIRS[angle]

    def _polynomial_rate(self, d):
        if d == 0:
            return sp.Integer(0)
        try:
            r = self.to_gens(d, check=False)
        except SearchError:
            return None
        if r.has(self.time) or r.has(*_TRIG):
            return None
        num, den = sp.fraction(sp.together(r))
        if den.free_symbols & set(self.symbols):
            return None
        return sp.expand(r)

    # ------------------------------------------------------------ conversion
    @property
    def symbols(self) -> tuple:
        out = []
        for p in self.pairs:
            out += [p.S, p.C]
        return tuple(out) + tuple(o.sym for o in self.opaque)

    @property
    def main(self) -> Pair | None:
        """The pair of the first linear angle (the law's own angle), if any."""
        return self._linear[0][0] if self._linear else None

    def _image(self, atom) -> sp.Expr:
        if atom in self._images:
            return self._images[atom]
        fn, a = type(atom), sp.expand(atom.args[0])
        th = sp.Dummy("th")
        out = None
        if a.has(self.time):
            k = sp.diff(a, self.time)
            if not k.has(self.time):
                c = sp.expand(a - k * self.time)
                for p, w in self._linear:
                    q = _ratio(k, w)
                    if q is not None and q.is_Integer:
                        e = sp.expand_trig(fn(q * th + c)) if c != 0 else \
                            sp.expand_trig(fn(q * th))
                        e = e.xreplace({sp.sin(th): p.S, sp.cos(th): p.C})
                        out = self._constants(e)
                        break
        if out is None:
            for p in self._other:
                q = _ratio(a, p.angle)
                if q is not None and q.is_Integer:
                    e = sp.expand_trig(fn(q * th)).xreplace({sp.sin(th): p.S, sp.cos(th): p.C})
                    out = e
                    break
        if out is None:
            if not a.has(self.time) and not self._other_angle_known(a):
                return atom   # a number
            raise SearchError(f"the angle {sp.sstr(a)} is not one of the collected angles")
        self._images[atom] = out
        return out

    def _other_angle_known(self, a) -> bool:
        return any(_ratio(a, p.angle) is not None for p in self._other)

    def _constants(self, e):
        consts = {x for x in e.atoms(*_TRIG) if not x.has(self.time)}
        if not consts:
            return e
        return e.xreplace({x: self._image(x) for x in consts})

    def to_gens(self, e, *, check: bool = True) -> sp.Expr:
        """``e`` with every function of time replaced by generators (a rational function of
        the state, the parameters and the generators)."""
        e = _rewrite(sp.sympify(e))
        rep = {}
        for o in self.opaque:
            if e.has(o.func):
                rep[o.func] = o.sym
        for x in e.atoms(*_TRIG):
            if x.has(self.time) or self._other_angle_known(sp.expand(x.args[0])):
                img = self._image(x)
                if img is not x:
                    rep[x] = img
        out = e.xreplace(rep)
        if check and out.has(self.time):
            left = [x for x in sp.preorder_traversal(out)
                    if getattr(x, "has", None) and x.has(self.time) and not x.is_Symbol
                    and not x.is_Add and not x.is_Mul and not (x.is_Pow and x.exp.is_Integer)]
            what = sp.sstr(left[0]) if left else sp.sstr(self.time)
            raise SearchError(f"the search needs periodic functions of {self.time}; "
                              f"{what} is not one")
        return out

    def from_gens(self, e) -> sp.Expr:
        rep = {}
        for p in self.pairs:
            rep[p.S] = sp.sin(p.angle)
            rep[p.C] = sp.cos(p.angle)
        for o in self.opaque:
            rep[o.sym] = o.func
        return sp.sympify(e).xreplace(rep)

    def relations(self) -> list[tuple]:
        return [(p.S, p.C) for p in self.pairs]

    def dt(self, e) -> sp.Expr | None:
        """The derivative of ``e`` (a polynomial in the generators) through its time
        dependence; None when a generator it holds has no polynomial rate."""
        out = sp.Integer(0)
        for p in self.pairs:
            if e.has(p.S) or e.has(p.C):
                if p.rate is None:
                    return None
                out += (sp.diff(e, p.S) * p.C - sp.diff(e, p.C) * p.S) * p.rate
        for o in self.opaque:
            if e.has(o.sym):
                if o.rate is None:
                    return None
                out += sp.diff(e, o.sym) * o.rate
        return out


def reduce_relations(poly: sp.Poly, relations) -> sp.Poly:
    """``poly`` with C**2 replaced by 1 - S**2 for every pair (S, C) among its generators."""
    gens = poly.gens
    for S, C in relations:
        if C in gens and S in gens and poly.degree(C) >= 2:
            poly = poly.rem(sp.Poly(C**2 + S**2 - 1, *gens, domain=poly.domain))
    return poly


__all__ = ["Opaque", "Pair", "TimeGens", "reduce_relations"]
