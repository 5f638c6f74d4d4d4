"""Claims of a law proved or refuted from its derivation.

A law file states what the paper says about it in ``[[claims]]`` tables; ``verify(model)``
decides each one from the derived equations (never from the printed ones) and returns a
:class:`Result` per claim: ``proved``, ``refuted`` or ``not_checkable``, each with the
reason. ``sleigh verify`` compares every status with the one the law file expects.

Format of a claim
=================

Keys of every claim (docs/laws.md's ``id kind form expr when`` and the ones below)::

    id       = "eq31"            # the paper's label where it has one, else section + name
    kind     = "lyapunov"        # first_integral | invariant_relation | invariant_measure |
                                 # lyapunov | involution | average | equation
    form     = "dimensionless"   # or "dimensional" (default dimensionless)
    expected = "proved"          # what verification must give: proved | refuted |
                                 # not_checkable (default proved)
    paper    = "eq30 (4.2), eq31 (4.3)"   # the paper's label text, for the report
    note     = "..."             # why, for the report (e.g. why a claim is refuted)
    paper_error = true           # the paper prints this and it is wrong (the report lists
                                 # these as discrepancies; other refuted claims are checks
                                 # that a condition is necessary)
    when     = { delta = "0" }   # a specialisation of parameters
    symbols  = { k_plus = 1.5 }  # extra constants of the claim, with a value for numerics
    define   = { B = "sqrt(mu*(1 - mu)/J)" }   # local names, defined in order
    assume   = ["delta > 0", "J > 0", "0 < mu < 1", "k_plus > 1"]   # on parameters

Names in expressions: the form's state, time and parameters (for the dimensional form the
law's parameters, fixed values included), the configuration variables (``phi x y`` or
``phi X Y``), the claim's ``symbols`` and ``define`` names, and the derived quantities:

    dZ1 dZ2 (dP dM), dphi dX dY (dx dy)   right-hand sides of the system
    v1 omega                             the platform velocities in the state
    div                                  the divergence of the reduced system
    region1 region2 ...                  the physical conditions (each > 0)
    m c1 c2 I k, c1_t c1_tt c2_t c2_tt I_t k_t k_tt, T   (dimensional form) the functions
                                         of time eq001 (1.4), their derivatives, and the
                                         kinetic energy on the constraint

With ``over = "velocities"`` (equations only) ``v1 v2 omega`` are free velocities and
``P M T`` the momenta and kinetic energy as functions of them (eq02 (1.6)).

Keys of each kind:

* ``first_integral``: ``expr`` F; proved when dF/dt = F_t + grad F . f vanishes
  identically.
* ``invariant_relation``: ``expr`` F; proved when dF/dt vanishes on F = 0 (F is solved for
  a variable it is linear in).
* ``invariant_measure``: ``expr`` the density rho; proved when d rho/dt + div(rho f) = 0.
  The singular set (factors of the denominator) is analysed: invariant or not, filled
  with fixed points or not; ``singular = ["Z2"]`` and ``fixed_points = true`` state what
  the paper says about it.
* ``lyapunov``: ``expr`` F; its derivative along the flow, factored; ``derivative`` a
  printed derivative compared with it; ``regions = [{ state = "Z1 > 0", params =
  "alpha < 0", sign = "positive", split = "alpha" }]`` the sign of the derivative on
  regions (for all time; ``split`` names a parameter along which the engine may
  subdivide); ``cases = { parameter = "alpha", splits = ["Z1 > 0", "Z1 < 0"], expected =
  [{ from = "-oo", to = "0", "Z1 > 0" = "positive", "Z1 < 0" = "negative" }, ...] }`` the
  intervals of one parameter on which the sign is definite, computed without being told
  and compared with the list; ``grows_on = { state = "Z1 > 0", parameter = "alpha",
  intervals = [["-oo", "0"], ...] }`` the union of the intervals where the derivative is
  positive on that half-plane.
* ``involution``: ``map = { Z1 = "-Z1", tau = "-tau", delta = "-delta" }`` a map of state,
  time (t -> +-t + c) and parameters; proved when it carries solutions to solutions.
* ``average``: ``expr`` and ``closed_form``: the mean over one period (state variables held
  fixed) computed in closed form (derive.averages) and compared.
* ``equation``: a printed equation. ``lhs`` (an expression in the derived quantities) or
  ``flow_derivative_of`` (F: the left-hand side is dF/dt along the flow), and ``rhs`` the
  printed right-hand side; lists for several equations. ``solution = { Z1 = "...", Z2 =
  "C0" }`` instead checks a printed solution. ``on = "omega"`` restricts to a relation;
  ``compare`` is ``identical`` (default), ``positive_multiple`` (under ``assume``) or
  ``gradient`` (equal up to terms free of the velocities). ``regions`` states the sign of
  the first left-hand side; ``examples = [{ label = "fig42a", alpha = -0.5, ... }]``
  evaluates the first left-hand side at parameter values for the report.

A claim whose printed formula disagrees with the derivation is refuted with both forms
and a numeric check at a random point in the detail; a claim is never loosened to pass.
"""

from __future__ import annotations

import random
from dataclasses import dataclass, field

import sympy as sp

from . import averages, radicals, signs
from .claims import Claim, read_claims
from .errors import LawError
from .expr import parse_expr
from .law import I, M, P, c1, c2, k, m, omega, t, v1, v2
from .model import Model
from .simplify import EXPANSION_BUDGET
from .simplify import is_zero as _rational_zero

PROVED, REFUTED, NOT_CHECKABLE = "proved", "refuted", "not_checkable"
_MAX_SHOW = 400


@dataclass
class Result:
    """The verdict on one claim, with what the report and the code emitter need."""
    claim: Claim
    status: str
    detail: str
    functions: list = field(default_factory=list)   # (suffix, [exprs], doc, takes_q)
    meta: dict = field(default_factory=dict)        # for generated CLAIMS and crosscheck
    latex: list = field(default_factory=list)       # (label, sympy Eq or expr) for REPORT

    @property
    def id(self) -> str:
        return self.claim.id

    @property
    def kind(self) -> str:
        return self.claim.kind

    @property
    def ok(self) -> bool:
        """The status is the one the law file expects."""
        return self.status == self.claim.expected

    def as_dict(self) -> dict:
        return {"id": self.id, "kind": self.kind, "status": self.status, "detail": self.detail}


