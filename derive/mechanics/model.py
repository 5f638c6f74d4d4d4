"""derive.derive(law) -> Model: every equation of a law, dimensional and dimensionless."""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import sympy as sp

from derive.algebra.zero import fraction_terms, is_zero, modular_zero, ops_above
from derive.errors import DerivationError
from derive.law.format import Law
from derive.law.names import path_text
from derive.law.symbols import RESERVED, I, M, P, c1, c2, k, m, phi, t, x, y
from derive.mechanics import equations as mechanics


@dataclass(frozen=True)
class Constraint:
    """A condition ``expr > 0`` (``>= 0`` when not strict) on the parameters of a form, with
    the physical statement it comes from."""
    expr: sp.Expr
    strict: bool
    origin: str

    def __str__(self) -> str:
        return f"{sp.sstr(self.expr)} {'>' if self.strict else '>='} 0"


@dataclass(frozen=True)
class System:
    """One form of the reduced system: d(state)/d(time) = rhs, with the velocities and the
    configuration equations (dphi, dx, dy)/d(time) (or dX, dY for the dimensionless form)."""
    form: str
    state: tuple[sp.Symbol, ...]
    time: sp.Symbol
    parameters: tuple[sp.Symbol, ...]
    rhs: tuple[sp.Expr, ...]
    velocities: dict[str, sp.Expr]
    configuration: tuple[sp.Expr, ...]
    configuration_state: tuple[sp.Symbol, ...]
    divergence: sp.Expr
    period: sp.Expr | None
    region: tuple[Constraint, ...] = ()
    substitution: dict = field(default_factory=dict)   # dimensional params -> this form's
    #: (name, expression in (t, P, M)) of mechanics.actuators; the dimensional form only
    actuators: tuple[tuple[str, sp.Expr], ...] = ()

    def jacobian(self) -> sp.Matrix:
        """d(rhs_i)/d(state_j), differentiated with the coefficient functions of time frozen
        (mechanics.freeze), as the divergence is, so the two share their terms."""
        rows = []
        for f in self.rhs:
            frozen, back = mechanics.freeze(f, self.state)
            rows.append([sp.diff(frozen, s).xreplace(back) for s in self.state])
        return sp.Matrix(rows)

    def parameter_jacobian(self) -> sp.Matrix:
        """d(rhs_i)/d(parameter_j): the inhomogeneous term of the variational equations in
        the parameters, behind the exact derivative of the period map in a parameter
        (docs/continuation.md). Differentiated as written (the coefficient functions of
        time depend on the parameters too, so nothing is frozen)."""
        return sp.Matrix([[sp.diff(f, s) for s in self.parameters] for f in self.rhs])


@dataclass(frozen=True)
class Model:
    law: Law
    m: sp.Expr
    c1: sp.Expr
    c2: sp.Expr
    I: sp.Expr
    k: sp.Expr
    T: sp.Expr
    momenta: dict[str, sp.Expr]
    dimensional: System
    dimensionless: System | None
    #: the constraint in the velocities: v2 in (v1, omega, t) (the paper's edge: 0)
    constraint: dict = field(default_factory=lambda: {"v2": sp.Integer(0)})

    def form(self, name: str) -> System:
        if name == "dimensional":
            return self.dimensional
        if name == "dimensionless":
            if self.dimensionless is None:
                raise DerivationError(
                    f"{path_text(self.law.path)}: [dimensionless]: the law declares no dimensionless form"
                )
            return self.dimensionless
        raise DerivationError(f"form: expected 'dimensional' or 'dimensionless', got {name!r}")

    @property
    def forms(self) -> tuple[System, ...]:
        return tuple(s for s in (self.dimensional, self.dimensionless) if s is not None)

    def reserved_values(self) -> dict[sp.Symbol, sp.Expr]:
        return {m: self.m, c1: self.c1, c2: self.c2, I: self.I, k: self.k}


#: the largest cancelled expression of a dimensionless form that is factored (the largest
#: of the shipped laws has 1833 operations; a two-harmonic ellipse has 19135, and sympy's
#: multivariate factorisation of it takes most of a minute)
FACTOR_OPS = 5000


def _factored(e: sp.Expr) -> sp.Expr:
    """``e`` factored, unless it has more than FACTOR_OPS operations (then as it is: one
    cancelled fraction; the generated code shares its subexpressions either way)."""
    return e if ops_above(e, FACTOR_OPS) else sp.factor(e)


#: above this many terms in the numerator and denominator of its rational normal form
#: (:func:`derive.algebra.zero.fraction_terms`) an output of the dimensionless form is not
#: brought to that form (the largest of the shipped laws has 388, whose fraction has 1833
#: operations; a two-harmonic ellipse has 1399, 19135 operations, against 493 as written)
FRACTION_TERMS = 600


