"""The scattering map ``Pi_{eps, tau0}: Z1^- -> Z1^+`` of the transverse law with alpha = 0
(paper section 3.2; figures fig16 and Scatt in :mod:`sleigh.plotting.figures`).

For alpha = 0 the line ``Sigma_s = {Z2 = 0}`` is invariant and filled with fixed points,
unstable for ``Z1 < 0`` and asymptotically stable for ``Z1 > 0``. A trajectory started at
``tau0`` from ``(Z1^-, eps)`` with ``Z1^- < 0`` and small ``eps > 0`` leaves the line, makes an
excursion in the upper half-plane and lands back on it at some ``Z1^+ > 0``. The map
returns ``Z1^+`` and the deviation ``Delta Z = Z1^+ + Z1^-`` from the symmetry
``Z1^+ = -Z1^-`` eq2413 (3.15), which it approaches for large ``|Z1^-|``.

Stopping rule, checked once per period (at ``tau0 + jT``): the orbit has landed when
``Z2 <= eps``, ``Z2`` decreased over the last period, ``Z1 > 0`` and ``|Z1(j) - Z1(j-1)| <=
z1_tol (1 + |Z1|)``. Below ``eps`` the remaining change of ``Z1`` is of order ``eps``
(``dZ1/dtau = O(Z2)`` and ``Z2`` decays exponentially for ``Z1 > 0``), the same order as
the map's own dependence on ``eps``. Orbits that have not landed after ``max_periods``
periods are reported with ``converged = False`` (e.g. ``Z1^-`` very close to 0, whose
departure from the line takes a time ~ 1 / |Z1^-|).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sleigh.core.errors import SleighError
from sleigh.integrate import flow
from sleigh.integrate.base import RTOL, period_of, whole_number


@dataclass
class ScatteringResult:
    """``z1_minus``, ``z1_plus``, ``delta`` (= z1_plus + z1_minus), ``converged``,
    ``periods`` (periods integrated), ``z2_max`` (height of the excursion), for each
    ``Z1^-``; ``eps`` and ``tau0``."""

    z1_minus: np.ndarray
    z1_plus: np.ndarray
    delta: np.ndarray
    converged: np.ndarray
    periods: np.ndarray
    z2_max: np.ndarray
    eps: float
    tau0: float

    def columns(self) -> dict:
        return {"z1_minus": self.z1_minus, "z1_plus": self.z1_plus, "delta": self.delta,
                "converged": self.converged.astype(float), "periods": self.periods,
                "z2_max": self.z2_max}


def check_invariant_line(system) -> None:
    """Refuse a system for which ``Z2 = 0`` is not invariant (alpha != 0)."""
    if system.dimension != 2:
        raise SleighError("the scattering map is defined for a two-dimensional reduced state")
    tau = np.linspace(0, 2 * np.pi, 7)[:, None]
    z1 = np.array([-2.0, -0.3, 0.4, 1.5])[None, :]
    y = np.stack(np.broadcast_arrays(z1, 0.0 * z1), axis=-1)
    rhs = np.asarray(system.rhs(tau[..., None], y[None] if system.batch_shape else y))
    if not np.all(np.abs(rhs[..., 1]) <= 1e-12):
        values = ", ".join(f"{n}={v}" for n, v in system.values.items())
        raise SleighError(f"the scattering map needs the line Z2 = 0 to be invariant "
                          f"(alpha = 0 for the transverse law); it is not at {values}")


def scattering_map(system, z1_minus, *, eps: float = 1e-7, tau0: float = 0.0,
                   max_periods: int = 2000, z1_tol: float = 1e-10, period=None,
                   rtol=RTOL, atol: float = 1e-14, progress=None) -> ScatteringResult:
    """``Z1^+`` for each ``Z1^-`` in ``z1_minus`` (any shape, vectorised), starting from
    ``(Z1^-, eps)`` at ``tau0``. ``atol`` is small by default because ``Z2`` starts at ``eps``."""

    if system.batch_shape:
        raise SleighError("scattering_map works on one parameter set")
    check_invariant_line(system)
    if not (np.isfinite(eps) and eps > 0):
        raise SleighError(f"eps: expected a positive number, got {eps}")
    max_periods = whole_number(max_periods, "max_periods")
    T = period_of(system, period)
    z1m = np.asarray(z1_minus, dtype=float)
    if not np.all(np.isfinite(z1m)):
        raise SleighError("Z1^-: expected finite numbers")
    flat = z1m.ravel()
    m = flat.size
    y0 = np.stack([flat, np.full(m, float(eps))], axis=-1)
    st = flow.Stack(system, y0, t0=tau0, rtol=rtol, atol=atol)
    prev = y0.copy()
    z2max = y0[:, 1].copy()
    done = np.zeros(m, dtype=bool)
    used = np.zeros(m, dtype=int)
    for j in range(1, max_periods + 1):
        st.advance(tau0 + j * T)
        a = st.active
        z1, z2 = st.y[:, 0], st.y[:, 1]
        z2max[a] = np.maximum(z2max[a], z2[a])
        used[a] = j
        land = a & (z2 <= eps) & (z2 < prev[:, 1]) & (z1 > 0) & (
            np.abs(z1 - prev[:, 0]) <= z1_tol * (1 + np.abs(z1)))
        done |= land
        st.active &= ~land
        prev[a] = st.y[a]
        if progress is not None:
            progress(j, max_periods)
        if not st.active.any():
            break
    if progress is not None:
        progress(max_periods, max_periods)
    z1p = np.where(st.failed, np.nan, st.y[:, 0])
    shape = z1m.shape
    return ScatteringResult(z1_minus=z1m, z1_plus=z1p.reshape(shape),
                            delta=(z1p + flat).reshape(shape), converged=done.reshape(shape),
                            periods=used.reshape(shape), z2_max=z2max.reshape(shape),
                            eps=float(eps), tau0=float(tau0))
