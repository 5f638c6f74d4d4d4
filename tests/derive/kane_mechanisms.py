"""Independent Kane reference derivation for the constrained-mechanism cross-check.

This module derives the equations of motion of three planar nonholonomic
mechanisms with ``sympy.physics.mechanics.KanesMethod`` (velocity constraints,
dependent speeds), written from scratch from the geometry below, and
evaluates them numerically.  It deliberately imports nothing from the
repository's ``derive`` or ``sleigh`` packages: it is the independent side of
a cross-check against the constrained Poincare-equations derivation.

Conventions
-----------
* Inertial axes ``N.x``, ``N.y``.  Base-body configuration ``(x, y, phi)``:
  ``x, y`` the inertial position of the base reference point ``R``, ``phi``
  the angle of the body axis ``e1`` from ``N.x``; ``e2`` is ``e1`` turned by
  +90 degrees.
* Generalised speeds ``u = w = (v1, v2, omega)``: the body-frame components of
  the velocity of ``R`` along ``e1, e2`` and ``omega = dphi/dt``.  Kinematic
  differential equations ``xdot = v1 cos phi - v2 sin phi``,
  ``ydot = v1 sin phi + v2 cos phi``, ``phidot = omega``.
* Shape variables are prescribed explicit functions of ``t``
  (``dynamicsymbols._t``).  No forces other than the constraint forces.
* A knife edge / wheel at ``C`` with rolling direction ``d`` imposes
  ``v_C . n = s(t)``, ``n`` = ``d`` turned by +90 degrees.

Mechanisms (parameters are sympy symbols; defaults in ``MECHANISMS``)
--------------------------------------------------------------------
``"sleigh"``
    Platform (mass ``m_s``, centre of mass ``(d1, d2)`` in body coordinates,
    inertia ``I_c`` about it), knife edge at ``R`` along ``e1`` with slip
    ``v2 = s(t) = sigma0 + sigma1 sin(Omega t)``, plus a point mass ``m_p``
    at body coordinates ``(a, b sin(Omega t))``.  One constraint;
    independent speeds ``(v1, omega)``, dependent ``v2``.
``"roller_racer"``
    Rear body (``m1``, centre of mass ``(d1, 0)``, inertia ``I1``), ``R`` the
    rear axle midpoint, wheels along ``e1`` (``v2 = 0``); hinge ``H`` at
    ``(l1, 0)``.  Front body turned by ``psi(t) = A sin(Omega t)``: axle
    midpoint ``H + l2 e1'``, wheels along ``e1'``; centre of mass
    ``H + d2 e1'``, mass ``m2``, inertia ``I2``.  Two constraints;
    independent ``v1``, dependent ``(v2, omega)``.
``"snakeboard"``
    Board (``m``, inertia ``I`` about ``R`` = its centre of mass), axles at
    ``(+-l, 0)``, front wheels along ``e1`` turned by ``phi_f = A sin(Omega t)``,
    rear along ``e1`` turned by ``phi_b = -A sin(Omega t)``; balanced rotor at
    ``R`` with inertia ``Jr`` and relative angle ``psi = B sin(Omega t + theta)``.
    Massless trucks.  Two constraints; independent ``v1``, dependent
    ``(v2, omega)``.

The accelerations of all three speeds come from Kane's mass matrix and
forcing (``KanesMethod.mass_matrix`` / ``forcing``): the rows for the
independent speeds are Kane's nonholonomic equations ``Fr~ + Fr*~ = 0``, the
rows for the dependent speeds are the time derivative of the velocity
constraints that ``KanesMethod`` builds (explicit ``t`` dependence included).
The square linear system is solved with ``numpy.linalg.solve``.

API: ``MECHANISMS``, ``constraint_rows``, ``accelerations``,
``kinetic_energy``.
"""

from __future__ import annotations

import functools

