"""The paper's printed equations, typed in as the test oracle (never used by derive).

Labels follow docs/architecture.md: eq001 (1.4), eq02 (1.6), eq03 (1.7), eq004 (1.8), eq04 (3.2).
"""

from __future__ import annotations

import sympy as sp

t = sp.Symbol("t", real=True)


def eq001(law):
    """k, I, c1, c2 and m from the point positions (eq001 (1.4))."""
    m = law.platform_mass + sum((p.mass for p in law.points), sp.Integer(0))
    k = sum((p.mass * (p.rho[0] * sp.diff(p.rho[1], t) - p.rho[1] * sp.diff(p.rho[0], t))
             for p in law.points), sp.Integer(0))
    I = law.platform_inertia + sum((p.mass * (p.rho[0] ** 2 + p.rho[1] ** 2) for p in law.points),
                                   sp.Integer(0))
    c = [law.platform_mass / m * law.platform_com[j]
         + sum((p.mass * p.rho[j] for p in law.points), sp.Integer(0)) / m for j in range(2)]
    return m, c[0], c[1], I, k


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
    """dP/dt, dM/dt, dphi/dt, dx/dt, dy/dt (eq03 (1.7)) with eq004."""
    m, c1, c2, I, k = eq001(law)
    v1, omega = eq004(law, P, M)
    dc2 = sp.diff(c2, t)
    return (m * omega * (c1 * omega + dc2), -m * v1 * (c1 * omega + dc2),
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
