"""The bifurcation diagram of ``sleigh continue``: branches of periodic points against the
continued parameter (stable solid, unstable dashed), the special points marked and named;
with two-parameter curves, the plane of the two parameters beside it
(docs/continuation.md)."""

from __future__ import annotations

import numpy as np

from sleigh.core.system import greek_name
from sleigh.plotting.base import MARKS, pyplot, save_figure, set_title


def _runs(stable: np.ndarray):
    """Index ranges of equal line style along a branch, overlapping by one point so that the
    drawn line is continuous."""
    start = 0
    for i in range(1, len(stable) + 1):
        if i == len(stable) or stable[i] != stable[start]:
            yield start, min(i + 1, len(stable)), str(stable[start])
            start = i


def draw_branches(ax, result, component: int = 0) -> None:
    """Every branch of ``result`` into ``ax``: its state component ``component`` against the
    parameter, stable solid, unstable dashed, neutral dotted; the special points marked
    and named."""
    plt = pyplot()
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
            ax.plot(s.value, s.point[component], MARKS.get(s.label, "x"), color="k", ms=6,
                    mfc="none" if s.label != "escape" else "k")
            key = (round(s.value, 6), round(float(s.point[component]), 4))
            names.setdefault(key, []).append(s.label)
        for (x, y), labels in names.items():
            ax.annotate("/".join(labels), (x, y), textcoords="offset points", xytext=(4, 4),
                        fontsize=8)


def _style_legend(ax, result) -> None:
    ax.plot([], [], "k-", label="stable")
    ax.plot([], [], "k--", label="unstable")
    if any(s == "neutral" for b in result.branches for s in b.stability):
        ax.plot([], [], "k:", label="neutral (a multiplier within 1e-6 of the circle)")


def plot_continuation(path, result, *, component: int = 0, curves=(), title: str = "") -> None:
    """``result`` (a :class:`sleigh.analysis.continuation.Continuation`) into ``path``:
    the state component ``component`` of every branch against the parameter; ``curves``
    (results of :func:`sleigh.analysis.continuation.continue_bifurcation`) in a second
    panel."""
    plt = pyplot()
    two = bool(curves)
    fig, axes = plt.subplots(1, 2 if two else 1, figsize=(11 if two else 6.5, 4.6))
    ax = axes[0] if two else axes
    draw_branches(ax, result, component)
    _style_legend(ax, result)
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


def reproduction_figure(a: dict, b: dict, c: dict):
    """The figure of the reproduction's item ``continuation`` (sleigh/paper/bifurcations.py):
    (a) fig55's branch in alpha with the escape, the paper's threshold and J/delta; (b) the
    band in (mu, alpha) over the chart's regimes; (c) the period-doubling cascade of the
    window over its orbit diagram. Returns the Figure."""
    from matplotlib.colors import ListedColormap

    from sleigh.charts import REGIMES
    from sleigh.plotting.chart import REGIME_COLOURS

    plt = pyplot()
    fig, (ax1, ax2, ax3) = plt.subplots(1, 3, figsize=(16, 4.8))
    res = a["result"]
    draw_branches(ax1, res, 0)
    _style_legend(ax1, res)
    J, delta, mu = res.values["J"], res.values["delta"], res.values["mu"]
    for x, style, text in ((a["escape"].value, "-", "escape"),
                           (a["paper"], "-.", "(J + mu(1-mu))/delta"),
                           (J / delta, ":", "J/delta")):
        ax1.axvline(x, color="0.4", ls=style, lw=1.0, label=f"{text} = {x:.5g}")
    ax1.set_yscale("symlog", linthresh=1.0)
    ax1.set_ylim(top=300)
    ax1.set_xlim(J / delta - 0.03, a["paper"] + 0.05)
    ax1.set_xlabel(greek_name("alpha"))
    ax1.set_ylabel(res.state[0])
    ax1.legend(fontsize=7, loc="upper left")
    ax1.set_title(f"(a) fig55's fixed point, mu = {mu:g}", fontsize=9)

    ds = b["chart"]
    code = np.asarray(ds["regime"], dtype=float)
    code[~np.asarray(ds["physical"], dtype=bool)] = np.nan
    cmap = ListedColormap([REGIME_COLOURS.get(n, "#cccccc") for n in REGIMES])
    ax2.pcolormesh(b["mu"], b["alpha"], code.T, cmap=cmap, vmin=-0.5, vmax=len(REGIMES) - 0.5,
                   shading="nearest")
    ax2.plot(b["fold_mu"], b["fold_alpha"], "k-", lw=1.6, label="fold (continued in mu)")
    ok = np.isfinite(b["upper"])
    ax2.plot(b["mu"][ok], b["upper"][ok], "k^-", ms=4, lw=1.2, label="escape (at each mu)")
    m = np.linspace(b["mu"].min(), b["mu"].max(), 200)
    ax2.plot(m, (J + m * (1 - m)) / delta, "w-.", lw=1.2, label="(J + mu(1-mu))/delta")
    ax2.plot(m, np.full_like(m, J / delta), "w:", lw=1.2, label="J/delta")
    from matplotlib.patches import Patch

    present = sorted({int(v) for v in code[np.isfinite(code)].ravel()})
    handles = ax2.get_legend_handles_labels()[0]
    handles += [Patch(color=REGIME_COLOURS.get(REGIMES[i], "#cccccc"), label=REGIMES[i])
                for i in present]
    ax2.legend(handles=handles, fontsize=7, loc="upper left")
    ax2.set_ylim(b["alpha"].min(), b["alpha"].max())
    ax2.set_xlim(b["mu"].min(), b["mu"].max())
    ax2.set_xlabel(greek_name("mu"))
    ax2.set_ylabel(greek_name("alpha"))
    ax2.set_title("(b) the band of chart (e): chart regimes from Z = (5, 0), blank outside "
                  "the physical region", fontsize=9)

    dg = c["diagram"]
    tail = dg["points"][..., 0]  # (iterates, cells)
    ax3.plot(np.broadcast_to(dg["alpha"], tail.shape).ravel(), tail.ravel(), ".", ms=1.0,
             color="0.6", rasterized=True)
    from matplotlib.ticker import MaxNLocator

    ax3.xaxis.set_major_locator(MaxNLocator(4))
    draw_branches(ax3, c["result"], 0)
    _style_legend(ax3, c["result"])
    lo, hi = float(dg["alpha"][0]), float(dg["alpha"][-1])
    ax3.set_xlim(lo, hi)
    zs = [b.points[(b.values >= lo) & (b.values <= hi), 0] for b in c["result"].branches]
    zs = np.concatenate([z for z in zs if z.size] or [np.zeros(1)])
    pad = max(0.6 * (zs.max() - zs.min()), 0.01)
    ax3.set_ylim(zs.min() - pad, zs.max() + pad)
    ax3.set_xlabel(greek_name("alpha"))
    ax3.set_ylabel(c["result"].state[0])
    ax3.legend(fontsize=7, loc="lower left")
    ax3.set_title(f"(c) a window at mu = {c['result'].values['mu']:g}: its cascade over the "
                  "orbits (grey)", fontsize=9)
    fig.tight_layout()
    return fig