def nice(e) -> sp.Expr:
    """Factored rational normal form (no trigonometric simplification: that is slow)."""
    e = sp.sympify(e)
    try:
        return sp.factor(sp.cancel(sp.together(e)))
    except (sp.PolynomialError, NotImplementedError):
        return e


def show(e) -> str:
    """A short printed form of an expression (factored when small)."""
    e = sp.sympify(e)
    if sp.count_ops(e) < 120:
        e = nice(e)
    s = sp.sstr(e)
    return s if len(s) <= _MAX_SHOW else s[: _MAX_SHOW - 20] + " ... (long expression)"


# ---------------------------------------------------------------- frames
class Frame:
    """One form of a derived model with a specialisation of parameters applied: the flow,
    the derived quantities, and the names claim expressions may use."""

    def __init__(self, model: Model, form: str, sub: dict | None = None):
        self.model = model
        self.law = model.law
        self.form = form
        sys = model.form(form)
        self.system = sys
        self.sub = dict(sub or {})
        S = self.apply
        self.state = sys.state
        self.time = sys.time
        self.params = tuple(p for p in sys.parameters if p not in self.sub)
        self.config = sys.configuration_state
        self.flow = {v: S(e) for v, e in zip(sys.state, sys.rhs, strict=True)}
        self.config_flow = {v: S(e) for v, e in zip(sys.configuration_state, sys.configuration,
                                                    strict=True)}
        self.velocities = {n: S(e) for n, e in sys.velocities.items()}
        self.divergence = S(sys.divergence)
        self.region = [S(c.expr) for c in sys.region]
        self.period = S(sys.period) if sys.period is not None else None
        self.reserved = {}
        if form == "dimensional":
            geo = {"m": model.m, "c1": model.c1, "c2": model.c2, "I": model.I, "k": model.k}
            for name, e in list(geo.items()):
                if name == "m":
                    continue
                geo[f"{name}_t"] = sp.diff(e, t)
                geo[f"{name}_tt"] = sp.diff(e, t, 2)
            self.reserved = {n: S(e) for n, e in geo.items()}
            on = {v2: 0, v1: sys.velocities["v1"], omega: sys.velocities["omega"]}
            self.T_state = S(model.T.xreplace(on))
            self.T = S(model.T)
            self.momenta = {n: S(e) for n, e in model.momenta.items()}

    def apply(self, e):
        if e is None or not self.sub:
            return e
        return sp.sympify(e).xreplace(self.sub)

    @property
    def all_flow(self) -> dict:
        return {**self.flow, **self.config_flow}

    def base_names(self) -> dict[str, sp.Expr]:
        names = {}
        if self.form == "dimensional":
            names.update({p.name: p.expr for p in self.law.parameters})
        else:
            names.update({str(s): s for s in self.system.parameters})
        names.update({str(s): s for s in (*self.state, *self.config)})
        names[str(self.time)] = self.time
        return names

    def names(self, level: str = "state") -> dict[str, sp.Expr]:
        names = self.base_names()
        names.update(self.reserved)
        if level == "velocities":
            names.update({"v1": v1, "v2": v2, "omega": omega})
            if self.form == "dimensional":
                names.update({"P": self.momenta["P"], "M": self.momenta["M"], "T": self.T})
            return names
        for v, e in self.all_flow.items():
            names.setdefault(f"d{v}", e)
        names.update(self.velocities)
        names["div"] = self.divergence
        for i, e in enumerate(self.region):
            names[f"region{i + 1}"] = e
        if self.form == "dimensional":
            names["T"] = self.T_state
        return names

    def flow_derivative(self, F: sp.Expr) -> sp.Expr:
        """dF/dt along the flow of state and configuration."""
        F = sp.sympify(F)
        out = sp.diff(F, self.time)
        for v, f in self.all_flow.items():
            if F.has(v):
                out += sp.diff(F, v) * f
        return out

    def liouville(self, rho: sp.Expr) -> sp.Expr:
        """d rho/dt + div(rho f) over the reduced state."""
        out = sp.diff(rho, self.time)
        for v, f in self.flow.items():
            out += sp.diff(rho * f, v)
        return out