import numpy as np
import sympy as sp
from sympy.physics.mechanics import (
    KanesMethod,
    Particle,
    Point,
    ReferenceFrame,
    RigidBody,
    dynamicsymbols,
    inertia,
)
from sympy.physics.mechanics import kinetic_energy as _mech_kinetic_energy

__all__ = ["MECHANISMS", "constraint_rows", "accelerations", "kinetic_energy"]

MECHANISMS: dict[str, dict[str, float]] = {
    "sleigh": {
        "m_s": 1.0,
        "I_c": 0.15,
        "d1": 0.6,
        "d2": 0.25,
        "m_p": 0.4,
        "a": 0.3,
        "b": 0.35,
        "Omega": 1.3,
        "sigma0": 0.05,
        "sigma1": 0.1,
    },
    "roller_racer": {
        "m1": 1.0,
        "I1": 0.12,
        "d1": 0.35,
        "l1": 0.8,
        "m2": 0.7,
        "I2": 0.08,
        "d2": 0.2,
        "l2": 0.45,
        "A": 0.4,
        "Omega": 1.3,
    },
    "snakeboard": {
        "m": 1.0,
        "I": 0.2,
        "l": 0.5,
        "Jr": 0.1,
        "A": 0.4,
        "B": 0.9,
        "Omega": 1.3,
        "theta": 0.7,
    },
}


class _Model:
    """Lambdified Kane equations of one mechanism."""

    def __init__(self, params, A_fn, b_fn, M_fn, F_fn, T_fn, n_ind, derive_seconds):
        self.params = params          # ordered tuple of parameter names
        self.A_fn = A_fn              # (t, *p) -> (k, 3)
        self.b_fn = b_fn              # (t, *p) -> (k,)
        self.M_fn = M_fn              # (t, v1, v2, omega, *p) -> (3, 3)
        self.F_fn = F_fn              # (t, v1, v2, omega, *p) -> (3,)
        self.T_fn = T_fn              # (t, v1, v2, omega, *p) -> scalar
        self.n_ind = n_ind
        self.derive_seconds = derive_seconds


