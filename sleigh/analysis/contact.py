"""Motion of the contact point R: the configuration ``(phi, X, Y)`` along a solution of the
reduced system.

:func:`contact_path` integrates the reduced system together with the generated
configuration equations (eq0044 (3.3) for the transverse law: ``dphi/dtau = omega``,
``dX/dtau = v1 cos phi``, ``dY/dtau = v1 sin phi``), for any law with configuration
equations. :func:`contact_path_complex` is an independent cross-check for the transverse
law through the complex form eq15 (3.6): ``dz/dtau = (Z1 + i mu cos tau) e^{i phi}`` with
``z = X + iY + i mu sin(tau) e^{i phi}``.

For the balanced sleigh (delta = 0) the mean rotation rate is
``Omega_0 = C0 / (J sqrt(1 + B^2))``, ``B^2 = mu (1 - mu) / J`` with ``Z2 = C0``
(:func:`mean_rotation_rate`); it decides whether the path is bounded, periodic or drifting
(fig20), and how fast it leaves the origin when alpha != 0 (fig07, fig25).

The paper's pictures of it (fig20, fig07, fig25, fig50, fig22, fig55) are drawn by
:mod:`sleigh.plotting.figures`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sleigh.core.errors import SleighError
from sleigh.integrate import flow
from sleigh.integrate.adaptive import solve_raw
from sleigh.integrate.base import ATOL, RTOL, period_of, whole_number
from sleigh.tangent.sampled import sample_flow


@dataclass
class ContactPath:
    """A sampled solution: ``tau`` (K,), ``y`` (K, *shape, n) reduced state, ``q``
    (K, *shape, 3) configuration ``(phi, X, Y)``; ``period_index`` marks the samples at
    whole periods ``t0 + jT``."""

    tau: np.ndarray
    y: np.ndarray
    q: np.ndarray
    period_index: np.ndarray
    state: tuple
    configuration: tuple

    @property
    def phi(self) -> np.ndarray:
        return self.q[..., 0]

    @property
    def X(self) -> np.ndarray:
        return self.q[..., 1]

    @property
    def Y(self) -> np.ndarray:
        return self.q[..., 2]

    @property
    def distance(self) -> np.ndarray:
        """``sqrt(X^2 + Y^2)`` (fig25)."""
        return np.hypot(self.q[..., 1], self.q[..., 2])

    def columns(self) -> dict:
        """Flat columns for ``--out`` (single trajectories)."""
        y = self.y.reshape(len(self.tau), -1, self.y.shape[-1])
        q = self.q.reshape(len(self.tau), -1, self.q.shape[-1])
        if y.shape[1] != 1:
            return {"tau": self.tau, "y": self.y, "q": self.q}
        out = {"tau": self.tau}
        out.update({name: y[:, 0, j] for j, name in enumerate(self.state)})
        out.update({name: q[:, 0, j] for j, name in enumerate(self.configuration)})
        return out


def contact_path(system, y0, *, periods: int = 10, t0: float = 0.0, q0=(0.0, 0.0, 0.0),
                 samples_per_period: int = 64, period=None, rtol=RTOL, atol=ATOL,
                 method: str = "rk8", steps_per_period=None, progress=None) -> ContactPath:
    """Integrate the reduced state from ``y0`` (shape ``(..., n)``, batched parameters
    allowed) with the configuration from ``q0`` for ``periods`` periods.

    ``method="rk8"`` (the default): fixed RK8 steps (compiled where possible), rounded up to
    a multiple of ``samples_per_period`` so that every sample is a step end. An adaptive
    method (``"DOP853"``, ...): whole periods are step ends and the
    ``samples_per_period - 1`` samples inside each period come from the dense output.
    """

    periods = whole_number(periods, "periods")
    spp = whole_number(samples_per_period, "samples_per_period")
    T = period_of(system, period, map_based=False)   # a path, not a map: a time unit
    rows, p, shape = flow.broadcast_states(system, y0)
    m = rows.shape[0]
    q0 = np.broadcast_to(np.asarray(q0, dtype=float), shape + (3,)).reshape(m, 3)
    n = rows.shape[1]
    if method == "rk8":
        smp = sample_flow(system, rows, periods=periods, T=T, p=p, t0=t0, q0=q0,
                          samples_per_period=spp, steps_per_period=steps_per_period,
                          progress=progress)
        if smp.failed.any():
            raise SleighError(f"integration failed for {int(smp.failed.sum())} "
                              f"trajectory(ies): {next(iter(smp.messages.values()))}")
        K = periods * spp + 1
        return ContactPath(tau=smp.tau, y=smp.y.reshape((K,) + shape + (n,)),
                           q=smp.q.reshape((K,) + shape + (3,)),
                           period_index=np.arange(0, K, spp), state=system.state,
                           configuration=system.configuration_names)
    st = flow.Stack(system, rows, t0=t0, p=p, q=q0, rtol=rtol, atol=atol, method=method)
    K = periods * spp + 1
    Y = np.full((K, m, rows.shape[1]), np.nan)
    Q = np.full((K, m, 3), np.nan)
    tau = t0 + T * np.arange(K) / spp
    Y[0], Q[0] = st.y, st.q
    for j in range(periods):
        inner = tau[j * spp + 1:(j + 1) * spp]
        samples = st.advance(t0 + (j + 1) * T, t_eval=inner if len(inner) else None)
        if samples is not None:
            Y[j * spp + 1:(j + 1) * spp] = samples[1]
            Q[j * spp + 1:(j + 1) * spp] = samples[2]
        Y[(j + 1) * spp, st.active] = st.y[st.active]
        Q[(j + 1) * spp, st.active] = st.q[st.active]
        if progress is not None:
            progress(j + 1, periods)
    if st.failed.any():
        raise SleighError(f"integration failed for {int(st.failed.sum())} trajectory(ies): "
                          f"{next(iter(st.messages.values()))}")
    n = rows.shape[1]
    return ContactPath(tau=tau, y=Y.reshape((K,) + shape + (n,)),
                       q=Q.reshape((K,) + shape + (3,)), period_index=np.arange(0, K, spp),
                       state=system.state, configuration=system.configuration_names)


def _transverse_params(system) -> dict:
    need = ("alpha", "delta", "mu", "J")
    if system.form != "dimensionless" or any(n not in system.parameters for n in need):
        raise SleighError(f"{system.law} ({system.form}): the complex form eq15 (3.6) is "
                          "stated for the dimensionless transverse law (alpha, delta, mu, J)")
    if system.batch_shape:
        raise SleighError("the complex form cross-check takes one parameter set")
    return {n: float(system.values[n]) for n in need}


def contact_path_complex(system, y0, *, periods: int = 10, t0: float = 0.0, phi0: float = 0.0,
                         X0: float = 0.0, Y0: float = 0.0, samples_per_period: int = 64,
                         rtol=RTOL, atol=ATOL) -> ContactPath:
    """The same path through the complex form eq15 (3.6) of the transverse law:
    ``(Z1, Z2)`` from the generated right-hand side, ``phi`` from eq15's first equation and
    ``z`` from ``dz/dtau = (Z1 + i mu cos tau) e^{i phi}``; then
    ``X + iY = z - i mu sin(tau) e^{i phi}``. One trajectory."""

    par = _transverse_params(system)
    periods, spp = whole_number(periods, "periods"), whole_number(samples_per_period, "samples_per_period")
    a, mu, J = par["alpha"], par["mu"], par["J"]
    y0 = np.asarray(y0, dtype=float).reshape(-1)
    if y0.shape != (2,):
        raise SleighError("contact_path_complex takes one initial state (Z1, Z2)")
    T = 2 * np.pi

    def f(t, s):
        y = s[:2]
        dy = system.rhs(t, y)
        d = J + mu * (1 - mu) * np.sin(t) ** 2
        dphi = (y[1] - a * mu * np.cos(t)) / d
        dz = (y[0] + 1j * mu * np.cos(t)) * np.exp(1j * s[2])
        return np.array([dy[0], dy[1], dphi, dz.real, dz.imag])

    z0 = X0 + 1j * Y0 + 1j * mu * np.sin(t0) * np.exp(1j * phi0)
    K = periods * spp + 1
    tau = t0 + T * np.arange(K) / spp
    sol = solve_raw(f, (t0, tau[-1]), [y0[0], y0[1], phi0, z0.real, z0.imag], method="DOP853",
                    rtol=rtol, atol=atol, t_eval=tau)
    if sol.status != 0:
        raise SleighError(f"integration failed: {sol.message}")
    Z1, Z2, phi, zr, zi = sol.y
    w = zr + 1j * zi - 1j * mu * np.sin(tau) * np.exp(1j * phi)
    q = np.stack([phi, w.real, w.imag], axis=-1)
    return ContactPath(tau=tau, y=np.stack([Z1, Z2], axis=-1), q=q,
                       period_index=np.arange(0, K, spp), state=system.state,
                       configuration=system.configuration_names)


def mean_rotation_rate(C0, mu, J):
    """``Omega_0 = C0 / (J sqrt(1 + B^2))``, ``B^2 = mu (1 - mu) / J``: the mean of
    ``dphi/dtau`` over a period for delta = 0 and Z2 = C0 (section 3.1)."""
    C0, mu, J = (np.asarray(v, dtype=float) for v in (C0, mu, J))
    r = C0 / (J * np.sqrt(1 + mu * (1 - mu) / J))
    return float(r) if r.ndim == 0 else r


def c0_for_rotation(Omega0, mu, J):
    """The level ``Z2 = C0`` at which the mean rotation rate is ``Omega0`` (delta = 0)."""
    Omega0, mu, J = (np.asarray(v, dtype=float) for v in (Omega0, mu, J))
    c = Omega0 * J * np.sqrt(1 + mu * (1 - mu) / J)
    return float(c) if c.ndim == 0 else c