def _in_new_parameters(e: sp.Expr, allowed: set, dynamic: set,
                       scale_values: dict) -> tuple[sp.Expr, bool]:
    """``e``, an output of the dimensionless form with the dimensional parameters
    eliminated, in the new variables, and whether it is kept as written.

    * Normally its cancelled fraction, factored (:func:`_factored`). The fraction shows
      which symbols outside ``allowed`` (the scales) it still depends on; the caller
      refuses those.
    * Where that fraction would have more than FRACTION_TERMS terms, ``e`` as written,
      with each scale given its value in ``scale_values`` (:func:`_scale_values`) and its
      parameter-only parts cancelled (:func:`_tidy_parameters`): the same function, shown
      independent of the scales by exact evaluation at random points
      (:func:`derive.algebra.zero.modular_zero`, the zero test of large expressions),
      without multiplying out products of trigonometric polynomials. A scale it does
      depend on is left in, for the caller to refuse."""
    terms = fraction_terms(e)
    scales = sorted(e.free_symbols - allowed, key=sp.default_sort_key)
    if terms is not None and terms > FRACTION_TERMS:
        values = {s: scale_values.get(s, sp.Integer(1)) for s in scales}
        e1 = e.xreplace(values)
        free = not scales or modular_zero(e - e1)
        if free is False:
            kept = [s for s in scales if modular_zero(e - e.xreplace({s: values[s]})) is not True]
            return e.xreplace({s: values[s] for s in scales if s not in kept}), False
        if free is True and not e1.has(sp.zoo, sp.nan, sp.oo):
            return _tidy_parameters(e1, dynamic), True
    return _factored(sp.cancel(sp.together(e))), False


def _scale_values(scales, mass) -> dict:
    """A value for each scale (a dimensional parameter the dimensionless form does not
    depend on) for :func:`_in_new_parameters`: 1, except the first scale that sets the total
    ``mass`` (with the dimensional parameters eliminated), which is given the value that
    makes it 1, so that the mass ratios read as themselves (m_2 = mu2, not m = 1/mu2). Any
    value that is not a pole gives the same function."""
    values = {}
    for s in sorted(scales, key=sp.default_sort_key):
        if not values and mass.has(s):
            sol = sp.solve(mass - 1, s)
            if len(sol) == 1 and not sol[0].has(*scales):
                values[s] = sol[0]
    return {s: values.get(s, sp.Integer(1)) for s in scales}


def _dimensionless_divergence(rhs, state, written: bool, dynamic: set) -> sp.Expr:
    """The divergence of the dimensionless field: its cancelled fraction, factored; where
    the field is ``written`` unexpanded (:func:`_in_new_parameters`), the divergence of that
    form with its parameter-only parts cancelled, since its fraction would be larger
    still."""
    div = mechanics.divergence(rhs, state)
    if written:
        return _tidy_parameters(div, dynamic)
    return sp.factor(sp.cancel(div))


def _shorter(x: sp.Expr) -> sp.Expr:
    """``x`` cancelled and factored, where that is shorter."""
    y = sp.factor(sp.cancel(x))
    return y if sp.count_ops(y) < sp.count_ops(x) else x


def _tidy_parameters(e: sp.Expr, dynamic: set) -> sp.Expr:
    """``e`` with every largest subexpression free of ``dynamic`` (the state and time),
    a rational function of the parameters only (:func:`mechanics.freeze`), cancelled and
    factored where that shortens it (m_s + m_1 + m_2 with m_s = m_2 (1 - mu1 - mu2)/mu2,
    m_1 = m_2 mu1/mu2 and m_2 = 1 becomes 1/mu2), and the terms of every sum that share
    their factors in ``dynamic`` combined (Z2 mu1 + Z2 mu2 + Z2 (1 - mu1 - mu2) is Z2)."""
    frozen, back = mechanics.freeze(e, dynamic)
    e = frozen.xreplace({d: _shorter(x) for d, x in back.items()})
    memo: dict = {}

    def walk(x):
        if x.is_Atom or not (x.free_symbols & dynamic):
            return x
        if x not in memo:
            args = [walk(a) for a in x.args]
            if x.is_Add:
                groups: dict = {}
                for a in args:
                    c, d = a.as_independent(*dynamic, as_Add=False)
                    groups[d] = groups.get(d, 0) + c
                memo[x] = sp.Add(*(_shorter(c) * d for d, c in groups.items()))
            else:
                memo[x] = x.func(*args)
        return memo[x]

    return walk(e)


