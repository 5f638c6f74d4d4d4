"""The paper's figures that the runtime can redraw, by the label the paper gives them.

    from sleigh.plotting.figures import make_figure
    fig = make_figure("fig22", periods=200)     # a matplotlib Figure
    fig.savefig("fig22.png")

Parameters and initial conditions come from the captions (overridable with ``params``);
``periods`` sets the length of the contact-point runs, ``points`` the number of ``Z1^-``
values of the scattering figures.
"""

from __future__ import annotations

import numpy as np

from sleigh.analysis.contact import c0_for_rotation, contact_path
from sleigh.analysis.poincare import find_periodic_point
from sleigh.analysis.scattering import scattering_map
from sleigh.core.errors import SleighError
from sleigh.core.system import load, region_conditions
from sleigh.plotting.base import pyplot
from sleigh.tangent.sampled import sample_flow

# ------------------------------------------------------------------ contact-point figures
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
    return load("transverse", **params)


def _new_figure(ncols, nrows=1, size=4.0):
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


# ------------------------------------------------------------------ scattering figures
SCATT = {"alpha": 0.0, "delta": 0.3, "mu": 0.6, "J": 0.7}


def _grid(points: int, z1_min: float, z1_max: float) -> np.ndarray:
    return np.linspace(z1_min, z1_max, points)


def fig16(*, points: int = 200, z1_min: float = -10.0, z1_max: float = -0.1,
          eps: float = 1e-7, params=None, progress=None):
    """``Z1^+(Z1^-)`` for delta = 0.3, mu = 0.6, J = 0.7, eps = 1e-7 and a) tau0 = 0,
    b) tau0 = pi/5, with the symmetry line ``Z1^+ = -Z1^-``."""
    p = _merge(SCATT, params)
    s = load("transverse", **p)
    z = _grid(points, z1_min, z1_max)
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, tau0, label in ((axes[0], 0.0, "a) $\\tau_0$ = 0"),
                            (axes[1], np.pi / 5, "b) $\\tau_0$ = $\\pi$/5")):
        res = scattering_map(s, z, eps=eps, tau0=tau0, progress=progress)
        ok = res.converged
        ax.plot(z[ok], res.z1_plus[ok], ".-", ms=2, lw=0.6, label="$Z_1^+$")
        ax.plot(z, -z, "k:", lw=0.7, label="$Z_1^+ = -Z_1^-$")
        ax.set_xlabel("$Z_1^-$")
        ax.set_ylabel("$Z_1^+$")
        ax.set_title(label, fontsize=9)
        ax.legend(fontsize=7)
    fig.suptitle(f"fig16: {_fmt(p)}, eps = {eps:g}", fontsize=9)
    fig.tight_layout()
    return fig


def fig_scatt(*, points: int = 240, z1_min: float = -3.0, z1_max: float = -0.05,
              eps: float = 1e-7, params=None, progress=None):
    """``Delta Z(Z1^-) = Z1^+ + Z1^-`` for delta = 0.3, mu = 0.6, J = 0.7, eps = 1e-7,
    tau0 = 0 (figure Scatt): oscillations whose frequency grows as ``Z1^- -> 0``."""
    p = _merge(SCATT, params)
    s = load("transverse", **p)
    z = _grid(points, z1_min, z1_max)
    res = scattering_map(s, z, eps=eps, tau0=0.0, progress=progress)
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 3.5))
    ok = res.converged
    ax.plot(z[ok], res.delta[ok], ".-", ms=2, lw=0.6)
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xlabel("$Z_1^-$")
    ax.set_ylabel("$\\Delta Z = Z_1^+ + Z_1^-$")
    ax.set_title(f"Scatt: {_fmt(p)}, eps = {eps:g}, tau0 = 0", fontsize=9)
    fig.tight_layout()
    return fig


# ------------------------------------------------------------------ level lines and phase plane
#: fig27's caption gives no parameters: those of the section's other figures (Scatt02,
#: fig16), and k+ = k- = 1.5 (any k > 1 will do; the claims eq2312-F+ / eq2412-F- use 1.5)
FIG27 = {"alpha": 0.0, "delta": 0.3, "mu": 0.6, "J": 0.7}
FIG42 = {"delta": 0.3, "mu": 0.3, "J": 0.25}
#: fig42's three panels: label and alpha
FIG42_CASES = (("a", -0.5), ("b", 0.3), ("c", 2.0))


def _claims(system):
    """The generated claims module of a system's law and form."""
    return system.entry.module(system.form, "claims_numpy")


def outside_region(system) -> bool:
    """True where the parameters violate the derived physical region (eqN (3.4))."""
    return not bool(np.all(region_conditions(system.functions, system.p)[1]))


def _region_note(system) -> str:
    return " [OUTSIDE the physical region eqN (3.4)]" if outside_region(system) else ""


