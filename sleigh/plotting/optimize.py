"""The picture of an optimal gait (:func:`sleigh.optimize_gait`, docs/optimize.md): the
contact point's path on the re-simulated optimum, v1 over the run, and IPOPT's
convergence (the objective per iteration)."""

from __future__ import annotations

import numpy as np

from sleigh.plotting.base import pyplot, save_figure, set_title


def gait_figure(result, path: str) -> None:
    plt = pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.8))
    traj = result.trajectory
    q = np.asarray(traj["q"])
    ax = axes[0]
    ax.plot(q[:, 1], q[:, 2], lw=1.2)
    ax.plot(q[0, 1], q[0, 2], "o", ms=4, label="start")
    _path_axes(ax)
    ax = axes[1]
    t = np.asarray(traj["t"])
    if "v1" in traj:
        ax.plot(t, traj["v1"], lw=1.0)
        ax.axhline(result.resimulated, color="k", lw=0.8, ls="--", label="mean")
        ax.set_ylabel("v1")
        ax.legend(fontsize=7)
    else:
        ax.plot(t, np.hypot(q[:, 1] - q[0, 1], q[:, 2] - q[0, 2]), lw=1.0)
        ax.set_ylabel("distance from the start")
    ax.set_xlabel("t")
    ax.set_title("re-simulated (adaptive)", fontsize=9)
    ax = axes[2]
    h = np.asarray(result.history, dtype=float)
    ax.plot(np.arange(h.size), h, ".-", lw=1.0, ms=3)
    ax.set_xlabel("IPOPT iteration")
    ax.set_ylabel(result.objective)
    ax.set_title(f"convergence: {result.status}", fontsize=9)
    opt = ", ".join(f"{k} = {v:.6g}" for k, v in result.optimum.items())
    what = "optimal gait" if getattr(result, "optimal", True) else "best gait found, not shown optimal"
    set_title(fig, f"{result.law}: {what} ({result.objective} {result.value:.6g}) at {opt}")
    fig.tight_layout()
    save_figure(fig, path)


def steer_figure(result, path: str) -> None:
    """A manoeuvre (:func:`sleigh.optimize_steer`): the contact point's path with the
    switches between periods, the start and the target pose; the gait parameters per
    period; IPOPT's convergence (effort and constraint violation per iteration)."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.0))
    traj = result.trajectory
    t, q = np.asarray(traj["t"]), np.asarray(traj["q"])
    ax = axes[0]
    ax.plot(q[:, 1], q[:, 2], lw=1.2, label="re-simulated")
    # the switches: where each period ends (the re-simulation samples each period alike)
    n = len(result.schedule)
    ends = np.arange(1, n + 1) * ((t.size - 1) // n)
    ax.plot(q[ends, 1], q[ends, 2], "|", color="k", ms=8, label="switch")
    span = max(np.ptp(q[:, 1]), np.ptp(q[:, 2]), 1e-9)
    _guides(ax, result, span)
    for (x, y, ph), style, label in (((q[0, 1], q[0, 2], q[0, 0]), "C2", "start"),
                                     (_target(result), "C3", "target")):
        ax.plot(x, y, "o", color=style, ms=5, label=label)
        if ph is not None:
            ax.annotate("", xy=(x + 0.15 * span * np.cos(ph), y + 0.15 * span * np.sin(ph)),
                        xytext=(x, y), arrowprops={"arrowstyle": "->", "color": style})
    _path_axes(ax)
    ax = axes[1]
    k = np.arange(1, len(result.schedule) + 1)
    for name in result.vary:
        vals = [w[name] for w in result.schedule]
        ax.step(np.append(k, k[-1] + 1) - 0.5, np.append(vals, vals[-1]), where="post",
                label=name)
        lo, hi = result.vary[name]
        ax.axhline(lo, color="0.7", lw=0.6, ls=":")
        ax.axhline(hi, color="0.7", lw=0.6, ls=":")
    ax.set_xlabel("period")
    ax.set_ylabel("gait parameters")
    ax.set_title("one gait per period (bounds dotted)", fontsize=9)
    ax.legend(fontsize=7)
    ax = axes[2]
    obj = np.asarray(result.history.get("objective", []), dtype=float)
    inf = np.asarray(result.history.get("infeasibility", []), dtype=float)
    it = np.arange(obj.size)
    ax.plot(it, obj, ".-", lw=1.0, ms=3, color="C0")
    ax.set_xlabel("IPOPT iteration")
    ax.set_ylabel("effort", color="C0")
    ax2 = ax.twinx()
    ax2.semilogy(it, np.maximum(inf, 1e-16), ".-", lw=0.8, ms=2, color="C1")
    ax2.set_ylabel("constraint violation", color="C1")
    ax.set_title(f"convergence: {result.status}", fontsize=9)
    set_title(fig, f"{result.law}: least-effort manoeuvre in {result.periods} periods "
              f"(effort {result.effort:.6g}, miss {result.miss:.1g})")
    fig.tight_layout()
    save_figure(fig, path)



def _guides(ax, result, span):
    """Dashed: the circle (or line) the sleigh moves on at the start, with its starting
    velocities, and at the target, with the end condition asked for."""
    s = np.linspace(0.0, 2 * np.pi, 400)
    v, w = result.start_velocities["v1"], result.start_velocities["omega"]
    if abs(w) > 1e-12 and abs(v / w) < 5 * span:
        r = v / w
        ax.plot(r * np.sin(s), r * (1 - np.cos(s)), "--", color="C2", lw=0.7)
    else:
        ax.plot([-0.3 * span, 0.3 * span], [0, 0], "--", color="C2", lw=0.7)
    x, y, ph = _target(result)
    k = result.end.get("curvature", 0.0 if result.end.get("omega") == 0.0 else None)
    if k == 0.0:
        d = np.array([-0.4, 0.4]) * span
        ax.plot(x + d * np.cos(ph), y + d * np.sin(ph), "--", color="C3", lw=0.7)
    elif k is not None:
        r = 1.0 / k
        ax.plot(x + r * (np.sin(ph + s) - np.sin(ph)), y - r * (np.cos(ph + s) - np.cos(ph)),
                "--", color="C3", lw=0.7)


def _target(result):
    """The target pose, its free components (None) as the re-simulation reached them."""
    return tuple(r if t is None else t for t, r in zip(result.target, result.reached,
                                                         strict=True))


def _path_axes(ax):
    """The axes of a contact path: equal scales, x and y, a title and the legend."""
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_title("contact point R", fontsize=9)
    ax.legend(fontsize=7)
