"""Equations of motion of a sleigh carrying point masses, from first principles.

The chain (paper section 1): positions rho_i(t) on the platform -> kinetic energy
T(v1, v2, omega, t) of platform and points (velocities of material points in the moving
frame) -> Poincare equations on SE(2) with the constraint multiplier, eq01 (1.5), whose
structure constants are computed from the frame vector fields of eq112 (1.2) -> restriction
to the knife-edge constraint v2 = 0 -> momenta P, M eq02 (1.6) -> the reduced system in
(P, M) and the configuration equations. Nothing of eq03 (1.7) or eq004 (1.8) is typed in;
those printed equations are what the tests compare the result with.

Rigid bodies on the platform (``[[rotors]]``, ``[[bodies]]``, the paper's Remark 1) add
their mass through the velocity of their centre of mass and their own spin
``inertia*(omega + dangle/dt)**2/2``; viscous resistance (``[dissipation]``) adds the
generalised forces -dR/dw of a Rayleigh function R(v1, v2, omega) to the Poincare
equations (docs/rotors.md).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import sympy as sp

from derive.algebra.zero import fraction_terms
from derive.law.format import Law
from derive.law.symbols import M, P, omega, phi, t, v1, v2, x, y

#: body-frame velocities (v1, v2, omega): translational velocity of R in the moving axes
W = (v1, v2, omega)
#: configuration coordinates of SE(2)
Q = (x, y, phi)


def frame_fields() -> sp.Matrix:
    """The vector fields X_i on SE(2) with q' = sum_i w_i X_i (eq112 (1.2)): columns are the
    moving axes e1, e2 expressed in Oxy, and the rotation."""
    return sp.Matrix([
        [sp.cos(phi), -sp.sin(phi), 0],
        [sp.sin(phi), sp.cos(phi), 0],
        [0, 0, 1],
    ])


@functools.lru_cache(maxsize=1)
def structure_constants() -> dict[tuple[int, int, int], sp.Expr]:
    """c[i, j, k] with [X_i, X_j] = sum_k c[i, j, k] X_k, from the Lie brackets of the
    frame fields (must come out constant: SE(2) is a Lie group). Computed once per process
    (the same numbers for every law; callers must not modify the dict)."""
    X = frame_fields()
    cols = [X[:, i] for i in range(3)]
    J = [c.jacobian(Q) for c in cols]
    # X is a rotation block and a 1: its inverse is its transpose, and sin**2 = 1 - cos**2
    # reduces each coefficient, a polynomial in sin(phi), cos(phi), to its constant
    # (simplify() would take seconds, on every derivation)
    assert sp.expand(X.T * X - sp.eye(3)).subs(sp.sin(phi) ** 2, 1 - sp.cos(phi) ** 2) \
        .applyfunc(sp.expand) == sp.zeros(3, 3)
    out = {}
    for i in range(3):
        for j in range(3):
            bracket = J[j] * cols[i] - J[i] * cols[j]
            coeffs = sp.expand(X.T * bracket)
            for kk in range(3):
                c = sp.expand(coeffs[kk].subs(sp.sin(phi) ** 2, 1 - sp.cos(phi) ** 2))
                if c.free_symbols:
                    c = sp.simplify(c)
                assert not c.free_symbols, "structure constants of SE(2) must be constant"
                out[(i, j, kk)] = c
    return out


@dataclass(frozen=True)
class MassGeometry:
    """The four given functions of time eq001 (1.4), and the total mass."""
    m: sp.Expr
    c1: sp.Expr
    c2: sp.Expr
    I: sp.Expr
    k: sp.Expr


def mass_geometry(law: Law) -> MassGeometry:
    """Total mass, centre of mass, moment of inertia about R and gyrostatic momentum, from
    their definitions as sums over the platform and the points."""
    m_total = law.platform_mass + sum((p.mass for p in law.points), sp.Integer(0))
    first = [law.platform_mass * law.platform_com[j] for j in range(2)]
    inertia = law.platform_inertia
    gyro = sp.Integer(0)
    for p in law.points:
        r1, r2 = p.rho
        first[0] += p.mass * r1
        first[1] += p.mass * r2
        inertia += p.mass * (r1**2 + r2**2)
        gyro += p.mass * (r1 * sp.diff(r2, t) - r2 * sp.diff(r1, t))
    for body in law.rigid_bodies:
        r1, r2 = body.position
        m_total += body.mass
        first[0] += body.mass * r1
        first[1] += body.mass * r2
        inertia += body.mass * (r1**2 + r2**2) + body.inertia
        gyro += (body.mass * (r1 * sp.diff(r2, t) - r2 * sp.diff(r1, t))
                 + body.inertia * sp.diff(body.angle, t))
    return MassGeometry(m_total, first[0] / m_total, first[1] / m_total, inertia, gyro)


def _velocity(r1: sp.Expr, r2: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
    """Absolute velocity, in the moving axes, of a point with platform coordinates (r1, r2)(t):
    v_R + omega x r + dr/dt."""
    return (v1 - omega * r2 + sp.diff(r1, t), v2 + omega * r1 + sp.diff(r2, t))


def kinetic_energy(law: Law) -> sp.Expr:
    """T(v1, v2, omega, t): the platform by Koenig's theorem (its centre of mass d, its moment
    of inertia I_s about R), plus one term per moving point."""
    d1, d2 = law.platform_com
    u1, u2 = _velocity(d1, d2)
    T = sp.Rational(1, 2) * law.platform_mass * (u1**2 + u2**2)
    T += sp.Rational(1, 2) * (law.platform_inertia - law.platform_mass * (d1**2 + d2**2)) * omega**2
    for p in law.points:
        u1, u2 = _velocity(*p.rho)
        T += sp.Rational(1, 2) * p.mass * (u1**2 + u2**2)
    for body in law.rigid_bodies:
        # Koenig: the centre of mass moves as a point, and the body spins at the platform's
        # rate plus its own relative one
        u1, u2 = _velocity(*body.position)
        T += sp.Rational(1, 2) * body.mass * (u1**2 + u2**2)
        T += sp.Rational(1, 2) * body.inertia * (omega + sp.diff(body.angle, t))**2
    return T


def rayleigh_function(law: Law) -> sp.Expr:
    """R(v1, v2, omega) of the law's viscous resistance: the force -along*v1 at the contact
    point R along the knife edge has the power -along*v1**2 (no moment about R), the torque
    -turning*omega the power -turning*omega**2; R is half the dissipated power."""
    d = law.dissipation
    return sp.Rational(1, 2) * (d.along * v1**2 + d.turning * omega**2)


def generalised_forces(R: sp.Expr) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """Q_i = -dR/dw_i, the generalised forces of the Rayleigh function in the body-frame
    velocities (v1, v2, omega)."""
    return tuple(-sp.diff(R, w) for w in W)


def poincare_equations(T: sp.Expr, lam: sp.Symbol,
                       forces=(0, 0, 0)) -> list[tuple[sp.Expr, sp.Expr]]:
    """The Poincare (Lagrange with multiplier) equations on SE(2), eq01 (1.5), as pairs
    (momentum d T/d w_i, right-hand side of its time derivative), with the multiplier ``lam``
    of the constraint v2 = 0 in the v2 equation and the generalised ``forces`` Q_i (of a
    Rayleigh function, :func:`generalised_forces`) added."""
    c = structure_constants()
    grad = [sp.diff(T, w) for w in W]
    constraint = (0, 1, 0)  # the knife edge: (v_R, n) = 0 with n = e2
    eqs = []
    for i in range(3):
        rhs = sum(c[(j, i, kk)] * W[j] * grad[kk] for j in range(3) for kk in range(3))
        eqs.append((grad[i], rhs + lam * constraint[i] + forces[i]))
    return eqs


@dataclass(frozen=True)
class Reduced:
    """The reduced system in (P, M), before any simplification (a law's ``[[edges]]``: in
    the momenta ``state`` of their independent velocities, derive.mechanics.constraints)."""
    momenta: dict[str, sp.Expr]        # P, M in (v1, omega, t) on v2 = 0
    velocities: dict[str, sp.Expr]     # v1, omega in (P, M, t)
    rhs: tuple[sp.Expr, ...]           # dP/dt, dM/dt in (P, M, t)
    configuration: tuple[sp.Expr, ...]  # dphi/dt, dx/dt, dy/dt in (P, M, t, phi)
    state: tuple[sp.Symbol, ...] = (P, M)


#: a coefficient of T whose expansion would have more than this many terms is kept as
#: written (the moment of inertia of a point on a sum of 60 harmonics: 665 operations as
#: written, 21663 expanded; the largest of the shipped laws expands to 77 operations)
EXPANSION_TERMS = 400


def _multiplied_out(e: sp.Expr) -> sp.Expr:
    """A coefficient of T expanded, unless that would have more than EXPANSION_TERMS terms
    (counted in a sparse polynomial ring, :func:`derive.algebra.zero.fraction_terms`): the
    square of a long sum is its products two by two, and every expression of the system
    built from them would carry all of those."""
    n = fraction_terms(e)
    return e if n is not None and n > EXPANSION_TERMS else sp.expand(e)


def reduce_equations(T: sp.Expr, R: sp.Expr | None = None) -> Reduced:
    """Restrict eq01 to v2 = 0, drop the equation carrying the multiplier, pass to the
    momenta (P, M) and solve the linear relation for the velocities (v1, omega).

    ``R`` is the Rayleigh function of the viscous resistance (default none); its
    generalised forces join the right-hand sides.

    The algebra runs on placeholder symbols for the coefficients of T, so that expressions
    stay linear in size in the number of points; the coefficients are put back at the end.
    """
    lam = sp.Dummy("lambda")
    forces = generalised_forces(sp.Integer(0) if R is None else R)
    on = {v2: 0}
    # T is quadratic in (v1, v2, omega): T = 1/2 w.G.w + g.w + T0. Exactly so when its
    # Hessian in w is free of w: then dT/dw = G w + g with g = dT/dw at w = 0, so the
    # placeholder form below is dT/dw itself (checked here rather than by expanding
    # dT/dw - (G w + g), which for a law of many harmonics costs a minute)
    grad = [sp.diff(T, w) for w in W]      # once: the Hessian's upper triangle and g from it
    G = sp.zeros(3, 3)
    for i in range(3):
        for j in range(i, 3):
            G[i, j] = G[j, i] = grad[i].diff(W[j])     # as sympy.hessian, without re-deriving
    assert not any(G[i, j].has(*W) for i in range(3) for j in range(3)), "T is not quadratic"
    g = [gr.subs({v1: 0, v2: 0, omega: 0}) for gr in grad]
    gsym = {(i, j): sp.Dummy(f"G{i}{j}") for i in range(3) for j in range(i, 3)}
    hsym = [sp.Dummy(f"g{i}") for i in range(3)]
    back = {}
    for (i, j), s in gsym.items():
        back[s] = _multiplied_out(G[i, j])
    for i, s in enumerate(hsym):
        back[s] = _multiplied_out(g[i])
    Gs = sp.Matrix(3, 3, lambda i, j: gsym[(min(i, j), max(i, j))])
    grad_s = list(Gs * sp.Matrix(W) + sp.Matrix(hsym))  # dT/dw in placeholder form
    # eq01 from T (in the placeholder form of T - T0, whose gradient in w is T's): drop
    # the v2 equation (the only one with the multiplier) and restrict to v2 = 0
    T_s = sp.expand((sp.Matrix(W).T * Gs * sp.Matrix(W))[0, 0] / 2
                    + sum(h * w for h, w in zip(hsym, W, strict=True)))
    eqs = poincare_equations(T_s, lam, forces)
    kept = [(mom, rhs) for mom, rhs in eqs if not rhs.has(lam)]
    assert len(kept) == 2, "exactly one equation carries the multiplier"
    # momenta of the kept directions, on the constraint
    idx = [W.index(v1), W.index(omega)]
    mom = [grad_s[i].subs(on) for i in idx]
    # the reduced right-hand sides use the same placeholders
    c = structure_constants()
    rhs_s = []
    for i in idx:
        r = sum(c[(j, i, kk)] * W[j] * grad_s[kk] for j in range(3) for kk in range(3))
        rhs_s.append(sp.expand((r + forces[i]).subs(on)))
    # check against the equations built from T (placeholders: no coefficient is expanded)
    for (_mom, rhs_T), r in zip(kept, rhs_s, strict=True):
        assert sp.expand(r - rhs_T.subs(on)) == 0
    # linear relation (P, M) = A (v1, omega) + b, solved for the velocities
    A = sp.Matrix(2, 2, lambda r, s: sp.diff(mom[r], (v1, omega)[s]))
    b = sp.Matrix([mom[r].subs({v1: 0, omega: 0}) for r in range(2)])
    det = A.det()
    vel = A.adjugate() * (sp.Matrix([P, M]) - b) / det
    vel_sub = {v1: vel[0], omega: vel[1]}
    rhs = tuple(r.xreplace(vel_sub).xreplace(back) for r in rhs_s)
    velocities = {"v1": vel[0].xreplace(back), "omega": vel[1].xreplace(back)}
    X = frame_fields()
    qdot = X * sp.Matrix([v1, 0, omega])
    config = (qdot[2], qdot[0], qdot[1])
    configuration = tuple(e.xreplace(vel_sub).xreplace(back) for e in config)
    momenta = {"P": mom[0].xreplace(back), "M": mom[1].xreplace(back)}
    return Reduced(momenta, velocities, rhs, configuration)


#: what the generated ``actuators`` function gives for each point, rotor and body, in order
POINT_QUANTITIES = ("rho1", "rho2", "drho1", "drho2", "ddrho1", "ddrho2", "mass")
BODY_QUANTITIES = POINT_QUANTITIES + ("angle", "rate", "angular_acceleration", "inertia")
ROTOR_QUANTITIES = BODY_QUANTITIES + ("torque",)


def actuators(law: Law, omega_dot: sp.Expr | None) -> tuple[tuple[str, sp.Expr], ...]:
    """The prescribed motions on the platform, as the actuators that drive them see them
    (docs/optimize.md): for each point its position rho(t) in the platform frame, the
    relative velocity and acceleration rho', rho'' and its mass; for each rotor and body
    the same for its centre of mass and its angle relative to the platform with the
    relative rate and acceleration and its moment of inertia. A rotor (balanced: its centre
    of mass on its axis) adds the torque its motor exerts on it about the axis,
    ``inertia*(omega' + angle'')``, its absolute spin's rate of change (the platform feels
    the opposite); ``omega_dot`` is omega' along the motion, a function of (P, M, t).
    Names are ``<name>.<quantity>`` with the law's names of points, rotors and bodies."""
    out = []

    def centre(name, r, mass):
        d = [sp.diff(e, t) for e in r]
        dd = [sp.diff(e, t) for e in d]
        for q, e in zip(POINT_QUANTITIES, (*r, *d, *dd, mass), strict=True):
            out.append((f"{name}.{q}", e))

    for p in law.points:
        centre(p.name, p.rho, p.mass)
    for b in law.rigid_bodies:
        centre(b.name, b.position, b.mass)
        rate = sp.diff(b.angle, t)
        acc = sp.diff(rate, t)
        for q, e in zip(BODY_QUANTITIES[len(POINT_QUANTITIES):],
                        (b.angle, rate, acc, b.inertia), strict=True):
            out.append((f"{b.name}.{q}", e))
        if b.kind == "rotor":
            out.append((f"{b.name}.torque", b.inertia * (omega_dot + acc)))
    return tuple(out)


def freeze(expr: sp.Expr, variables) -> tuple[sp.Expr, dict]:
    """``expr`` with every largest subexpression free of ``variables`` replaced by a
    symbol, and the map back. Differentiating the frozen form in a variable gives the same
    derivative without sympy looking into the coefficient functions of time (for a law of
    many harmonics each is a long sum, and every product built by the chain rule would ask
    its assumptions)."""
    variables = set(variables)
    names: dict = {}

    def walk(e):
        if e.is_Atom:
            return e
        if not (e.free_symbols & variables):
            if e not in names:
                names[e] = sp.Dummy(f"f{len(names)}")
            return names[e]
        return e.func(*(walk(a) for a in e.args))

    return walk(expr), {d: e for e, d in names.items()}


def divergence(rhs, state) -> sp.Expr:
    """div of the vector field ``rhs`` on ``state``."""
    total = sp.Integer(0)
    for f, s in zip(rhs, state, strict=True):
        frozen, back = freeze(f, state)
        total += sp.diff(frozen, s).xreplace(back)
    return total
