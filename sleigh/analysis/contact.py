"""Motion of the contact point R: the configuration ``(phi, X, Y)`` along a solution of the
reduced system, and the paper's pictures of it.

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

The ``fig*`` functions draw the paper's figures from their captions and return a
matplotlib figure (matplotlib is imported only there).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from . import _flow
from .errors import SleighError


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
                 samples_per_period: int = 64, period=None, rtol=_flow.RTOL, atol=_flow.ATOL,
                 progress=None) -> ContactPath:
    """Integrate the reduced state from ``y0`` (shape ``(..., n)``, batched parameters
    allowed) with the configuration from ``q0`` for ``periods`` periods.

    Whole periods are integrated exactly (they are step ends); the ``samples_per_period - 1``
    samples inside each period come from the integrator's dense output.
    """
    from .poincare import _count

    periods = _count(periods, "periods")
    spp = _count(samples_per_period, "samples_per_period")
    T = _flow.period_of(system, period)
    rows, p, shape = _flow.broadcast_states(system, y0)
    m = rows.shape[0]
    q0 = np.broadcast_to(np.asarray(q0, dtype=float), shape + (3,)).reshape(m, 3)
    st = _flow.Stack(system, rows, t0=t0, p=p, q=q0, rtol=rtol, atol=atol)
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
                         rtol=_flow.RTOL, atol=_flow.ATOL) -> ContactPath:
    """The same path through the complex form eq15 (3.6) of the transverse law:
    ``(Z1, Z2)`` from the generated right-hand side, ``phi`` from eq15's first equation and
    ``z`` from ``dz/dtau = (Z1 + i mu cos tau) e^{i phi}``; then
    ``X + iY = z - i mu sin(tau) e^{i phi}``. One trajectory."""
    from .poincare import _count

    par = _transverse_params(system)
    periods, spp = _count(periods, "periods"), _count(samples_per_period, "samples_per_period")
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
    sol = solve_ivp(f, (t0, tau[-1]), [y0[0], y0[1], phi0, z0.real, z0.imag], method="DOP853",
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


# ------------------------------------------------------------------------ figures
FIG20 = {"alpha": 0.0, "delta": 0.0, "J": 1 / 16, "mu": 1 / 4}
FIG07 = {"alpha": 1 / 3, "delta": 0.0, "J": 1 / 16, "mu": 1 / 4}
FIG50 = {"alpha": 0.5, "delta": 0.3, "mu": 0.25, "J": 0.25}
FIG22 = {"alpha": 0.5, "delta": 0.3, "mu": 0.64, "J": 0.25}
FIG55 = {"alpha": 0.95, "delta": 0.3, "mu": 0.1, "J": 0.25}

#: fig20's four cases: label, Omega_0, the paper's panel and what the path does
FIG20_CASES = (
    ("a", np.sqrt(2) / 2, "irrational: lobes rotating by an incommensurate angle"),
    ("b", 2.0, "even integer: periodic, bounded"),
    ("c", 3 / 2, "rational p/q = 3/2: closed after 2*pi*q = 4*pi"),
    ("d", 1.0, "odd integer: unbounded, a fixed drift per period"),
)
#: fig07 / fig25: Omega_0 not an integer (|z| = O(tau)) and an integer (|z| ~ tau^2)
FIG07_CASES = (
    ("a", 0.5, "Omega_0 = 1/2 not an integer: |z| = O(tau)"),
    ("b", 1.0, "Omega_0 = 1 an integer: |z| ~ tau^2 / 2 |B_m|"),
)


def _merge(base, params):
    out = dict(base)
    if params:
        unknown = sorted(set(params) - set(base))
        if unknown:
            raise SleighError(f"unknown parameter(s) {', '.join(unknown)}; the figure's are "
                              f"{', '.join(base)}")
        out.update(params)
    return out


def _fmt(params) -> str:
    return ", ".join(f"{k} = {v:.4g}" for k, v in params.items())


def _load(params):
    from .system import load

    return load("transverse", **params)


def _new_figure(ncols, nrows=1, size=4.0):
    from .cliutil import pyplot

    plt = pyplot()
    fig, axes = plt.subplots(nrows, ncols, figsize=(size * ncols, size * nrows), squeeze=False)
    return fig, axes.ravel()


def fig20(*, periods: int = 24, samples_per_period: int = 96, params=None, progress=None):
    """Contact-point paths for alpha = delta = 0, J = 1/16, mu = 1/4, Z1 = 0, phi = X = Y = 0
    and Z2 = C0 chosen so that Omega_0 is irrational, an even integer, a rational p/q and an
    odd integer (:data:`FIG20_CASES`). ``params`` overrides caption parameters."""
    p = _merge(FIG20, params)
    C0 = np.array([c0_for_rotation(w, p["mu"], p["J"]) for _, w, _ in FIG20_CASES])
    s = _load(p)
    path = contact_path(s, np.stack([np.zeros_like(C0), C0], -1), periods=periods,
                        samples_per_period=samples_per_period, progress=progress)
    fig, axes = _new_figure(4)
    for j, (label, w, text) in enumerate(FIG20_CASES):
        ax = axes[j]
        ax.plot(path.X[:, j], path.Y[:, j], lw=0.7)
        ax.plot(path.X[path.period_index, j], path.Y[path.period_index, j], ".", ms=2)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(f"{label}) $\\Omega_0$ = {w:.4g}, $C_0$ = {C0[j]:.4g}\n{text}", fontsize=8)
        ax.set_xlabel("X")
        ax.set_ylabel("Y")
    fig.suptitle(f"fig20: {_fmt(p)}, Z1(0) = 0", fontsize=9)
    fig.tight_layout()
    return fig


def _fig07_paths(periods, samples_per_period, params, progress=None):
    p = _merge(FIG07, params)
    C0 = np.array([c0_for_rotation(w, p["mu"], p["J"]) for _, w, _ in FIG07_CASES])
    s = _load(p)
    return p, C0, contact_path(s, np.stack([np.zeros_like(C0), C0], -1), periods=periods,
                               samples_per_period=samples_per_period, progress=progress)


def fig07(*, periods: int = 12, samples_per_period: int = 96, params=None, progress=None):
    """Contact-point paths for alpha = 1/3, delta = 0, J = 1/16, mu = 1/4, Z1 = 0: Z1 grows
    linearly (<g> != 0); the path leaves the origin like tau (Omega_0 not an integer) or
    like tau^2 (Omega_0 an integer)."""
    p, C0, path = _fig07_paths(periods, samples_per_period, params, progress)
    fig, axes = _new_figure(len(FIG07_CASES))
    for j, (label, _w, text) in enumerate(FIG07_CASES):
        ax = axes[j]
        ax.plot(path.X[:, j], path.Y[:, j], lw=0.7)
        ax.plot(0, 0, "k+")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(f"{label}) $C_0$ = {C0[j]:.4g}\n{text}", fontsize=8)
        ax.set_xlabel("X")
        ax.set_ylabel("Y")
    fig.suptitle(f"fig07: {_fmt(p)}, Z1(0) = 0", fontsize=9)
    fig.tight_layout()
    return fig


def fig25(*, periods: int = 40, samples_per_period: int = 32, params=None, progress=None):
    """``sqrt(X^2 + Y^2)`` against tau for the cases of :func:`fig07` (log-log axes, with
    the slopes 1 and 2 for reference)."""
    p, C0, path = _fig07_paths(periods, samples_per_period, params, progress)
    fig, axes = _new_figure(2)
    tau = path.tau[1:]
    for j, (label, w, _text) in enumerate(FIG07_CASES):
        r = path.distance[1:, j]
        axes[0].plot(tau, r, lw=0.8, label=f"{label}) $\\Omega_0$ = {w:g}")
        axes[1].loglog(tau, r, lw=0.8, label=f"{label}) $\\Omega_0$ = {w:g}")
    ref = tau[tau > 2 * np.pi]
    last = path.distance[-path.period_index[1]:]
    r_end = last.max(axis=0)
    for k, rr in ((1, r_end[0]), (2, r_end[1])):
        axes[1].loglog(ref, rr * (ref / tau[-1]) ** k, "k:", lw=0.7)
        axes[1].text(ref[len(ref) // 3], rr * (ref[len(ref) // 3] / tau[-1]) ** k,
                     f"$\\tau^{k}$", fontsize=8)
    for ax in axes:
        ax.set_xlabel(r"$\tau$")
        ax.set_ylabel(r"$\sqrt{X^2+Y^2}$")
        ax.legend(fontsize=7)
    fig.suptitle(f"fig25: {_fmt(p)}, Z1(0) = 0", fontsize=9)
    fig.tight_layout()
    return fig


def _orbit_and_path(params, y0s, labels, periods, name, samples_per_period=48,
                    progress=None):
    s = _load(params)
    title = f"{name}: {_fmt(params)}"
    path = contact_path(s, np.asarray(y0s, dtype=float), periods=periods,
                        samples_per_period=samples_per_period, progress=progress)
    fig, axes = _new_figure(2)
    for j, label in enumerate(labels):
        axes[0].plot(path.y[:, j, 0], path.y[:, j, 1], lw=0.3, label=label)
        axes[1].plot(path.X[:, j], path.Y[:, j], lw=0.5, label=label)
    axes[0].set_xlabel("$Z_1$")
    axes[0].set_ylabel("$Z_2$")
    axes[1].set_xlabel("X")
    axes[1].set_ylabel("Y")
    axes[1].set_aspect("equal", adjustable="datalim")
    for ax in axes:
        ax.legend(fontsize=7)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return fig, path


def fig50(*, periods: int = 150, params=None, progress=None):
    """Trajectories in (Z1, Z2) and contact-point paths for alpha = 0.5, delta = 0.3,
    mu = 0.25, J = 0.25 from (0, 0.4) (chaotic) and (0, 0.2) (quasi-periodic)."""
    fig, _ = _orbit_and_path(_merge(FIG50, params), [[0, 0.4], [0, 0.2]],
                             ["(0, 0.4) chaotic", "(0, 0.2) quasi-periodic"], periods, "fig50",
                             progress=progress)
    return fig


def fig22(*, periods: int = 300, params=None, progress=None):
    """Trajectory on the strange attractor (alpha = 0.5, delta = 0.3, mu = 0.64, J = 0.25,
    y0 = (0, 0.3)) in (Z1, Z2) and the contact point's diffusive path."""
    fig, _ = _orbit_and_path(_merge(FIG22, params), [[0, 0.3]],
                             ["(0, 0.3) strange attractor"], periods, "fig22",
                             progress=progress)
    return fig