# ---------------------------------------------------------------- a claim in its frame
class _Ctx:
    """Parsing and checking helpers for one claim in its (specialised) frame."""

    def __init__(self, claim: Claim, frames):
        self.claim = claim
        base = frames(claim.form, {})
        self.where = claim.where
        names = base.base_names()
        self.symbols = {}
        for name, value in (claim.get("symbols") or {}).items():
            if name in names or name in base.names():
                raise LawError(f"{claim.at('symbols.' + name)}: {name!r} is already a name of "
                               f"the {claim.form} form")
            self.symbols[name] = (sp.Symbol(name, real=True), value)
        sub = {}
        pnames = {str(p): p for p in base.system.parameters}
        if claim.form == "dimensional":
            pnames = {p.name: p.symbol for p in base.law.parameters if p.symbol is not None}
        for name, text in (claim.get("when") or {}).items():
            if name not in pnames:
                raise LawError(f"{claim.at('when.' + name)}: {name!r} is not a parameter of the "
                               f"{claim.form} form (parameters: {', '.join(pnames)})")
            sub[pnames[name]] = parse_expr(text, names, where=claim.at(f"when.{name}"))
        self.sub = sub
        self.frame = frames(claim.form, sub)
        self.defines = {}
        scope = self.scope("state")
        for name, text in (claim.get("define") or {}).items():
            if name in scope:
                raise LawError(f"{claim.at('define.' + name)}: {name!r} is already a name")
            e = parse_expr(text, scope, where=claim.at(f"define.{name}"))
            self.defines[name] = e
            scope[name] = e
        self.params = tuple(self.frame.params) + tuple(s for s, _ in self.symbols.values())
        self.assumptions = self.relations(claim.strings("assume"), "assume")
        try:
            self.charts = signs.chart_assumptions(self.assumptions, list(self.params))
        except signs.Undecided as exc:
            raise LawError(f"{claim.at('assume')}: cannot use these assumptions: {exc}") from None

    def scope(self, level="state") -> dict:
        s = self.frame.names(level)
        s.update({n: sym for n, (sym, _) in self.symbols.items()})
        s.update(getattr(self, "defines", {}))
        return s

    def display_scope(self, level="state") -> dict:
        """Names for showing a printed expression as printed: the derived quantities and
        the functions of time become plain symbols (c1, dZ1, omega, ...)."""
        s = self.frame.base_names()
        s.update({n: sym for n, (sym, _) in self.symbols.items()})
        for name in self.frame.names(level):
            if name not in s:
                s[name] = sp.Symbol(_DISPLAY.get(name, _display_name(name)))
        for name, text in (self.claim.get("define") or {}).items():
            s[name] = parse_expr(text, s, where=self.claim.at(f"define.{name}"))
        return s

    def display(self, text, key, level="state"):
        """``text`` parsed for display (see display_scope), or None when it cannot be."""
        try:
            return parse_expr(text, self.display_scope(level), where=self.claim.at(key))
        except LawError:
            return None

    def parse(self, text, key, level="state") -> sp.Expr:
        e = parse_expr(text, self.scope(level), where=self.claim.at(key))
        return self.frame.apply(e)

    def parse_list(self, key, level="state") -> list[sp.Expr]:
        items = self.claim.strings(key)
        if len(items) == 1:
            return [self.parse(items[0], key, level)]
        return [self.parse(x, f"{key}[{i}]", level) for i, x in enumerate(items)]

    def relations(self, items, key) -> list[signs.Relation]:
        out = []
        for i, text in enumerate(items):
            rels = signs.parse_relations(text, self.scope(), where=self.claim.at(f"{key}[{i}]"))
            out += [r.subs(self.frame.sub) if self.frame.sub else r for r in rels]
        return out

    def zero(self, e) -> tuple[bool | None, str]:
        """Whether ``e`` vanishes identically: exactly for rational trigonometric
        expressions, through derive.radicals otherwise."""
        e = sp.sympify(e)
        if e == 0:
            return True, "exact"
        irrational = e.has(*radicals._OPAQUE) or any(
            not p.exp.is_Integer for p in e.atoms(sp.Pow))
        if not irrational:
            if sp.count_ops(e) > EXPANSION_BUDGET:
                # too large to bring to one numerator (two points on two frequencies):
                # exact rational evaluation at random points (Schwartz-Zippel)
                return _rational_zero(e, numeric_fallback=False), "exact evaluation"
            fast = radicals.rational_zero(e)
            if fast is not None:
                return fast, "exact"
            try:
                return (_rational_zero(e, numeric_fallback=False), "exact")
            except (sp.PolynomialError, NotImplementedError):
                pass
        return radicals.is_zero(e, self.charts)

    def point(self, seed=5) -> dict:
        """A random exact point: parameters inside the assumptions (and inside the
        physical region where one is found in a few tries), state and time."""
        rng = random.Random(seed)
        pt = {}
        for attempt in range(60):
            pt = radicals.sample(self.charts, self.params, seed + attempt)
            try:
                if all(sp.sympify(g).xreplace(pt) > 0 for g in self.frame.region):
                    break
            except TypeError:
                break
        for v in (*self.frame.state, *self.frame.config, self.frame.time):
            pt[v] = sp.Rational(rng.randint(-19, 19), rng.randint(5, 11))
        return pt

    def evidence(self, values: dict, seed=5) -> str:
        """``label=value`` of each expression at a random point."""
        pt = self.point(seed)
        shown = ", ".join(f"{s}={float(v):.4g}" for s, v in pt.items())
        vals = []
        for label, e in values.items():
            try:
                vals.append(f"{label} = {float(sp.N(sp.sympify(e).xreplace(pt), 30)):.10g}")
            except (TypeError, ValueError):
                vals.append(f"{label} = (not a number)")
        return f"at {shown}: " + ", ".join(vals)

    def region_sign(self, target, reg: dict, i: int) -> tuple[str, signs.Sign]:
        key = f"regions[{i}]"
        state_rel = self.relations(_as_list(reg.get("state")), f"{key}.state")
        param_rel = self.relations(_as_list(reg.get("params")), f"{key}.params")
        split = None
        if "split" in reg:
            split = self.scope().get(reg["split"])
            if split not in self.params:
                raise LawError(f"{self.claim.at(key + '.split')}: {reg['split']!r} is not a "
                               "parameter")
        want = signs.CLAIMABLE[reg["sign"]]
        got = signs.region_sign(target, time=self.frame.time,
                                state=(*self.frame.state, *self.frame.config),
                                params=self.params, relations=state_rel,
                                assumptions=self.assumptions + param_rel, split=split)
        label = " and ".join(map(str, state_rel + param_rel)) or "everywhere"
        return (want, got), label


_DISPLAY = {"omega": "omega", "v1": "v_1", "v2": "v_2", "div": "div", "T": "T"}


def _display_name(name: str) -> str:
    """A symbol name that prints well in LaTeX: dZ1 -> \\dot{Z}_{1}, c1_tt ->
    \\ddot{c}_{1}, region3 -> region_{3}."""
    import re

    m = re.fullmatch(r"(c1|c2|I|k)_(t{1,2})", name)
    if m:
        base, dots = m.groups()
        base = {"c1": "c_{1}", "c2": "c_{2}"}.get(base, base)
        return (r"\dot{" if len(dots) == 1 else r"\ddot{") + base + "}"
    m = re.fullmatch(r"d([A-Za-z]+)(\d*)", name)
    if m:
        base, idx = m.groups()
        base = {"phi": r"\phi"}.get(base, base)
        return r"\dot{" + base + "}" + (f"_{{{idx}}}" if idx else "")
    m = re.fullmatch(r"region(\d+)", name)
    if m:
        return r"\mathrm{region}_{" + m.group(1) + "}"
    return name


def _as_list(v):
    if v is None:
        return []
    return [v] if isinstance(v, str) else list(v)


# ---------------------------------------------------------------- verification
def verify(model: Model, claims: list[Claim] | None = None) -> list[Result]:
    """A Result for every claim of ``model.law`` (or for ``claims``)."""
    claims = read_claims(model.law) if claims is None else claims
    cache = {}

    def frames(form, sub):
        key = (form, tuple(sorted(((str(k), v) for k, v in sub.items()),
                                  key=lambda kv: kv[0])))
        if key not in cache:
            cache[key] = Frame(model, form, sub)
        return cache[key]

    out = []
    for c in claims:
        ctx = _Ctx(c, frames)
        check = _CHECKS[c.kind]
        try:
            res = check(ctx)
        except (signs.Undecided, averages.NotCheckable) as exc:
            res = Result(c, NOT_CHECKABLE, str(exc))
        res.meta.setdefault("when", {str(k): _num_or_str(v) for k, v in ctx.sub.items()})
        res.meta.setdefault("symbols", {n: v for n, (_, v) in ctx.symbols.items()})
        res.meta.setdefault("assume", [str(r) for r in ctx.assumptions])
        if res.functions and ctx.assumptions:
            res.functions.append(("_assume", [r.margin for r in ctx.assumptions],
                                  "margins of the assumptions (> 0 where they hold)", False))
        res.meta["kind"] = c.kind
        res.meta["status"] = res.status
        res.meta["paper"] = c.paper
        out.append(res)
    return out


