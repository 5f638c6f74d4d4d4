"""The bifurcation diagram of ``sleigh continue``: branches of periodic points against the
continued parameter (stable solid, unstable dashed), the special points marked and named;
with two-parameter curves, the plane of the two parameters beside it
(docs/continuation.md)."""

from __future__ import annotations

import numpy as np

from sleigh.core.system import greek_name
from sleigh.plotting.base import pyplot, save_figure, set_title

_MARK = {"LP": "s", "BP": "D", "PD": "^", "NS": "o", "escape": ">"}


def _runs(stable: np.ndarray):
    """Index ranges of equal line style along a branch, overlapping by one point so that the
    drawn line is continuous."""
    start = 0
    for i in range(1, len(stable) + 1):
        if i == len(stable) or stable[i] != stable[start]:
            yield start, min(i + 1, len(stable)), str(stable[start])
            start = i


def plot_continuation(path, result, *, component: int = 0, curves=(), title: str = "") -> None:
    """``result`` (a :class:`sleigh.analysis.continuation.Continuation`) into ``path``:
    the state component ``component`` of every branch against the parameter; ``curves``
    (results of :func:`sleigh.analysis.continuation.continue_bifurcation`) in a second
    panel."""
    plt = pyplot()
    two = bool(curves)
    fig, axes = plt.subplots(1, 2 if two else 1, figsize=(11 if two else 6.5, 4.6))
    ax = axes[0] if two else axes
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for j, b in enumerate(result.branches):
        if not len(b.values):
            continue
        c = colours[j % len(colours)]
        style = np.array(["-" if s == "stable" else ":" if s == "neutral" else "--"
                          for s in b.stability])
        for lo, hi, st in _runs(style):
            ax.plot(b.values[lo:hi], b.points[lo:hi, component], st, color=c, lw=1.4)
        ax.plot([], [], "-", color=c, label=f"period {b.iterate}" + (
            f" ({b.origin})" if b.origin != "start" else ""))
        names: dict = {}  # coincident points (a symmetric fold is LP and BP) share a label
        for s in b.special:
            ax.plot(s.value, s.point[component], _MARK.get(s.label, "x"), color="k", ms=6,
                    mfc="none" if s.label != "escape" else "k")
            key = (round(s.value, 6), round(float(s.point[component]), 4))
            names.setdefault(key, []).append(s.label)
        for (x, y), labels in names.items():
            ax.annotate("/".join(labels), (x, y), textcoords="offset points", xytext=(4, 4),
                        fontsize=8)
    ax.plot([], [], "k-", label="stable")
    ax.plot([], [], "k--", label="unstable")
    if any(s == "neutral" for b in result.branches for s in b.stability):
        ax.plot([], [], "k:", label="neutral (a multiplier within 1e-6 of the circle)")
    ax.set_xlabel(greek_name(result.parameter))
    ax.set_ylabel(result.state[component])
    ax.legend(fontsize=7)
    set_title(fig, title or f"continuation of periodic points, {result.law}: "
              + ", ".join(f"{greek_name(k)}={v:.4g}" for k, v in result.values.items()),
              ax=ax, fontsize=8)
    if two:
        ax2 = axes[1]
        for cv in curves:
            v = np.asarray(cv["values"])
            ax2.plot(v[:, 0], v[:, 1], "-", lw=1.4,
                     label=f"{cv['kind']} (period {cv['iterate']})")
        ax2.set_xlabel(greek_name(curves[0]["first"]))
        ax2.set_ylabel(greek_name(curves[0]["second"]))
        ax2.legend(fontsize=7)
        set_title(fig, "bifurcation curves in two parameters", ax=ax2, fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)