def _compact(expr: sp.Expr, budget: int = 120) -> sp.Expr:
    """Rational normal form (one fraction, common factors cancelled) when that is shorter.
    No multivariate factorisation: it costs seconds and rarely shortens these. An
    expression of more than 20 nodes per operation of the budget is over it for certain
    (every operation is at most a few nodes) and is not counted."""
    if ops_above(expr, budget):
        return expr
    e = sp.cancel(sp.together(expr))
    return e if sp.count_ops(e) < sp.count_ops(expr) else expr


def derive(law: Law) -> Model:
    """Derive every equation of ``law`` (see derive.mechanics.equations for the chain)."""
    geo = mechanics.mass_geometry(law)
    T = mechanics.kinetic_energy(law)
    constraint = {"v2": sp.Integer(0)}
    if law.edges:    # the edges the law declares (derive.mechanics.constraints)
        red, constraint = _on_edges(law)
    else:            # the paper's one knife edge at R, v2 = 0: eq01 -> eq03 as printed
        red = mechanics.reduce_equations(T, mechanics.rayleigh_function(law))
    state = tuple(red.state)
    rhs = tuple(_compact(e) for e in red.rhs)
    config = tuple(_compact(e) for e in red.configuration)
    velocities = {name: _compact(e) for name, e in red.velocities.items()}
    omega_dot = None
    if law.rotors:          # omega' along the motion, for the rotors' torques
        w = velocities["omega"]
        omega_dot = _compact(sum((sp.diff(w, s) * f for s, f in zip(state, rhs, strict=True)),
                                 sp.Integer(0)) + sp.diff(w, t))
    dim = System(
        form="dimensional", state=state, time=t, parameters=law.symbols, rhs=rhs,
        velocities=velocities, configuration=config, configuration_state=(phi, x, y),
        divergence=_compact(mechanics.divergence(rhs, state)), period=law.period,
        region=_dimensional_region(law), actuators=mechanics.actuators(law, omega_dot),
    )
    dimless = _dimensionless(law, geo, dim) if law.dimensionless else None
    return Model(
        law=law, m=geo.m, c1=sp.cancel(geo.c1), c2=sp.cancel(geo.c2), I=geo.I, k=geo.k, T=T,
        momenta={n: _compact(e) for n, e in red.momenta.items()},
        dimensional=dim, dimensionless=dimless, constraint=constraint,
    )


def _on_edges(law: Law) -> tuple[mechanics.Reduced, dict]:
    """The reduced system of a law with ``[[edges]]`` (derive.mechanics.constraints): the
    momenta of the velocities the edges leave free, (P, M) on one edge, P on two, and the
    constraints solved for the others. v1 must be free (it is, unless an edge stops the
    forward motion for all t): the runtime reads the forward speed as v1; a law whose edges
    leave only omega, or v2, is refused in one line."""
    from derive.mechanics.constraints import reduce_law

    red = reduce_law(law)
    if "P" not in red.momenta or "P2" in red.momenta:
        names = ", ".join(e.name for e in law.edges)
        raise DerivationError(
            f"{path_text(law.path)}: [[edges]] ({names}): the edges leave the velocities "
            f"{', '.join(map(str, red.independent))} free; the chain takes the forward speed "
            "v1 among them, and omega or nothing else (docs/mechanisms.md)")
    # every velocity, v2 too: the constraint's, not 0 off R or slipping
    return mechanics.Reduced(
        momenta=dict(red.momenta), velocities=dict(red.velocities), rhs=red.rhs,
        configuration=red.configuration, state=tuple(red.state)), dict(red.dependent)


def _signed(e: sp.Expr, syms, strict: bool) -> bool:
    """Whether ``e`` is a declared parameter whose assumptions already give it the sign a
    condition asks (positive where ``strict``, else nonnegative), so the region holds it by
    that parameter's own entry. A coefficient declared only ``real`` is not: a friction
    coefficient or a mass declared real gets its own entry, so a negative value is outside."""
    if not (e.is_Symbol and e in syms):
        return False
    return bool(e.is_positive if strict else e.is_nonnegative)