def _num_or_str(v):
    v = sp.sympify(v)
    return float(v) if v.is_number else sp.sstr(v)


def _takes_q(frame, exprs) -> bool:
    return any(sp.sympify(e).has(*frame.config) for e in exprs) if frame.config else False


def _status(fails: list[str], undecided: list[str], passes: list[str]) -> tuple[str, str]:
    if fails:
        return REFUTED, "; ".join(fails + passes)
    if undecided:
        return NOT_CHECKABLE, "; ".join(undecided + passes)
    return PROVED, "; ".join(passes)


def _time_name(ctx) -> str:
    return f"d/d{ctx.frame.time}"


def check_first_integral(ctx: _Ctx) -> Result:
    F = ctx.parse(ctx.claim.get("expr"), "expr")
    dF = ctx.frame.flow_derivative(F)
    ok, how = ctx.zero(dF)
    d = _time_name(ctx)
    fn = [("", [F], f"the first integral {sp.sstr(F)}", _takes_q(ctx.frame, [F]))]
    latex = [("F", F)]
    if ok:
        return Result(ctx.claim, PROVED, f"{d}({show(F)}) = 0 identically ({how})", fn,
                      latex=latex)
    if ok is False:
        return Result(ctx.claim, REFUTED, f"{d}({show(F)}) = {show(dF)}, not identically "
                      f"zero; {ctx.evidence({d + ' F': dF})}", latex=latex)
    return Result(ctx.claim, NOT_CHECKABLE, f"{d}F: {how}", latex=latex)


def _solve_on(ctx: _Ctx, F) -> dict | None:
    """A substitution that puts ``F = 0``: F solved for a variable it is linear in."""
    num = sp.numer(sp.together(F))
    for v in (*ctx.frame.state, *ctx.frame.config):
        if not num.has(v):
            continue
        try:
            if sp.degree(num, v) != 1:
                continue
        except sp.PolynomialError:
            continue
        sol = sp.solve(num, v)
        if len(sol) == 1:
            return {v: sol[0]}
    return None


def check_invariant_relation(ctx: _Ctx) -> Result:
    F = ctx.parse(ctx.claim.get("expr"), "expr")
    dF = ctx.frame.flow_derivative(F)
    on = _solve_on(ctx, F)
    fn = [("", [F], f"the invariant relation {sp.sstr(F)} = 0", _takes_q(ctx.frame, [F]))]
    if on is None:
        return Result(ctx.claim, NOT_CHECKABLE, f"cannot solve {show(F)} = 0 for a variable")
    (v, val), = on.items()
    r = sp.together(dF.xreplace(on))
    ok, how = ctx.zero(r)
    d = _time_name(ctx)
    if ok:
        return Result(ctx.claim, PROVED, f"{d}({show(F)}) = {show(dF)} vanishes on "
                      f"{v} = {show(val)} ({how})", fn, latex=[("F", F), ("dF", dF)])
    if ok is False:
        return Result(ctx.claim, REFUTED, f"on {v} = {show(val)}: {d}F = {show(r)}, not zero",
                      latex=[("F", F), ("dF", dF)])
    return Result(ctx.claim, NOT_CHECKABLE, how)


def singular_set(ctx_frame: Frame, rho, zero) -> list[dict]:
    """Factors of the denominator of ``rho`` in the state: each with whether its zero set
    is invariant and whether it is filled with fixed points."""
    num, den = sp.fraction(sp.together(rho))
    out = []
    for g, _e in sp.factor_list(den)[1]:
        if not g.free_symbols & set(ctx_frame.state):
            continue
        on = None
        gn = sp.numer(sp.together(g))
        for v in ctx_frame.state:
            if gn.has(v) and sp.degree(gn, v) == 1:
                on = {v: sp.solve(gn, v)[0]}
                break
        if on is None:
            out.append({"factor": g, "invariant": None, "fixed_points": None})
            continue
        inv = zero(sp.together(ctx_frame.flow_derivative(g).xreplace(on)))[0]
        fixed = all(zero(sp.together(f.xreplace(on)))[0] for f in ctx_frame.flow.values())
        out.append({"factor": g, "invariant": inv, "fixed_points": fixed, "on": on})
    return out


def check_invariant_measure(ctx: _Ctx) -> Result:
    rho = ctx.parse(ctx.claim.get("expr"), "expr")
    L = ctx.frame.liouville(rho)
    ok, how = ctx.zero(L)
    fails, undecided, passes = [], [], []
    d = f"d rho/d{ctx.frame.time} + div(rho f)"
    if ok:
        passes.append(f"{d} = 0 identically ({how}) for rho = {show(rho)}")
    elif ok is False:
        fails.append(f"{d} = {show(L)}, not zero for rho = {show(rho)}")
    else:
        undecided.append(how)
    sing = singular_set(ctx.frame, rho, ctx.zero)
    for s in sing:
        g = show(s["factor"])
        if s["invariant"] is None:
            passes.append(f"singular on {g} = 0 (not analysed)")
            continue
        txt = f"singular on {g} = 0: {'invariant' if s['invariant'] else 'not invariant'}"
        if s["fixed_points"]:
            txt += ", filled with fixed points"
        passes.append(txt)
    want = [ctx.parse(x, f"singular[{i}]") for i, x in enumerate(ctx.claim.strings("singular"))]
    if want:
        got = [s["factor"] for s in sing]
        for w in want:
            if not any(sp.cancel(w / g).is_number for g in got):
                fails.append(f"the density is not singular on {show(w)} = 0")
        for s in sing:
            if not any(sp.cancel(w / s["factor"]).is_number for w in want):
                fails.append(f"the density is also singular on {show(s['factor'])} = 0")
            elif s["invariant"] is False:
                fails.append(f"{show(s['factor'])} = 0 is not invariant")
    if ctx.claim.get("fixed_points") is not None:
        filled = bool(sing) and all(s["fixed_points"] for s in sing)
        if filled != ctx.claim.get("fixed_points"):
            fails.append("the singular set is " + ("" if filled else "not ") +
                         "filled with fixed points")
    status, detail = _status(fails, undecided, passes)
    fn = [("", [rho], f"the invariant density {sp.sstr(rho)}", False)] if status == PROVED else []
    return Result(ctx.claim, status, detail, fn,
                  meta={"singular": [sp.sstr(s["factor"]) for s in sing]},
                  latex=[("rho", rho)])