def _build(name):
    """Set up frames, points, bodies and velocity constraints of ``name``.

    Returns (q, u_ind, u_dep, kd_eqs, vel_cons, bodies, N, param_symbols).
    """
    t = dynamicsymbols._t
    x, y, phi = dynamicsymbols("x y phi")
    v1, v2, om = dynamicsymbols("v1 v2 omega")
    q = [x, y, phi]
    kd = [
        x.diff(t) - (v1 * sp.cos(phi) - v2 * sp.sin(phi)),
        y.diff(t) - (v1 * sp.sin(phi) + v2 * sp.cos(phi)),
        phi.diff(t) - om,
    ]

    N = ReferenceFrame("N")
    B = ReferenceFrame("B")           # base body, B.x = e1, B.y = e2
    B.orient_axis(N, N.z, phi)
    B.set_ang_vel(N, om * N.z)        # express in speeds, not qdot
    O = Point("O")
    O.set_vel(N, 0)
    R = Point("R")
    R.set_pos(O, x * N.x + y * N.y)
    R.set_vel(N, v1 * B.x + v2 * B.y)

    def attach(name_, rel):
        """Point at R + rel (rel may depend on t); velocity by transport."""
        P = Point(name_)
        P.set_pos(R, rel)
        P.set_vel(N, R.vel(N) + rel.dt(N))
        return P

    syms = {k: sp.Symbol(k, real=True) for k in MECHANISMS[name]}
    S = syms

    if name == "sleigh":
        u_ind, u_dep = [v1, om], [v2]
        s_t = S["sigma0"] + S["sigma1"] * sp.sin(S["Omega"] * t)
        G = attach("G", S["d1"] * B.x + S["d2"] * B.y)
        P = attach("P", S["a"] * B.x + S["b"] * sp.sin(S["Omega"] * t) * B.y)
        plat = RigidBody("plat", G, B, S["m_s"], (inertia(B, 0, 0, S["I_c"]), G))
        pm = Particle("pm", P, S["m_p"])
        bodies = [plat, pm]
        vel_cons = [R.vel(N).dot(B.y) - s_t]
    elif name == "roller_racer":
        u_ind, u_dep = [v1], [v2, om]
        psi = S["A"] * sp.sin(S["Omega"] * t)
        B2 = ReferenceFrame("B2")
        B2.orient_axis(B, B.z, psi)   # ang vel psi'(t) B.z relative to B
        G1 = attach("G1", S["d1"] * B.x)
        G2 = attach("G2", S["l1"] * B.x + S["d2"] * B2.x)
        C2 = attach("C2", S["l1"] * B.x + S["l2"] * B2.x)
        body1 = RigidBody("body1", G1, B, S["m1"], (inertia(B, 0, 0, S["I1"]), G1))
        body2 = RigidBody("body2", G2, B2, S["m2"], (inertia(B2, 0, 0, S["I2"]), G2))
        bodies = [body1, body2]
        vel_cons = [R.vel(N).dot(B.y), C2.vel(N).dot(B2.y)]
    elif name == "snakeboard":
        u_ind, u_dep = [v1], [v2, om]
        phif = S["A"] * sp.sin(S["Omega"] * t)
        phib = -S["A"] * sp.sin(S["Omega"] * t)
        psi = S["B"] * sp.sin(S["Omega"] * t + S["theta"])
        Ff = ReferenceFrame("Ff")
        Ff.orient_axis(B, B.z, phif)
        Fb = ReferenceFrame("Fb")
        Fb.orient_axis(B, B.z, phib)
        Rot = ReferenceFrame("Rot")
        Rot.orient_axis(B, B.z, psi)
        Cf = attach("Cf", S["l"] * B.x)
        Cb = attach("Cb", -S["l"] * B.x)
        board = RigidBody("board", R, B, S["m"], (inertia(B, 0, 0, S["I"]), R))
        rotor = RigidBody("rotor", R, Rot, sp.Integer(0), (inertia(Rot, 0, 0, S["Jr"]), R))
        bodies = [board, rotor]
        vel_cons = [Cf.vel(N).dot(Ff.y), Cb.vel(N).dot(Fb.y)]
    else:
        raise KeyError(f"unknown mechanism {name!r}; known: {sorted(MECHANISMS)}")

    return q, u_ind, u_dep, kd, vel_cons, bodies, N, syms