def _level_lines(ax, system, F, dF, Z1, Z2, levels, *, colour="0.55", arrows=11, **kw):
    """Level lines of ``F(tau, y, p)`` on the grid ``Z1 x Z2`` with arrows normal to them
    pointing where the flow carries them: along ``sign(dF/dtau) grad F``, the sign taken
    where it is the same at every tau of a period (no arrow where it changes)."""
    G1, G2 = np.meshgrid(Z1, Z2)
    Y = np.stack([G1, G2], -1)
    Fv = F(0.0, Y, system.p, **kw)
    ax.contour(G1, G2, Fv, levels=levels, colors=colour, linewidths=0.6)
    a1 = np.linspace(Z1[0], Z1[-1], arrows + 2)[1:-1]
    a2 = np.linspace(Z2[0], Z2[-1], arrows + 2)[1:-1]
    A1, A2 = np.meshgrid(a1, a2)
    YA = np.stack([A1, A2], -1)
    taus = np.linspace(0.0, 2 * np.pi, 33)
    d = np.stack([dF(t, YA, system.p, **kw) for t in taus])
    sign = np.where(np.all(d > 0, 0), 1.0, np.where(np.all(d < 0, 0), -1.0, 0.0))
    h1, h2 = 1e-6 * (1 + abs(A1)), 1e-6 * (1 + abs(A2))
    g1 = (F(0.0, np.stack([A1 + h1, A2], -1), system.p, **kw)
          - F(0.0, np.stack([A1 - h1, A2], -1), system.p, **kw)) / (2 * h1)
    g2 = (F(0.0, np.stack([A1, A2 + h2], -1), system.p, **kw)
          - F(0.0, np.stack([A1, A2 - h2], -1), system.p, **kw)) / (2 * h2)
    norm = np.hypot(g1, g2)
    norm[norm == 0] = 1.0
    ax.quiver(A1, A2, sign * g1 / norm, sign * g2 / norm, color=colour, width=0.003,
              scale=30, alpha=0.9)