def _regions(ctx: _Ctx, target, fails, undecided, passes, what: str) -> list[dict]:
    meta = []
    for i, reg in enumerate(ctx.claim.get("regions") or []):
        (want, got), label = ctx.region_sign(target, reg, i)
        line = f"{what} on {label}: {got.describe()}"
        if got.sign == want:
            passes.append(line)
        elif got.sign == signs.UNDECIDED:
            undecided.append(line + f" (claimed {reg['sign']}; "
                             + "; ".join(got.cases[:4]) + ")")
        else:
            fails.append(line + f", not {reg['sign']}"
                         + (" (" + "; ".join(got.cases[:6]) + ")" if got.cases else ""))
        meta.append({
            "state": [str(r) for r in ctx.relations(_as_list(reg.get("state")),
                                                     f"regions[{i}].state")],
            "params": [str(r) for r in ctx.relations(_as_list(reg.get("params")),
                                                      f"regions[{i}].params")],
            "sign": reg["sign"], "verified": got.sign == want,
        })
    return meta


def _region_functions(ctx: _Ctx) -> list:
    out = []
    for i, reg in enumerate(ctx.claim.get("regions") or []):
        rels = ctx.relations(_as_list(reg.get("state")), f"regions[{i}].state")
        prels = ctx.relations(_as_list(reg.get("params")), f"regions[{i}].params")
        margins = [r.margin for r in rels + prels] or [sp.Integer(1)]
        out.append((f"_region{i}", margins,
                    f"margins of region {i} (> 0 inside): {', '.join(map(str, rels + prels))}",
                    _takes_q(ctx.frame, margins)))
    return out


def _bound(ctx: _Ctx, text: str, key: str):
    if text.strip() in ("oo", "+oo"):
        return None
    if text.strip() == "-oo":
        return None
    return ctx.parse(text, key)


def _same(a, b) -> bool:
    if a is None or b is None:
        return a is None and b is None
    return sp.cancel(a - b) == 0


def _cases(ctx: _Ctx, target, spec: dict, key: str):
    split = ctx.scope().get(spec["parameter"])
    if split not in ctx.params:
        raise LawError(f"{ctx.claim.at(key + '.parameter')}: {spec['parameter']!r} is not a "
                       "parameter")
    labels = spec.get("splits") or [spec.get("state")]
    state_cases = [ctx.relations([s], f"{key}.splits[{i}]") for i, s in enumerate(labels)]
    cases = signs.sign_cases(target, time=ctx.frame.time,
                             state=(*ctx.frame.state, *ctx.frame.config), params=ctx.params,
                             split=split, state_cases=state_cases, assumptions=ctx.assumptions)
    return split, labels, state_cases, cases


def _describe_cases(split, cases) -> list[str]:
    out = []
    for cs in cases:
        parts = ", ".join(f"{lab}: {s.sign}" for lab, s in cs.signs.items())
        out.append(f"{cs.interval(str(split))}: {parts}")
    return out


def check_lyapunov(ctx: _Ctx) -> Result:
    F = ctx.parse(ctx.claim.get("expr"), "expr")
    dF = ctx.frame.flow_derivative(F)
    dFf = nice(dF) if sp.count_ops(dF) < 400 else dF
    fails, undecided, passes = [], [], []
    d = f"dF/d{ctx.frame.time}"
    passes.append(f"{d} = {show(dFf)}")
    latex = [("F", F), ("dF", dFf)]
    meta = {}
    if ctx.claim.get("derivative") is not None:
        printed = ctx.parse(ctx.claim.get("derivative"), "derivative")
        latex.append(("printed", printed))
        ok, how = ctx.zero(dF - printed)
        if ok:
            passes.insert(0, f"the printed derivative is right ({how})")
        elif ok is False:
            pt = ctx.point()
            fd = _finite_difference(ctx, F, pt)
            fails.insert(0, f"the printed derivative {show(printed)} differs from the derived "
                         f"one (difference {show(dF - printed)}); "
                         + ctx.evidence({"derived": dF, "printed": printed})
                         + f", finite difference of F along the flow = {fd:.10g}")
        else:
            undecided.append(f"printed derivative: {how}")
    meta["regions"] = _regions(ctx, dF, fails, undecided, passes, d)
    if ctx.claim.get("cases") is not None:
        spec = ctx.claim.get("cases")
        split, labels, _sc, cases = _cases(ctx, dF, spec, "cases")
        lines = _describe_cases(split, cases)
        passes.append("cases: " + " | ".join(lines))
        want = spec.get("expected", [])
        if want:
            mism = _compare_cases(ctx, cases, want, labels)
            if mism:
                fails.insert(0, "the cases differ from the claimed ones: " + mism)
            else:
                passes.insert(0, f"the {len(want)} claimed cases are the computed ones")
        meta["cases"] = lines
        case_fns = _case_functions(ctx, split, labels, _sc, cases)
        meta["cases_data"] = case_fns[1]
    else:
        case_fns = None
    if ctx.claim.get("grows_on") is not None:
        g = ctx.claim.get("grows_on")
        spec = {"parameter": g["parameter"], "splits": [g["state"]]}
        split, labels, _sc, cases = _cases(ctx, dF, spec, "grows_on")
        got = _positive_union(cases, labels[0])
        want = [(_bound(ctx, a, "grows_on.intervals"), _bound(ctx, b, "grows_on.intervals"))
                for a, b in g["intervals"]]
        text = " or ".join(_interval_text(split, a, b) for a, b in got) or "nowhere"
        if len(got) == len(want) and all(_same(a, c) and _same(b, e)
                                          for (a, b), (c, e) in zip(got, want, strict=True)):
            passes.insert(0, f"{d} > 0 on {labels[0]} for all {ctx.frame.time} exactly when "
                          f"{text}")
        elif any(s.sign == signs.UNDECIDED for cs in cases for s in cs.signs.values()):
            undecided.append(f"{d} > 0 on {labels[0]}: the engine could not decide every "
                             f"interval ({text} found)")
        else:
            fails.insert(0, f"{d} > 0 on {labels[0]} for all {ctx.frame.time} exactly when "
                         f"{text}, not as claimed")
        meta["grows_on"] = text
        if case_fns is None:
            case_fns = _case_functions(ctx, split, labels, _sc, cases)
            meta["cases_data"] = case_fns[1]
    status, detail = _status(fails, undecided, passes)
    fn = []
    if status == PROVED:
        fn = [("", [F], f"the Lyapunov function {sp.sstr(F)}", _takes_q(ctx.frame, [F])),
              ("_derivative", [dF], f"its derivative along the flow, {d}",
               _takes_q(ctx.frame, [dF]))]
        fn += _region_functions(ctx)
        if case_fns is not None:
            fn += case_fns[0]
    return Result(ctx.claim, status, detail, fn, meta=meta, latex=latex)


