"""The plots of the analyses and of the CLI's ``--plot`` option: stroboscopic orbits, growth,
diffusion, scattering, a simulated trajectory, a Lyapunov spectrum. Each takes the result
object of the analysis; those given a ``path`` save the figure there and close it."""

from __future__ import annotations

import numpy as np

from sleigh.core.system import greek_name
from sleigh.plotting.base import pyplot, save_figure, set_title


def plot_orbits(path, system, orbits, out) -> None:
    """The stroboscopic map's orbits (and converged periodic points) into ``path``, coloured
    by class (``--classify``) or fate, with a legend; the starting points are circles."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 5))
    pts = orbits.points.reshape(orbits.points.shape[0], -1, orbits.points.shape[-1])
    size = 1.0 if pts.shape[1] > 4 else 3.0
    info = out.get("orbits", [])
    labels = [d.get("class", d.get("fate", "")) for d in info] or [""] * pts.shape[1]
    colours = {}
    # a one-component state: the map's graph, y_k+1 against y_k (a periodic point lies on
    # the diagonal); else the first two components
    one = pts.shape[-1] == 1

    def xy(p):
        p = np.asarray(p, dtype=float)
        if not one:
            return p[..., 0], p[..., 1]
        if p.ndim >= 2:  # an orbit: consecutive iterates
            return p[:-1, 0], p[1:, 0]
        return p[0], p[0]  # a point: on the diagonal

    for i in range(pts.shape[1]):
        label = labels[i] if i < len(labels) else ""
        first = label not in colours
        line, = ax.plot(*xy(pts[:, i]), ".", ms=size,
                        color=colours.get(label), label=label if first and label else None)
        colours.setdefault(label, line.get_color())
        if i < len(info):
            ax.plot(*xy(info[i]["start"]), "o", ms=4, mfc="none", color=colours[label])
    if info:
        ax.plot([], [], "ko", ms=4, mfc="none", label="start")
    for j, d in enumerate(out.get("periodic_points", [])):
        if d["converged"]:
            ax.plot(*xy(d["point"]), "r*", ms=8, label="periodic point" if j == 0 else None)
    if one:
        ax.axline((0, 0), slope=1, color="0.6", lw=0.5)
        ax.set_xlabel(f"{system.state[0]} (period k)")
        ax.set_ylabel(f"{system.state[0]} (period k + 1)")
    else:
        ax.set_xlabel(system.state[0])
        ax.set_ylabel(system.state[1])
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, markerscale=3)
    set_title(fig, f"stroboscopic map, {system}", ax=ax, fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def plot_growth(path, system, res) -> None:
    """A growth run and its power-law fit (linear and log-log axes) into ``path``."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    j = system.state.index(res.component)
    axes[0].plot(res.tau, res.y[:, j], ".", ms=2)
    axes[0].set_xlabel(system.time)
    axes[0].set_ylabel(res.component)
    ok = res.tau > 0
    axes[1].loglog(res.tau[ok], np.abs(res.y[ok, j]), ".", ms=2, label="period samples")
    if np.isfinite(res.exponent):
        t = res.tau[res.tau >= res.fit_from]
        lo, hi = res.interval
        axes[1].loglog(t, res.prefactor * t ** res.exponent, "r-",
                       label=f"fit k = {res.exponent:.4g} [{lo:.4g}, {hi:.4g}]"
                       + ("" if res.converged else ", not converged"))
    axes[1].set_xlabel(system.time)
    axes[1].set_ylabel(f"|{res.component}|")
    axes[1].legend(fontsize=7)
    set_title(fig, f"growth: {system}", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def plot_diffusion(result, path=None, *, title: str = ""):
    """A :class:`sleigh.analysis.diffusion.DiffusionResult`: segments' end points from a common
    origin, and the empirical against the fitted Rayleigh and uniform distribution functions."""
    from scipy import stats

    plt = pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(12, 4))
    axes[0].plot(result.dX, result.dY, ".", ms=3)
    axes[0].plot(0, 0, "k+")
    axes[0].set_aspect("equal", adjustable="datalim")
    axes[0].set_xlabel("dX")
    axes[0].set_ylabel("dY")
    axes[0].set_title(f"{result.segments} displacements over t = {result.segment_time:.4g}",
                      fontsize=8)
    r = np.sort(result.r)
    ecdf = np.arange(1, r.size + 1) / r.size
    axes[1].step(r, ecdf, where="post", label="segments")
    rr = np.linspace(0, r[-1] * 1.05, 200)
    axes[1].plot(rr, stats.rayleigh.cdf(rr, scale=result.rayleigh_scale),
                 label=f"Rayleigh, sigma = {result.rayleigh_scale:.3g}")
    axes[1].set_xlabel("distance r")
    axes[1].set_title(f"KS p = {result.rayleigh_p:.3g} (fitted: {result.rayleigh_p_fitted:.3g})",
                      fontsize=8)
    th = np.sort(result.theta)
    axes[2].step(th, np.arange(1, th.size + 1) / th.size, where="post", label="segments")
    axes[2].plot([0, 2 * np.pi], [0, 1], label="uniform")
    axes[2].set_xlabel("azimuth")
    axes[2].set_title(f"KS p = {result.uniform_p:.3g}", fontsize=8)
    for ax in axes[1:]:
        ax.legend(fontsize=7)
    set_title(fig, title or f"D = {result.D:.4g} ± {result.D_stderr:.2g}", fontsize=9)
    fig.tight_layout()
    return fig