def _dimensional_region(law: Law) -> tuple[Constraint, ...]:
    """Sign assumptions of the parameters, positive point masses, and a positive moment of
    inertia of the platform about its own centre of mass (I_s - m_s |d|^2 > 0)."""
    out = []
    for p in law.parameters:
        if p.symbol is None:
            continue
        if "positive" in p.assumptions:
            out.append(Constraint(p.symbol, True, f"{p.name} > 0"))
        elif "nonnegative" in p.assumptions:
            out.append(Constraint(p.symbol, False, f"{p.name} >= 0"))
        elif "negative" in p.assumptions:
            out.append(Constraint(-p.symbol, True, f"{p.name} < 0"))
    syms = set(law.symbols)
    for i, pt in enumerate(law.points):
        if pt.mass.free_symbols - syms or not _signed(pt.mass, syms, True):
            out.append(Constraint(pt.mass, True, f"mass of point {i + 1} > 0"))
    for what, bodies in (("rotor", law.rotors), ("body", law.bodies)):
        for i, b in enumerate(bodies):
            for label, e, strict in ((f"mass of {what} {i + 1}", b.mass, what == "body"),
                                     (f"moment of inertia of {what} {i + 1}", b.inertia,
                                      what == "rotor")):
                if e.is_number or _signed(e, syms, strict):
                    continue     # a number was checked when read; a symbol by its assumption
                out.append(Constraint(sp.expand(e), strict,
                                      f"{label} {'>' if strict else '>='} 0"))
    for key in ("along", "turning"):
        e = getattr(law.dissipation, key)
        if not (e.is_number or _signed(e, syms, False)):
            out.append(Constraint(sp.expand(e), False, f"[dissipation] {key} >= 0"))
    if not law.platform_mass.is_Symbol:
        out.append(Constraint(law.platform_mass, True, "platform mass > 0"))
    d1, d2 = law.platform_com
    central = law.platform_inertia - law.platform_mass * (d1**2 + d2**2)
    out.append(Constraint(sp.expand(central), True,
                          "platform moment of inertia about its centre of mass > 0"))
    return tuple(out)