def _case_functions(ctx, split, labels, state_cases, cases):
    """Generated functions for the numeric check of the cases: the critical values of the
    split parameter (increasing) and the margins of each state case; and their metadata."""
    bounds = [cs.lower for cs in cases[1:]]
    fns = [("_cases", bounds or [sp.Integer(0)],
            f"the critical values of {split} between the cases, increasing", False)]
    for j, rels in enumerate(state_cases):
        fns.append((f"_split{j}", [r.margin for r in rels],
                    f"margins of the state case {labels[j]} (> 0 inside)", False))
    data = {"parameter": str(split), "splits": list(labels),
            "signs": [[cs.signs[lab].sign for lab in labels] for cs in cases]}
    return fns, data


def _interval_text(split, a, b) -> str:
    if a is None and b is None:
        return f"any {split}"
    if a is None:
        return f"{split} < {sp.sstr(b)}"
    if b is None:
        return f"{split} > {sp.sstr(a)}"
    return f"{sp.sstr(a)} < {split} < {sp.sstr(b)}"


def _positive_union(cases, label) -> list[tuple]:
    out = []
    for cs in cases:
        if cs.signs[label].sign != signs.POSITIVE:
            continue
        if out and _same(out[-1][1], cs.lower) and out[-1][1] is not None:
            out[-1] = (out[-1][0], cs.upper)
        else:
            out.append((cs.lower, cs.upper))
    return out


def _compare_cases(ctx, cases, want, labels) -> str:
    if len(cases) != len(want):
        return (f"{len(cases)} intervals computed, {len(want)} claimed")
    for i, (cs, w) in enumerate(zip(cases, want, strict=True)):
        lo = _bound(ctx, w["from"], f"cases.expected[{i}].from")
        up = _bound(ctx, w["to"], f"cases.expected[{i}].to")
        if not (_same(cs.lower, lo) and _same(cs.upper, up)):
            return f"interval {i + 1} is {cs.interval('x')}, claimed {w['from']} < x < {w['to']}"
        for lab in labels:
            if lab in w and cs.signs[lab].sign != signs.CLAIMABLE[w[lab]]:
                return (f"on interval {i + 1} the sign for {lab} is {cs.signs[lab].sign}, "
                        f"claimed {w[lab]}")
    return ""


def _finite_difference(ctx, F, pt) -> float:
    """(F(x + h f) - F(x - h f))/(2h) + F_t at ``pt``: the derivative along the flow
    without symbolic differentiation."""
    h = sp.Rational(1, 10**12)
    fr = ctx.frame
    vals = {v: sp.N(f.xreplace(pt), 40) for v, f in fr.all_flow.items()}
    plus = dict(pt)
    minus = dict(pt)
    for v, f in vals.items():
        plus[v] = pt[v] + h * f
        minus[v] = pt[v] - h * f
    plus[fr.time] = pt[fr.time] + h
    minus[fr.time] = pt[fr.time] - h
    return float(sp.N((F.xreplace(plus) - F.xreplace(minus)) / (2 * h), 40))


def check_involution(ctx: _Ctx) -> Result:
    fr = ctx.frame
    mp = ctx.claim.get("map")
    scope = ctx.scope()
    variables = (*fr.state, *fr.config)
    amap, pmap = {}, {}
    tmap = fr.time
    for name, text in mp.items():
        e = ctx.parse(text, f"map.{name}")
        sym = scope.get(name)
        if sym == fr.time:
            tmap = e
        elif sym in variables:
            amap[sym] = e
        elif sym in fr.params or sym in fr.sub:
            pmap[sym] = e
        else:
            raise LawError(f"{ctx.claim.at('map.' + name)}: {name!r} is not a state, "
                           "configuration or time variable or a parameter")
    sigma = sp.diff(tmap, fr.time)
    if sigma not in (1, -1) or sp.diff(tmap, fr.time, 2) != 0 or \
            (tmap - sigma * fr.time).free_symbols & set(variables):
        raise LawError(f"{ctx.claim.at('map')}: the time must map to +-{fr.time} + constant")
    use = list(fr.state) + [v for v in fr.config if v in amap]
    full = {v: amap.get(v, v) for v in use}
    sub = {**full, fr.time: tmap, **pmap}
    fails, undecided, passes = [], [], []
    for v in use:
        lhs = fr.flow_derivative(full[v]) / sigma
        rhs = fr.all_flow[v].xreplace(sub)
        ok, how = ctx.zero(lhs - rhs)
        if ok:
            passes.append(f"d{v}' /d{fr.time}' = f(mapped) ({how})")
        elif ok is False:
            fails.append(f"for {v}: d({show(full[v])})/d({show(tmap)}) = {show(lhs)} but the "
                         f"system gives {show(rhs)}; " + ctx.evidence({"lhs": lhs, "rhs": rhs}))
        else:
            undecided.append(how)
    desc = ", ".join(f"{k} -> {sp.sstr(v)}" for k, v in {**amap, fr.time: tmap, **pmap}.items()
                     if k != v)
    passes.insert(0, f"map {desc}")
    status, detail = _status(fails, undecided, passes)
    fn = []
    meta = {"map": {str(k): sp.sstr(v) for k, v in sub.items()}}
    latex = [(sp.latex(k) + r" \mapsto", v) for k, v in {**amap, fr.time: tmap, **pmap}.items()
             if k != v]
    if status == PROVED:
        exprs = [tmap] + [full[v] for v in fr.state]
        exprs += [pmap.get(p, p) for p in fr.system.parameters]
        fn = [("_map", exprs, "the map: (time, state..., parameters...) of the image",
               False)]
    return Result(ctx.claim, status, detail, fn, meta=meta,
                  latex=[(sp.Symbol(n), v) for n, v in latex])