def _trajectories(ax, system, y0s, periods, *, spp=64, colour=None, lw=0.8):
    """Trajectories of the reduced system from ``y0s`` with an arrow for their direction."""
    smp = sample_flow(system, np.asarray(y0s, float), periods=periods, T=2 * np.pi,
                      samples_per_period=spp)
    for j in range(smp.y.shape[1]):
        z = smp.y[:, j]
        z = z[np.all(np.isfinite(z), -1)]
        if len(z) < 3:
            continue
        (line,) = ax.plot(z[:, 0], z[:, 1], lw=lw, color=colour)
        k = max(1, len(z) // 3)
        ax.annotate("", xy=z[k + 1], xytext=z[k], arrowprops={"arrowstyle": "->",
                    "color": line.get_color(), "lw": 1.2})
        ax.plot(*z[0], "o", ms=2.5, color=line.get_color())
    return smp


def fig27(*, periods: int = 12, params=None, progress=None):
    """Level lines of F+ and F- of eq2312 (3.12) (k+ = k- = 1.5) on Z2 > 0 with arrows
    showing where the system ZZ1 (3.11) carries them, and a few trajectories: for Z1 > 0
    F+ decreases and F- increases (eq2412 (3.13)), the set between them shrinks towards
    Sigma_s = {Z2 = 0}; for Z1 < 0 the reverse."""
    p = _merge(FIG27, params)
    s = load("transverse", allow_unphysical=True, **p)
    cl = _claims(s)
    Z1 = np.linspace(-3, 3, 241)
    Z2 = np.linspace(0.0, 4.0, 161)
    fig, axes = _new_figure(2, size=4.6)
    for ax, (F, dF, kw, name, colour) in zip(axes, (
            (cl.claim_eq2312_F_plus, cl.claim_eq2312_F_plus_derivative, {"k_plus": 1.5},
             "$F_+$", "tab:blue"),
            (cl.claim_eq2412_F_minus, cl.claim_eq2412_F_minus_derivative,
             {"k_minus": 1.5}, "$F_-$", "tab:red")), strict=True):
        G1, G2 = np.meshgrid(Z1, Z2)
        Fv = F(0.0, np.stack([G1, G2], -1), s.p, **kw)
        levels = np.quantile(Fv, np.linspace(0.05, 0.95, 12))
        _level_lines(ax, s, F, dF, Z1, Z2, levels, colour=colour, **kw)
        _trajectories(ax, s, [[z, 0.02] for z in (-2.5, -1.5, -0.7)], periods, colour="k",
                      lw=0.6)
        ax.set_xlim(Z1[0], Z1[-1])
        ax.set_ylim(Z2[0], Z2[-1])
        ax.set_xlabel("$Z_1$")
        ax.set_ylabel("$Z_2$")
        ax.set_title(f"level lines of {name} (k = 1.5); arrows: motion by ZZ1", fontsize=8)
    fig.suptitle(f"fig27: {_fmt(p)}{_region_note(s)}", fontsize=9)
    fig.tight_layout()
    return fig


def fig_zz1(*, periods: int = 30, params=None, progress=None):
    """Trajectories of ZZ1 (3.11) (alpha = 0) for delta = 0.3, mu = 0.6, J = 0.7 from near
    the line of fixed points Sigma_s at Z1^- < 0: each leaves it and lands on it again at
    some Z1^+ > 0 (figure Scatt02)."""
    p = _merge(SCATT, params)
    s = load("transverse", allow_unphysical=True, **p)
    fig, axes = _new_figure(1, size=5.0)
    ax = axes[0]
    z1 = np.linspace(-3.0, -0.3, 8)
    smp = _trajectories(ax, s, [[z, 1e-3] for z in z1], periods, lw=0.7)
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xlabel("$Z_1$")
    ax.set_ylabel("$Z_2$")
    end = smp.y[-1, :, 0]
    ax.set_title(f"from (Z1^-, 1e-3) at tau = 0, {periods} periods; "
                 f"Z1^+ in [{np.nanmin(end):.3g}, {np.nanmax(end):.3g}]", fontsize=8)
    fig.suptitle(f"Scatt02 (trajectories of ZZ1): {_fmt(p)}{_region_note(s)}", fontsize=9)
    fig.tight_layout()
    return fig


def fig42(*, periods: int = 20, params=None, progress=None):
    """Level lines of F0 = Z1^2 + Z2^2 / (alpha delta) (eq30 (4.2)) with arrows from the
    sign of its derivative eq31 (4.3), and trajectories, for delta = 0.3, mu = 0.3,
    J = 0.25 and a) alpha = -0.5 (hyperbolas; accelerating), b) alpha = 0.3 (ellipses,
    0 < alpha < J/delta), c) alpha = 2 (ellipses, alpha > (J + mu(1 - mu))/delta;
    accelerating). a) and c) lie outside the physical region eqN (3.4)."""
    base = _merge(FIG42, params)
    fig, axes = _new_figure(3, size=4.2)
    Z1 = np.linspace(-2, 2, 161)
    Z2 = np.linspace(-0.6, 0.6, 121)
    for ax, (label, alpha) in zip(axes, FIG42_CASES, strict=True):
        p = dict(base, alpha=alpha)
        s = load("transverse", allow_unphysical=True, **p)
        cl = _claims(s)
        G1, G2 = np.meshgrid(Z1, Z2)
        Fv = cl.claim_eq31(0.0, np.stack([G1, G2], -1), s.p)
        levels = np.unique(np.quantile(Fv, np.linspace(0.05, 0.95, 10)))
        _level_lines(ax, s, cl.claim_eq31, cl.claim_eq31_derivative, Z1, Z2, levels)
        _trajectories(ax, s, [[-1.5, 0.1], [-0.5, -0.3], [0.0, 0.4], [0.5, 0.05]], periods,
                      lw=0.7)
        ax.set_xlim(Z1[0], Z1[-1])
        ax.set_ylim(Z2[0], Z2[-1])
        ax.set_xlabel("$Z_1$")
        ax.set_ylabel("$Z_2$")
        note = "\nOUTSIDE the physical region eqN (3.4)" if outside_region(s) else ""
        ax.set_title(f"{label}) alpha = {alpha:g}{note}", fontsize=8)
    fig.suptitle(f"fig42: level lines of F0 and trajectories, {_fmt(base)}", fontsize=9)
    fig.tight_layout()
    return fig


#: name -> (function, what it shows, caption parameters, size argument)
FIGURES = {
    "fig20": (fig20, "contact-point paths for alpha = delta = 0: Omega_0 irrational, "
              "even, rational, odd", FIG20, "periods"),
    "fig07": (fig07, "contact-point paths for alpha = 1/3, delta = 0 (acceleration)",
              FIG07, "periods"),
    "fig25": (fig25, "sqrt(X^2 + Y^2) against tau for alpha = 1/3, delta = 0",
              FIG07, "periods"),
    "fig50": (fig50, "a chaotic and a quasi-periodic orbit and their contact paths",
              FIG50, "periods"),
    "fig22": (fig22, "strange attractor and the diffusive contact path",
              FIG22, "periods"),
    "fig55": (fig55, "approach to a stable fixed point of the map and its drift",
              FIG55, "periods"),
    "fig16": (fig16, "scattering map Z1^+(Z1^-) for tau0 = 0 and pi/5",
              SCATT, "points"),
    "Scatt": (fig_scatt, "deviation Delta Z(Z1^-) of the scattering map",
              SCATT, "points"),
    "fig27": (fig27, "level lines of F+ and F- (eq2312) with the flow arrows of ZZ1",
              FIG27, "periods"),
    "Scatt02": (fig_zz1, "trajectories of ZZ1 (alpha = 0) from near Sigma_s",
                SCATT, "periods"),
    "fig42": (fig42, "level lines of F0 with trajectories for alpha = -0.5, 0.3, 2",
              FIG42, "periods"),
}


def make_figure(name: str, *, periods: int | None = None, points: int | None = None,
                params: dict | None = None, progress=None):
    """Draw the figure ``name`` (a key of :data:`FIGURES`) and return it."""
    if name not in FIGURES:
        raise SleighError(f"figure {name!r}: expected one of {', '.join(FIGURES)}")
    func, _what, _params, size = FIGURES[name]
    kw = {"params": params, "progress": progress}
    if size == "periods" and periods is not None:
        kw["periods"] = periods
    if size == "points" and points is not None:
        kw["points"] = points
    return func(**kw)