@functools.lru_cache(maxsize=None)
def _model(name: str) -> _Model:
    import time

    t0 = time.perf_counter()
    t = dynamicsymbols._t
    q, u_ind, u_dep, kd, vel_cons, bodies, N, syms = _build(name)
    u = u_ind + u_dep
    kane = KanesMethod(
        N,
        q_ind=q,
        u_ind=u_ind,
        u_dependent=u_dep,
        kd_eqs=kd,
        velocity_constraints=vel_cons,
    )
    kane.kanes_equations(bodies, loads=[])
    M = kane.mass_matrix       # rows: Kane (independent), acceleration constraints
    F = kane.forcing
    T = _mech_kinetic_energy(N, *bodies)

    # Plain symbols for lambdify; phi (and x, y) drop out by invariance, so
    # evaluate at phi = 0 (x = y = 0) exactly.
    v1s, v2s, oms = sp.symbols("v1_ v2_ omega_", real=True)
    udot = [ui.diff(t) for ui in u]
    if any(M.has(ud) or F.has(ud) for ud in udot):
        raise RuntimeError("udot left in Kane forcing")
    # Kane's equations and the constraints come out in speeds; the energy is
    # built from the same velocities.  Replace any qdot left just in case.
    qdot = [qi.diff(t) for qi in q]
    kdd = kane.kindiffdict()
    M, F, T = M.subs(kdd), F.subs(kdd), T.subs(kdd)
    if any(e.has(qd) for e in (M, F, T) for qd in qdot):
        raise RuntimeError("qdot left in Kane equations")
    rep = {q[0]: 0, q[1]: 0, q[2]: 0}
    # Order the speed substitution as (v1, v2, omega) independent of u order.
    v1, v2, om = dynamicsymbols("v1 v2 omega")
    rep.update({v1: v1s, v2: v2s, om: oms})

    # Reorder columns of M from Kane's u order to (v1, v2, omega).
    col = [u.index(v1), u.index(v2), u.index(om)]
    M = M[:, col]
    Msub = M.xreplace(rep)
    Fsub = F.xreplace(rep)
    Tsub = T.xreplace(rep)

    cons = sp.Matrix([c for c in vel_cons]).xreplace(rep)
    wsyms = [v1s, v2s, oms]
    Acon = cons.jacobian(wsyms)
    bcon = -cons.xreplace(dict.fromkeys(wsyms, 0))

    pnames = tuple(syms)
    psyms = [syms[k] for k in pnames]
    args_t = [t] + psyms
    args_tw = [t] + wsyms + psyms
    A_fn = sp.lambdify(args_t, Acon, modules="numpy", cse=True)
    b_fn = sp.lambdify(args_t, bcon, modules="numpy", cse=True)
    M_fn = sp.lambdify(args_tw, Msub, modules="numpy", cse=True)
    F_fn = sp.lambdify(args_tw, Fsub, modules="numpy", cse=True)
    T_fn = sp.lambdify(args_tw, Tsub, modules="numpy", cse=True)
    return _Model(pnames, A_fn, b_fn, M_fn, F_fn, T_fn, len(u_ind),
                  time.perf_counter() - t0)


def _pvals(name: str, params: dict, model: _Model) -> list[float]:
    if name not in MECHANISMS:
        raise KeyError(f"unknown mechanism {name!r}; known: {sorted(MECHANISMS)}")
    unknown = set(params) - set(MECHANISMS[name])
    if unknown:
        raise KeyError(f"unknown parameters for {name!r}: {sorted(unknown)}")
    merged = {**MECHANISMS[name], **params}
    return [float(merged[k]) for k in model.params]


def constraint_rows(name: str, params: dict, t: float) -> tuple[np.ndarray, np.ndarray]:
    """(A, b) with the constraints A @ w = b at time t: A shape (k, 3), b shape (k,).

    Missing parameters take their ``MECHANISMS[name]`` defaults.
    """
    model = _model(name)
    p = _pvals(name, params, model)
    A = np.array(model.A_fn(float(t), *p), dtype=float).reshape(-1, 3)
    b = np.array(model.b_fn(float(t), *p), dtype=float).reshape(-1)
    return A, b


def accelerations(name: str, params: dict, t: float, w) -> np.ndarray:
    """dw/dt (3 floats) at time t for velocities w = (v1, v2, omega) on the constraints."""
    model = _model(name)
    p = _pvals(name, params, model)
    w = np.asarray(w, dtype=float).reshape(3)
    t = float(t)
    A = np.array(model.A_fn(t, *p), dtype=float).reshape(-1, 3)
    b = np.array(model.b_fn(t, *p), dtype=float).reshape(-1)
    res = A @ w - b
    scale = 1.0 + np.abs(A).dot(np.abs(w)).max() + np.abs(b).max()
    assert np.all(np.abs(res) <= 1e-9 * scale), f"w violates the constraints: {res}"
    M = np.array(model.M_fn(t, *w, *p), dtype=float).reshape(3, 3)
    F = np.array(model.F_fn(t, *w, *p), dtype=float).reshape(3)
    return np.linalg.solve(M, F)


def kinetic_energy(name: str, params: dict, t: float, w) -> float:
    """The total kinetic energy of all bodies and points at velocities w and time t."""
    model = _model(name)
    p = _pvals(name, params, model)
    w = np.asarray(w, dtype=float).reshape(3)
    return float(model.T_fn(float(t), *w, *p))