def check_average(ctx: _Ctx) -> Result:
    fr = ctx.frame
    if fr.period is None:
        return Result(ctx.claim, NOT_CHECKABLE, "the law has no period")
    e = ctx.parse(ctx.claim.get("expr"), "expr")
    closed = ctx.parse(ctx.claim.get("closed_form"), "closed_form")
    mean = averages.mean(e, fr.time, fr.period, ctx.charts)
    ok, how = ctx.zero(mean - closed)
    num = _numeric_mean(ctx, e, closed)
    latex = [("mean", mean), ("closed", closed)]
    fn = [("", [closed], f"the mean over a period of {sp.sstr(e)}", False)]
    shown = show(mean) if sp.count_ops(mean) < 25 else "the mean computed in closed form"
    if ok:
        return Result(ctx.claim, PROVED, f"<{show(e)}> = {shown}, equal to the closed form "
                      f"{show(closed)} ({how}); {num}", fn, latex=latex)
    if ok is False:
        return Result(ctx.claim, REFUTED, f"<{show(e)}> = {show(mean)}, not the closed form "
                      f"{show(closed)}; {num}", latex=latex)
    return Result(ctx.claim, NOT_CHECKABLE, f"{how}; {num}", latex=latex)


def _numeric_mean(ctx, e, closed) -> str:
    import mpmath

    fr = ctx.frame
    pt = ctx.point()
    T = float(sp.N(fr.period.xreplace(pt)))
    f = sp.lambdify(fr.time, e.xreplace({k: v for k, v in pt.items() if k != fr.time}), "mpmath")
    q = mpmath.quad(f, [0, T / 4, T / 2, 3 * T / 4, T]) / T
    cf = float(sp.N(closed.xreplace(pt), 20))
    shown = ", ".join(f"{s}={float(v):.4g}" for s, v in pt.items() if s != fr.time
                      and e.has(s) or closed.has(s))
    return f"quadrature at {shown}: {float(q):.12g}, closed form {cf:.12g}"


def check_equation(ctx: _Ctx) -> Result:
    c = ctx.claim
    if c.get("solution") is not None:
        return _check_solution(ctx)
    level = c.get("over", "state")
    fr = ctx.frame
    rhs = ctx.parse_list("rhs", level) if c.get("rhs") is not None else None
    if c.get("lhs") is not None:
        lhs_text = c.strings("lhs")
        lhs = ctx.parse_list("lhs", level)
    else:
        lhs_text = [f"d({x})/d{fr.time}" for x in c.strings("flow_derivative_of")]
        lhs = [fr.flow_derivative(F) for F in ctx.parse_list("flow_derivative_of", level)]
    on = None
    if c.get("on") is not None:
        rel = ctx.parse(c.get("on"), "on", level)
        on = _solve_on(ctx, rel)
        if on is None:
            return Result(c, NOT_CHECKABLE, f"cannot solve {show(rel)} = 0 for a variable")
        lhs = [sp.together(x.xreplace(on)) for x in lhs]
        if rhs is not None:
            rhs = [sp.together(x.xreplace(on)) for x in rhs]
    compare = c.get("compare", "identical")
    fails, undecided, passes = [], [], []
    latex = []
    pairs = zip(lhs_text, lhs, rhs, strict=True) if rhs is not None else []
    level_d = level
    lhs_keys = c.strings("lhs") or [f"d/dt({x})" for x in c.strings("flow_derivative_of")]
    shown_l = [ctx.display(x, "lhs", level_d) if c.get("lhs") is not None else None
               for x in lhs_keys]
    shown_r = [ctx.display(x, "rhs", level_d) for x in c.strings("rhs")] if rhs is not None \
        else [None] * len(lhs)
    if rhs is None:
        latex = [(sl if sl is not None else name, a, None)
                 for name, a, sl in zip(lhs_text, lhs, shown_l, strict=True)]
    for (name, a, b), sl, sr in zip(pairs, shown_l, shown_r, strict=False):
        latex.append((sl if sl is not None else name, a, sr if sr is not None else b))
        if compare == "positive_multiple":
            ratio = sp.cancel(sp.together(a / b))
            s = signs.sign_of(ratio, ctx.charts, fr.time)
            if s == signs.POSITIVE:
                passes.append(f"{name} = ({show(ratio)}) * printed, a positive multiple")
            elif s in (signs.NEGATIVE, signs.INDEFINITE, signs.ZERO):
                fails.append(f"{name} / printed = {show(ratio)} is {s}")
            else:
                undecided.append(f"{name} / printed = {show(ratio)}: sign undecided")
            continue
        diffs = [a - b]
        if compare == "gradient":
            diffs = [sp.diff(a - b, v) for v in (v1, v2, omega)]
        results = [ctx.zero(x) for x in diffs]
        if all(ok for ok, _ in results):
            hows = {h for _, h in results}
            how = "exact" if hows == {"exact"} else (
                "exact evaluation" if hows <= {"exact", "exact evaluation"} else "numeric")
            passes.append(f"{name} = printed ({how}"
                          + (", up to terms free of the velocities" if compare == "gradient"
                             else "") + ")")
        elif any(ok is False for ok, _ in results):
            ev = _velocity_truth(ctx, name, b) if name in ("v1", "omega") else None
            if ev is None:
                ev = ctx.evidence({"derived": a, "printed": b})
            fails.append(f"{name}: derived {show(a)}, printed {show(b)}, difference "
                         f"{show(a - b)}; {ev}")
        else:
            undecided.append(f"{name}: " + "; ".join(h for _, h in results))
    meta = {}
    if c.get("regions"):
        meta["regions"] = _regions(ctx, lhs[0], fails, undecided, passes, lhs_text[0])
    if c.get("examples"):
        passes.append(_examples(ctx, lhs[0], lhs_text[0]))
    status, detail = _status(fails, undecided, passes)
    fn = []
    if status == PROVED:
        shown = rhs if rhs is not None else lhs[:1]
        fn = [("", shown, ("the printed right-hand side(s): " if rhs is not None else "")
               + ", ".join(lhs_text), _takes_q(fr, shown))]
        fn += _region_functions(ctx)
    return Result(c, status, detail, fn, meta=meta, latex=latex)