def _dimensionless(law: Law, geo: mechanics.MassGeometry, dim: System) -> System:
    spec = law.dimensionless
    where = f"{path_text(law.path)}: [dimensionless]"
    reserved = {m: geo.m, c1: geo.c1, c2: geo.c2, I: geo.I, k: geo.k}
    tau, tau_of_t = spec.time
    kappa = sp.diff(tau_of_t, t)                       # tau = kappa * t
    new_state = tuple(s for s, _ in spec.state)
    phi_map = [e.xreplace(reserved) for _, e in spec.state]
    momenta = ", ".join(map(str, dim.state))
    stray = set().union(*(e.free_symbols for e in phi_map)) & ({P, M} - set(dim.state))
    if stray:
        raise DerivationError(f"{where} state: uses {', '.join(sorted(map(str, stray)))}, "
                              f"not a momentum of this law (its momenta: {momenta})")
    # invert the state map for the momenta (P, M)
    sol = sp.solve([s - e for s, e in zip(new_state, phi_map, strict=True)], list(dim.state),
                   dict=True)
    if len(sol) != 1:
        raise DerivationError(f"{where} state: the map to {', '.join(map(str, new_state))} "
                              f"is not invertible for {momenta}")
    inverse = sol[0]
    # chain rule: dZ/dtau = (dZ/dP P' + dZ/dM M' + dZ/dt) / kappa
    new_rhs = []
    for e in phi_map:
        d = sum((sp.diff(e, s) * f for s, f in zip(dim.state, dim.rhs, strict=True)),
                sp.Integer(0)) + sp.diff(e, t)
        new_rhs.append(d / kappa)
    t_of_tau = tau / kappa
    to_new = {**inverse}

    def in_new_vars(e):
        return e.xreplace(to_new).subs(t, t_of_tau)

    new_rhs = [in_new_vars(e) for e in new_rhs]
    # velocities and configuration, rescaled
    om = in_new_vars(dim.velocities["omega"] / kappa)
    pos = dict(spec.position)
    if pos:
        (Xs, Xe), (Ys, Ye) = spec.position
        sx, sy = sp.diff(Xe, x), sp.diff(Ye, y)
        if sx != sp.diff(Ye, y) or sx.free_symbols & {x, y} or sp.diff(Xe, y) != 0:
            raise DerivationError(f"{where} position: expected X = x/s, Y = y/s with one "
                                  "constant scale s")
        v1t = in_new_vars(dim.velocities["v1"] * sx / kappa)
        # an edge law's sideways speed, scaled as v1 (the paper's edge has none: v2 = 0)
        v2t = (in_new_vars(dim.velocities["v2"] * sx / kappa) if "v2" in dim.velocities
               else None)
        config = [in_new_vars(dim.configuration[0] / kappa),
                  in_new_vars(dim.configuration[1] * sx / kappa),
                  in_new_vars(dim.configuration[2] * sy / kappa)]
        cstate = (phi, Xs, Ys)
    else:
        v1t = v2t = None
        config, cstate = [], ()

    # parameters: solve the definitions for as many dimensional parameters
    pi_syms = tuple(s for s, _ in spec.parameters)
    defs = []
    for s, e in spec.parameters:
        e = sp.cancel(e.xreplace(reserved))
        if t in e.free_symbols:
            raise DerivationError(f"{where} parameters.{s}: depends on time t ({e})")
        defs.append((s, e))
    dimensional = set(law.symbols)
    used = set().union(*(e.free_symbols for _, e in defs)) & dimensional
    scales = set().union(tau_of_t.free_symbols, *(e.free_symbols for e in phi_map),
                         *(e.free_symbols for _, e in spec.position))
    candidates = sorted(used, key=lambda s: (s in scales, law.symbols.index(s)))
    allowed = set(new_state) | {tau} | set(pi_syms)
    dynamic = set(new_state) | {tau}
    first_failure = None
    for combo in itertools.combinations(candidates, len(defs)):
        try:
            sols = sp.solve([s - e for s, e in defs], combo, dict=True)
        except NotImplementedError:
            continue
        if len(sols) != 1 or set(sols[0]) != set(combo):
            continue
        sub = sols[0]
        outputs = [e.xreplace(sub) for e in new_rhs]
        values = _scale_values(set().union(*(e.free_symbols for e in outputs)) - allowed,
                               geo.m.xreplace(sub))
        forms = [_in_new_parameters(e, allowed, dynamic, values) for e in outputs]
        out = [e for e, _ in forms]
        written = any(w for _, w in forms)
        survivors = set().union(*(e.free_symbols for e in out)) - allowed
        if survivors:
            first_failure = first_failure or (combo, survivors)
            continue
        extra = [_in_new_parameters(e.xreplace(sub), allowed | {phi}, dynamic | {phi},
                                    values)[0]
                 for e in [om, *config] + [v for v in (v1t, v2t) if v is not None]]
        survivors = set().union(*(e.free_symbols for e in extra)) - allowed - {phi}
        if survivors:
            first_failure = first_failure or (combo, survivors)
            continue
        om_n, *config_n = extra[: 1 + len(config)]
        velocities = {"omega": om_n}
        if v1t is not None:
            velocities = {"v1": extra[1 + len(config)], "omega": om_n}
        if v2t is not None:
            velocities["v2"] = extra[-1]
        period = None
        if law.period is not None:
            period = sp.simplify((kappa * law.period).xreplace(sub))
            if period.free_symbols - set(pi_syms):
                raise DerivationError(f"{where}: the period in {tau} depends on "
                                      f"{', '.join(sorted(map(str, period.free_symbols)))}")
        return System(
            form="dimensionless", state=new_state, time=tau, parameters=pi_syms,
            rhs=tuple(out), velocities=velocities, configuration=tuple(config_n),
            configuration_state=cstate,
            divergence=_dimensionless_divergence(out, new_state, written, dynamic),
            period=period, region=_region_in(dim.region, sub, set(pi_syms), where),
            substitution=sub,
        )
    if first_failure is None:
        raise DerivationError(f"{where} parameters: cannot solve the definitions of "
                              f"{', '.join(map(str, pi_syms))} for dimensional parameters")
    combo, survivors = first_failure
    raise DerivationError(
        f"{where}: the dimensionless system still depends on "
        f"{', '.join(sorted(map(str, survivors)))} (after eliminating "
        f"{', '.join(map(str, combo))}); add dimensionless parameters or change the scales"
    )


def _region_in(region, sub, pi_syms, where) -> tuple[Constraint, ...]:
    """The physical region in the dimensionless parameters: each condition g > 0 with the
    dimensional parameters eliminated and positive scale factors divided out."""
    out = []
    for c in region:
        g = sp.factor(sp.cancel(sp.together(c.expr.xreplace(sub))))
        num, den = sp.fraction(g)
        cn, fn = sp.factor_list(num)
        cd, fd = sp.factor_list(den)
        coeff = cn / cd
        factors = list(fn) + [(b, -e) for b, e in fd]
        keep = sp.Integer(1) if coeff > 0 else sp.Integer(-1)
        ok = True
        for base, e in factors:
            fs = base.free_symbols
            if fs and fs <= pi_syms:
                keep *= base**e
            elif base.is_positive:
                continue
            else:
                ok = False
        if not ok or keep.is_number:
            continue          # trivially true, or not expressible in the new parameters
        out.append(Constraint(keep, c.strict, c.origin))
    return tuple(out)


def reserved_symbols():
    return dict(RESERVED)


__all__ = ["Constraint", "Model", "System", "derive", "is_zero"]