def fig55(*, periods: int = 400, params=None, progress=None):
    """Motion of the contact point for alpha = 0.95, delta = 0.3, mu = 0.1, J = 0.25 from
    (0, 1): the iterates of the map creep towards its stable fixed point (found by Newton's
    method; multipliers about 0.994 and 0.007, so the approach is slow) and the sleigh's
    velocities become periodic: the path straightens into a steady drift with periodic
    wiggles (right: the last five periods)."""
    from .poincare import find_periodic_point

    p = _merge(FIG55, params)
    s = _load(p)
    path = contact_path(s, [0.0, 1.0], periods=periods, samples_per_period=32,
                        progress=progress)
    fp = find_periodic_point(s, [0.77, 0.038])
    fig, axes = _new_figure(3)
    it = path.y[path.period_index]
    axes[0].scatter(it[:, 0], it[:, 1], c=path.tau[path.period_index], s=3, cmap="viridis")
    if fp.converged:
        axes[0].plot(*fp.point, "r*", ms=9, label=f"stable fixed point, |multipliers| "
                     f"{abs(fp.multipliers[0]):.4f}, {abs(fp.multipliers[1]):.4f}")
        axes[0].legend(fontsize=7)
    axes[0].set_xlabel("$Z_1$")
    axes[0].set_ylabel("$Z_2$")
    axes[0].set_title("map iterates (colour: time)", fontsize=8)
    axes[1].plot(path.X, path.Y, lw=0.6)
    axes[1].plot(0, 0, "k+")
    axes[1].set_aspect("equal", adjustable="datalim")
    axes[1].set_title(f"contact point, {periods} periods", fontsize=8)
    tail = slice(-5 * path.period_index[1] - 1, None)
    axes[2].plot(path.X[tail], path.Y[tail], lw=0.8)
    axes[2].set_aspect("equal", adjustable="datalim")
    axes[2].set_title("contact point, last 5 periods", fontsize=8)
    for ax in axes[1:]:
        ax.set_xlabel("X")
        ax.set_ylabel("Y")
    fig.suptitle(f"fig55: {_fmt(p)}, y0 = (0, 1)", fontsize=9)
    fig.tight_layout()
    return fig
