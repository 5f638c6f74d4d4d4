"""The paper's printed equations, typed in as the test oracle (never used by derive).

Labels follow docs/architecture.md: eq001 (1.4), eq02 (1.6), eq03 (1.7), eq004 (1.8), eq04 (3.2).
"""

from __future__ import annotations

import sympy as sp

t = sp.Symbol("t", real=True)


def _masses(law):
    """(mass, position) of the points and of the rigid bodies' centres of mass."""
    return ([(p.mass, p.rho) for p in law.points]
            + [(b.mass, b.position) for b in law.rotors + law.bodies])


def eq001(law):
    """k, I, c1, c2 and m from the point positions (eq001 (1.4)); a rigid body (Remark 1)
    counts as a point at its centre of mass plus its own inertia J in I and J*theta' in k."""
    pts = _masses(law)
    bodies = law.rotors + law.bodies
    m = law.platform_mass + sum((mi for mi, _ in pts), sp.Integer(0))
    k = sum((mi * (r[0] * sp.diff(r[1], t) - r[1] * sp.diff(r[0], t)) for mi, r in pts),
            sp.Integer(0)) + sum((b.inertia * sp.diff(b.angle, t) for b in bodies), sp.Integer(0))
    I = (law.platform_inertia + sum((mi * (r[0] ** 2 + r[1] ** 2) for mi, r in pts), sp.Integer(0))
         + sum((b.inertia for b in bodies), sp.Integer(0)))
    c = [law.platform_mass / m * law.platform_com[j]
         + sum((mi * r[j] for mi, r in pts), sp.Integer(0)) / m for j in range(2)]
    return m, c[0], c[1], I, k


def relative_kinetic_energy(law):
    """The kinetic energy of the relative motion, a function of time alone that the paper's
    T leaves out: sum m |dr/dt|^2 / 2 over points and centres of mass, plus J theta'^2 / 2."""
    return (sum((mi * (sp.diff(r[0], t) ** 2 + sp.diff(r[1], t) ** 2) / 2 for mi, r in _masses(law)),
                sp.Integer(0))
            + sum((b.inertia * sp.diff(b.angle, t) ** 2 / 2 for b in law.rotors + law.bodies),
                  sp.Integer(0)))


def kinetic_energy(law, v1, v2, omega):
    """T of the entire system, section 1 (the line after T_p)."""
    m, c1, c2, I, k = eq001(law)
    return (m * (v1**2 + v2**2) / 2 + m * omega * (c1 * v2 - c2 * v1) + I * omega**2 / 2
            + m * (v1 * sp.diff(c1, t) + v2 * sp.diff(c2, t)) + k * omega)


def eq02(law, v1, omega):
    """P, M in terms of v1, omega (eq02 (1.6))."""
    m, c1, c2, I, k = eq001(law)
    return m * (v1 - c2 * omega + sp.diff(c1, t)), I * omega - m * c2 * v1 + k


def eq004(law, P, M):
    """v1, omega in terms of P, M (eq004 (1.8))."""
    m, c1, c2, I, k = eq001(law)
    dc1 = sp.diff(c1, t)
    den = I - m * c2**2
    v1 = (I * P + m * c2 * M - m * I * dc1 - m * c2 * k) / (m * den)
    omega = (c2 * P + M - m * c2 * dc1 - k) / den
    return v1, omega


def eq03(law, P, M, phi):
    """dP/dt, dM/dt, dphi/dt, dx/dt, dy/dt (eq03 (1.7)) with eq004; with viscous resistance
    the force -c_s*v1 along the knife edge and the torque -c_w*omega join dP and dM."""
    m, c1, c2, I, k = eq001(law)
    v1, omega = eq004(law, P, M)
    dc2 = sp.diff(c2, t)
    c_s, c_w = law.dissipation.along, law.dissipation.turning
    return (m * omega * (c1 * omega + dc2) - c_s * v1, -m * v1 * (c1 * omega + dc2) - c_w * omega,
            omega, v1 * sp.cos(phi), v1 * sp.sin(phi))


def eq04(Z1, Z2, tau, alpha, delta, mu, J):
    """The dimensionless transverse system (eq04 (3.2))."""
    D = J + mu * (1 - mu) * sp.sin(tau) ** 2
    w = Z2 - alpha * mu * sp.cos(tau)
    return (w * (delta * w + mu * sp.cos(tau) * D) / D**2, -delta * w * Z1 / D)


def eq0044(Z1, Z2, tau, alpha, delta, mu, J, *, as_printed=True):
    """omega~ and v1~ of eq0044 (3.3). As printed, v1~ has (Z2 - alpha cos tau); the
    derivation gives (Z2 - alpha mu cos tau) (see test_transverse_velocities)."""
    D = J + mu * (1 - mu) * sp.sin(tau) ** 2
    w = (Z2 - alpha * mu * sp.cos(tau)) / D
    a = alpha if as_printed else alpha * mu
    v = Z1 + mu * sp.sin(tau) * (Z2 - a * sp.cos(tau)) / D
    return w, v


def eqN(alpha, delta, mu, J):
    """The physical region (eqN (3.4)): this expression must be positive."""
    return (1 - mu) * (J - delta**2) - mu * (alpha - delta) ** 2
