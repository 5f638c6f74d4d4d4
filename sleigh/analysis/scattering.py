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
from sleigh.tangent.sampled import sample_flow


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
                   rtol=RTOL, atol: float = 1e-14, method: str = "DOP853",
                   steps_per_period=None, progress=None) -> ScatteringResult:
    """``Z1^+`` for each ``Z1^-`` in ``z1_minus`` (any shape, vectorised), starting from
    ``(Z1^-, eps)`` at ``tau0``. ``atol`` is small by default because ``Z2`` starts at ``eps``.

    ``method``: ``"DOP853"`` (the default, or another adaptive one, with ``rtol``/``atol``)
    advances the orbits one period at a time; ``"rk8"`` (fixed steps, compiled where
    possible) advances them in chunks of periods and applies the stopping rule to the period
    samples. The adaptive default stays because the rates of this map grow like ``|Z1^-|``:
    at ``Z1^- = -200`` the default fixed step is outside RK8's stability region, so fixed
    steps need ``steps_per_period`` of order ``|Z1^-|`` there."""

    if system.batch_shape:
        raise SleighError("scattering_map works on one parameter set")
    T = period_of(system, period)      # first: a law with no period map is refused as such
    check_invariant_line(system)
    if not (np.isfinite(eps) and eps > 0):
        raise SleighError(f"eps: expected a positive number, got {eps}")
    max_periods = whole_number(max_periods, "max_periods")
    z1m = np.asarray(z1_minus, dtype=float)
    if not np.all(np.isfinite(z1m)):
        raise SleighError("Z1^-: expected finite numbers")
    flat = z1m.ravel()
    m = flat.size
    y0 = np.stack([flat, np.full(m, float(eps))], axis=-1)
    if method == "rk8":
        return _scattering_fixed(system, flat, z1m.shape, y0, eps, tau0, T, max_periods,
                                 z1_tol, steps_per_period, progress)
    st = flow.Stack(system, y0, t0=tau0, rtol=rtol, atol=atol, method=method)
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


def _scattering_fixed(system, flat, shape, y0, eps, tau0, T, max_periods, z1_tol,
                      steps_per_period, progress):
    """The stopping rule of :func:`scattering_map` on fixed-step period samples, advanced in
    chunks of periods (the rows still flying) until all have landed or ``max_periods``."""
    m = flat.size
    y = y0.copy()
    prev = y0.copy()
    z2max = y0[:, 1].copy()
    done = np.zeros(m, dtype=bool)
    failed = np.zeros(m, dtype=bool)
    used = np.zeros(m, dtype=int)
    active = np.ones(m, dtype=bool)
    j = 0
    chunk = 25
    while j < max_periods and active.any():
        k = min(chunk, max_periods - j)
        a = np.flatnonzero(active)
        smp = sample_flow(system, y[a], periods=k, T=T, t0=tau0 + j * T,
                          steps_per_period=steps_per_period)
        for s in range(1, k + 1):
            live = active[a]
            if not live.any():
                break
            z = smp.y[s]
            bad = live & ~np.all(np.isfinite(z), axis=1)
            failed[a[bad]] = True
            active[a[bad]] = False
            live &= ~bad
            ia = a[live]
            z1, z2 = z[live, 0], z[live, 1]
            z2max[ia] = np.maximum(z2max[ia], z2)
            used[ia] = j + s
            land = (z2 <= eps) & (z2 < prev[ia, 1]) & (z1 > 0) & (
                np.abs(z1 - prev[ia, 0]) <= z1_tol * (1 + np.abs(z1)))
            done[ia[land]] = True
            active[ia[land]] = False
            prev[ia] = z[live]
            y[ia] = z[live]
        j += k
        chunk = min(2 * chunk, 400)
        if progress is not None:
            progress(min(j, max_periods), max_periods)
    if progress is not None:
        progress(max_periods, max_periods)
    z1p = np.where(failed, np.nan, y[:, 0])
    return ScatteringResult(z1_minus=flat.reshape(shape), z1_plus=z1p.reshape(shape),
                            delta=(z1p + flat).reshape(shape), converged=done.reshape(shape),
                            periods=used.reshape(shape), z2_max=z2max.reshape(shape),
                            eps=float(eps), tau0=float(tau0))