def plot_scattering(path, system, res) -> None:
    """The scattering map and its deviation from the symmetry line into ``path``."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    ok = res.converged
    z = res.z1_minus
    axes[0].plot(z[ok], res.z1_plus[ok], ".-", ms=3, lw=0.6)
    axes[0].plot(z, -z, "k:", lw=0.7, label="$Z_1^+ = -Z_1^-$")
    axes[0].set_xlabel("$Z_1^-$")
    axes[0].set_ylabel("$Z_1^+$")
    axes[0].legend(fontsize=7)
    axes[1].plot(z[ok], res.delta[ok], ".-", ms=3, lw=0.6)
    axes[1].axhline(0, color="k", lw=0.5)
    axes[1].set_xlabel("$Z_1^-$")
    axes[1].set_ylabel(r"$\Delta Z$")
    set_title(fig, f"scattering map, ε = {res.eps:g}, {greek_name(system.time)}0 = {res.tau0:g}: {system}",
              fontsize=9)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def plot_simulation(path, system, y, q, result, t=None) -> None:
    """A simulated trajectory and its contact point's path into ``path``: the state's
    phase portrait (its first two components), or for a one-component state (one momentum:
    two knife edges) the state against the time ``t`` (the sample index where not given)."""
    plt = pyplot()
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4.5))
    if system.dimension > 1:
        a.plot(y[:, 0], y[:, 1], lw=0.5)
        a.plot(y[:1, 0], y[:1, 1], "o", ms=4)
        a.set_xlabel(system.state[0])
        a.set_ylabel(system.state[1])
    else:
        time = np.arange(len(y)) if t is None else np.asarray(t)
        a.plot(time, y[:, 0], lw=0.5)
        a.plot(time[:1], y[:1, 0], "o", ms=4)
        a.set_xlabel(system.time if t is not None else "sample")
        a.set_ylabel(system.state[0])
    a.set_title("reduced system")
    names = system.configuration_names
    b.plot(q[:, 1], q[:, 2], lw=0.5)
    b.set_aspect("equal", adjustable="datalim")
    b.set_xlabel(names[1])
    b.set_ylabel(names[2])
    b.set_title("contact point")
    set_title(fig, f"{system}; {result['periods']} periods, {result['status']}", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def plot_lyapunov(path, system, r) -> None:
    """The block estimates of a Lyapunov spectrum and its error bars into ``path``."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 4))
    K = r.blocks.shape[-2]
    x = np.arange(1, K + 1)
    for i in range(r.exponents.shape[-1]):
        line, = ax.plot(x, r.blocks[:, i], "o", ms=3, label=f"lambda{i + 1}")
        ax.axhline(r.exponents[i], color=line.get_color(), lw=0.8)
        ax.axhspan(r.exponents[i] - r.stderr[i], r.exponents[i] + r.stderr[i],
                   color=line.get_color(), alpha=0.15)
    if not np.all(r.converged):
        ax.text(0.02, 0.02, "not converged: the block estimates drift", fontsize=8,
                color="red", transform=ax.transAxes)
    ax.set_xlabel(f"block ({r.periods // K} periods each)")
    ax.set_ylabel("exponent")
    ax.legend(fontsize=8)
    set_title(fig, f"Lyapunov spectrum, {system}", ax=ax, fontsize=9)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)