def _examples(ctx, expr, name) -> str:
    out = []
    scope = ctx.scope()
    for i, ex in enumerate(ctx.claim.get("examples")):
        vals = {}
        for key, v in ex.items():
            if key == "label":
                continue
            sym = scope.get(key)
            if sym is None or sym not in ctx.frame.params:
                raise LawError(f"{ctx.claim.at(f'examples[{i}].{key}')}: {key!r} is not a "
                               "parameter")
            vals[sym] = sp.Rational(repr(v))
        val = sp.N(expr.xreplace(vals), 15)
        where = "inside" if val > 0 else "OUTSIDE"
        label = ex.get("label", f"example {i + 1}")
        args = ", ".join(f"{k}={v}" for k, v in ex.items() if k != "label")
        out.append(f"{label} ({args}): {name} = {float(val):.4g}, {where}")
    return "; ".join(out)


def _velocity_truth(ctx: _Ctx, name: str, printed) -> str | None:
    """The velocity from its definition at a random physical point: random dimensional
    parameters, time and velocities v1, omega; P, M from the kinetic energy (dT/dv1,
    dT/domega on v2 = 0); the law's dimensionless variables; then the true scaled velocity
    against the derived and the printed expression."""
    fr = ctx.frame
    if fr.sub:
        return None
    model, law = fr.model, fr.law
    rng = random.Random(11)
    vals = {}
    for _ in range(400):
        vals = {}
        for p in law.parameters:
            if p.symbol is None:
                continue
            v = sp.Rational(rng.randint(2, 19), rng.randint(3, 9))
            if not p.symbol.is_positive and rng.random() < 0.5:
                v = -v
            vals[p.symbol] = v
        if all(sp.sympify(cn.expr).xreplace(vals) > 0 for cn in model.dimensional.region):
            break
    else:
        return None
    t0 = sp.Rational(rng.randint(1, 30), 7)
    v10, om0 = sp.Rational(rng.randint(-20, 20), 9), sp.Rational(rng.randint(-20, 20), 11)
    at = {v1: v10, omega: om0, v2: 0, t: t0}
    P0 = sp.diff(model.T, v1).xreplace(at).xreplace(vals)
    M0 = sp.diff(model.T, omega).xreplace(at).xreplace(vals)
    if fr.form == "dimensional":
        pt = {P: P0, M: M0, t: t0, **vals}
        truth = v10 if name == "v1" else om0
    else:
        dl = law.dimensionless
        res = {m: model.m, c1: model.c1, c2: model.c2, I: model.I, k: model.k}
        pt = {}
        for z, e in dl.state:
            pt[z] = e.xreplace(res).xreplace({P: P0, M: M0, t: t0}).xreplace(vals)
        tau_expr = dl.time[1]
        pt[dl.time[0]] = tau_expr.xreplace({t: t0}).xreplace(vals)
        for s, e in dl.parameters:
            pt[s] = e.xreplace(res).xreplace(vals)
        kappa = sp.diff(tau_expr, t).xreplace(vals)
        if name == "v1":
            if not dl.position:
                return None
            from .law import x as xsym
            scale = sp.diff(dl.position[0][1], xsym).xreplace(vals)
            truth = v10 * scale / kappa
        else:
            truth = om0 / kappa
    derived = fr.velocities[name].xreplace(pt)
    pv = sp.sympify(printed).xreplace(pt)
    shown = ", ".join(f"{s}={v}" for s, v in vals.items())
    return (f"numeric check from the definitions (T, P = dT/dv1, M = dT/domega) at {shown}, "
            f"t={t0}, v1={v10}, omega={om0}: true {name} = {float(truth):.12g}, derived "
            f"{float(derived):.12g}, printed {float(pv):.12g}")


def _check_solution(ctx: _Ctx) -> Result:
    fr = ctx.frame
    sol = {}
    scope = ctx.scope()
    for name, text in ctx.claim.get("solution").items():
        sym = scope.get(name)
        if sym not in (*fr.state, *fr.config):
            raise LawError(f"{ctx.claim.at('solution.' + name)}: {name!r} is not a state or "
                           "configuration variable")
        sol[sym] = ctx.parse(text, f"solution.{name}")
    missing = [v for v in fr.state if v not in sol]
    if missing:
        raise LawError(f"{ctx.claim.at('solution')}: give every state variable "
                       f"(missing {', '.join(map(str, missing))})")
    fails, undecided, passes = [], [], []
    latex = []
    for v, e in sol.items():
        d = sp.diff(e, fr.time)
        rhs = fr.all_flow[v].xreplace(sol)
        latex.append((str(v), e))
        ok, how = ctx.zero(d - rhs)
        if ok:
            passes.append(f"{v}({fr.time}) solves d{v}/d{fr.time} ({how})")
        elif ok is False:
            fails.append(f"{v}({fr.time}) = {show(e)} does not solve d{v}/d{fr.time}: "
                         f"residual {show(d - rhs)}; "
                         + ctx.evidence({f"d{v}/d{fr.time} of the printed solution": d,
                                         "system": rhs}))
        else:
            undecided.append(f"{v}: {how}")
    status, detail = _status(fails, undecided, passes)
    return Result(ctx.claim, status, detail, latex=latex)


_CHECKS = {
    "first_integral": check_first_integral,
    "invariant_relation": check_invariant_relation,
    "invariant_measure": check_invariant_measure,
    "lyapunov": check_lyapunov,
    "involution": check_involution,
    "average": check_average,
    "equation": check_equation,
}


def verify_law(law_or_name):
    """Load (if a name or path), derive once and verify: (law, model, results)."""
    from .law import Law, load_law
    from .model import derive

    law = law_or_name if isinstance(law_or_name, Law) else load_law(law_or_name)
    read_claims(law)          # malformed claims fail before anything is derived
    model = derive(law)
    return law, model, verify(model)


__all__ = ["Frame", "NOT_CHECKABLE", "PROVED", "REFUTED", "Result", "verify", "verify_law"]
