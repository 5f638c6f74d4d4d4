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
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_title("contact point R", fontsize=9)
    ax.legend(fontsize=7)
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
    set_title(fig, f"{result.law}: optimal gait ({result.objective} {result.value:.6g}) at {opt}")
    fig.tight_layout()
    save_figure(fig, path)
