"""The picture of a parameter chart (``sleigh chart --plot``; docs/architecture.md).

Left, the largest Lyapunov exponent of the map ``lambda1`` (the time direction's zero left
out; a Dataset without it: ``lyapunov[..., 0]``) over the two charted
parameters on a diverging colour scale centred at 0 (red: ``lambda1 > 0``, chaotic; blue:
``< 0``, regular; grey: no value); right, the regimes of the cells with a legend of those
present. Both panels carry the derived boundary of the physical region (the zero contour of
the generated ``region()`` functions on a fine grid) with the cells outside it hatched (the
cells the chart's ``physical`` flag and its summary count outside: one function,
:func:`sleigh.charts.panels.inside_region`, decides both; a cell on a boundary that belongs
to the region, a friction coefficient exactly 0, is not hatched) and the
user's curves; under them, optionally, iterations of the period map at chosen cells
(:mod:`sleigh.charts.panels`), whose cells are marked by their letters on the lambda1 map.

Curves are texts: ``"(J + mu*(1 - mu))/delta"`` gives the y parameter as a function of the x
parameter and the fixed ones; ``"LHS = RHS"`` is the implicit curve ``LHS - RHS = 0`` over
the plane. They are parsed by the law files' whitelisting parser (``derive.law.grammar``, imported
here lazily, inside :func:`parse_curve`: the one use of derive by the runtime outside the
CLI's derive commands); nothing is ever evaluated as Python.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np

from sleigh.charts.panels import Panel, inside_region, region_margin
from sleigh.core.errors import ParameterError, SleighError
from sleigh.core.system import greek_name, load
from sleigh.plotting.base import pyplot, save_figure, set_title

#: points per axis of the grid on which the region's boundary and implicit curves are drawn
FINE = 300
#: colours of the regimes (CF flag meanings of the chart Dataset)
REGIME_COLOURS = {"accelerating": "#f28e2b", "periodic": "#4e79a7", "quasi-periodic": "#59a14f",
                  "chaotic": "#e15759", "unresolved": "#bab0ac", "failed": "#222222"}
_CURVE_STYLES = [("#000000", "--"), ("#7b3294", "-."), ("#008837", ":"), ("#a6611a", "--"),
                 ("#0571b0", "-.")]


# ---------------------------------------------------------------------- reading the Dataset
@dataclass(frozen=True)
class ChartAxes:
    """What a chart Dataset says about its plane: the law, its form, the two charted
    parameters and their cell centres, the fixed parameters."""

    law: str
    form: str | None
    x: str
    y: str
    xs: np.ndarray
    ys: np.ndarray
    fixed: dict
    parameters: tuple = ()

    def limits(self, name: str) -> tuple[float, float]:
        """The drawn range of a charted parameter: its cell centres and half a cell more."""
        v = self.xs if name == self.x else self.ys
        half = 0.5 * (v[-1] - v[0]) / (len(v) - 1) if len(v) > 1 else 0.5 * max(abs(v[0]), 1.0)
        return float(v[0] - half), float(v[-1] + half)

    def fine(self, n: int = FINE) -> tuple[np.ndarray, np.ndarray]:
        """``n`` points across the drawn range of each parameter."""
        return np.linspace(*self.limits(self.x), n), np.linspace(*self.limits(self.y), n)


def plane(law: str, x, y, fixed: dict, *, form: str | None = None, path=None) -> ChartAxes:
    """The :class:`ChartAxes` of a chart before it is computed, so that curves can be
    checked before any work (:func:`parse_curve`): ``x`` and ``y`` are ``(name, low, high,
    n)`` (or ``(name, values)``), ``fixed`` the other parameters; the law (found by name,
    in ``path`` too) gives its parameters in its own order, and an unknown or missing
    parameter is one :class:`ParameterError` line."""
    (xn, *xv), (yn, *yv) = x, y
    xs, ys = (np.asarray(v[0] if len(v) == 1 else np.linspace(float(v[0]), float(v[1]), int(v[2])),
                         dtype=float).reshape(-1) for v in (xv, yv))
    fixed = {str(k): float(v) for k, v in fixed.items()}
    system = load(law, form=form, path=path, allow_unphysical=True,
                  **{**fixed, xn: xs[0], yn: ys[0]})
    return ChartAxes(law=system.law, form=system.form, x=str(xn), y=str(yn), xs=xs, ys=ys,
                     fixed=fixed, parameters=system.parameters)


def chart_axes(ds, *, path=None) -> ChartAxes:
    """The :class:`ChartAxes` of a chart Dataset: its attrs ``law``, ``form``, ``x``, ``y``,
    ``fixed`` (JSON text) and the coordinates named after the two parameters (see
    :func:`plane`)."""
    attrs = ds.attrs
    try:
        law, x, y = str(attrs["law"]), str(attrs["x"]), str(attrs["y"])
    except KeyError as exc:
        raise SleighError(f"chart Dataset: no attribute {exc.args[0]!r} (not a chart?)") from None
    fixed = attrs.get("fixed") or {}
    fixed = json.loads(fixed) if isinstance(fixed, str) else dict(fixed)
    return plane(law, (x, ds[x].values), (y, ds[y].values), fixed,
                 form=attrs.get("form") or None, path=path)


# ---------------------------------------------------------------------- the physical region
def region_grid(axes: ChartAxes, X, Y, *, path=None) -> tuple[np.ndarray, np.ndarray]:
    """(margin, inside) of the derived physical region at the points ``(X, Y)`` of the plane
    (the law loaded with ``allow_unphysical=True``): ``margin`` the smallest region function
    (its zero contour is the boundary), ``inside`` whether every condition holds
    (:func:`sleigh.charts.panels.inside_region`)."""
    X, Y = np.broadcast_arrays(np.asarray(X, dtype=float), np.asarray(Y, dtype=float))
    system = load(axes.law, form=axes.form, path=path, allow_unphysical=True,
                  **{**axes.fixed, axes.x: X, axes.y: Y})
    with np.errstate(all="ignore"):
        return region_margin(system), inside_region(system)


# ---------------------------------------------------------------------- curves
@dataclass(frozen=True)
class Curve:
    """A parsed curve: ``explicit`` ``y = f(x, fixed)``, else the zero set of
    ``f(x, y, fixed)`` (LHS - RHS). ``text`` is the user's text."""

    text: str
    explicit: bool
    f: object
    rhs: object = None

    def values(self, axes: ChartAxes, X, Y=None) -> np.ndarray:
        """``f`` at the points: the y of the curve at ``X`` (explicit), or LHS - RHS at
        ``(X, Y)`` (implicit); NaN where undefined."""
        env = {**axes.fixed, axes.x: np.asarray(X, dtype=float)}
        if not self.explicit:
            env[axes.y] = np.asarray(Y, dtype=float)
        with np.errstate(all="ignore"):
            v = np.asarray(self.f(env), dtype=float)
            if self.rhs is not None:
                v = v - np.asarray(self.rhs(env), dtype=float)
        shape = np.broadcast_shapes(np.shape(env[axes.x]), *(() if self.explicit else (np.shape(Y),)))
        v = np.broadcast_to(v, shape).copy()
        v[~np.isfinite(v)] = np.nan
        return v


def parse_curve(text: str, axes: ChartAxes) -> Curve:
    """Parse a ``--curve`` text for the chart's plane with the law files' whitelisting
    parser (derive.law.grammar.numeric_expr). ``EXPR`` is the y parameter as a function of the x
    parameter and the fixed ones; ``LHS = RHS`` an implicit curve in both. A mistake is one
    :class:`ParameterError` line naming the curve (an unknown name: the name and the law's
    parameters)."""
    where = f"--curve {_shown(text)}"
    if not isinstance(text, str) or not text.strip():
        raise ParameterError(f"{where}: expected an expression or LHS = RHS")
    try:
        from derive.algebra.functions import LAW
        from derive.errors import LawError
        from derive.law.grammar import numeric_expr
    except ImportError:  # a runtime installed without derive
        raise SleighError(f"{where}: curves need the derive package (the parser of law files)") from None
    sides = text.split("=")
    if len(sides) > 2:
        raise ParameterError(f"{where}: expected an expression or one equation LHS = RHS, "
                             f"got {len(sides) - 1} '='")
    names = axes.parameters
    numpy_functions = {f.name: getattr(np, f.numpy) for f in LAW}   # the one table
    unknown = ("unknown name {name}: not a parameter of " + axes.law + " (its parameters: "
               + ", ".join(names) + ")")

    def parse(side: str):
        try:
            return numeric_expr(side, names, where=where, functions=numpy_functions,
                                unknown=unknown, show_text=False)
        except LawError as exc:
            raise ParameterError(str(exc)) from None

    if len(sides) == 1:
        f = parse(text)
        if axes.y in f.names:
            raise ParameterError(f"{where}: an expression gives {axes.y} as a function of "
                                 f"{axes.x}; to use {axes.y} in it write an implicit curve LHS = RHS")
        return Curve(text=text, explicit=True, f=f)
    lhs, rhs = (parse(s) for s in sides)
    return Curve(text=text, explicit=False, f=lhs, rhs=rhs)


def _shown(text, limit: int = 60) -> str:
    """``text`` quoted, cut to ``limit`` characters (a message stays one short line)."""
    s = repr(text)
    return s if len(s) <= limit else s[: limit - 4] + "...'"


# ---------------------------------------------------------------------- drawing
def _regimes(ds) -> tuple[list[int], list[str]]:
    """The codes and names of the regimes (CF ``flag_values`` / ``flag_meanings``)."""
    attrs = ds["regime"].attrs
    meanings = attrs.get("flag_meanings", "")
    names = meanings.split() if isinstance(meanings, str) else [str(m) for m in meanings]
    values = attrs.get("flag_values")
    codes = [int(v) for v in np.atleast_1d(values)] if values is not None else list(range(len(names)))
    if len(codes) != len(names):
        raise SleighError(f"chart Dataset: regime has {len(codes)} flag_values but {len(names)} flag_meanings")
    return codes, names


def _label(name: str) -> str:
    return greek_name(name)


def _title(ds, axes: ChartAxes) -> str:
    fixed = ", ".join(f"{_label(k)}={v:g}" for k, v in axes.fixed.items())
    attrs = ds.attrs
    parts = [f"{axes.law}" + (f" ({axes.form})" if axes.form and axes.form != "dimensionless" else "")
             + f": largest Lyapunov exponent λ1 and regimes over ({_label(axes.x)}, {_label(axes.y)})"]
    if fixed:
        parts.append(fixed)
    if attrs.get("y0") is not None:
        state = [str(s) for s in ds["state"].values] if "state" in ds.coords else []
        y0 = [float(v) for v in np.atleast_1d(attrs["y0"])]
        start = (", ".join(f"{s}={v:g}" for s, v in zip(state, y0, strict=False)) if len(state) == len(y0)
                 else str(y0))
        time = attrs.get("time")
        parts.append(f"from {start}" + (f", {_label(str(time))}=0" if time else ""))
    if attrs.get("periods") is not None:
        parts.append(f"{int(attrs['periods'])} periods after {int(attrs.get('transient', 0))}")
    return "; ".join(parts)


def _mesh(axes: ChartAxes, field2d):
    """(X, Y, values) of a (x, y) field for pcolormesh with the values at cell centres."""
    return axes.xs, axes.ys, np.asarray(field2d, dtype=float).T


def cell_edges(values) -> np.ndarray:
    """The edges of the cells centred at ``values`` (midpoints between neighbours, the ends
    half a cell out: the cells ``pcolormesh(shading="nearest")`` draws)."""
    v = np.asarray(values, dtype=float).reshape(-1)
    if v.size == 1:
        half = 0.5 * max(abs(v[0]), 1.0)
        return np.array([v[0] - half, v[0] + half])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[2 * v[0] - mid[0]], mid, [2 * v[-1] - mid[-1]]])


def outside_cells(axes: ChartAxes, *, path=None) -> np.ndarray:
    """``(nx, ny)``: the chart's cells outside the physical region, decided at each cell's
    parameters by :func:`sleigh.charts.panels.inside_region`, the function that sets the
    chart's ``physical`` flag (and so the summary's count): the picture hatches these."""
    X, Y = np.meshgrid(axes.xs, axes.ys, indexing="ij")
    return ~np.asarray(region_grid(axes, X, Y, path=path)[1], dtype=bool).reshape(X.shape)


def _draw_region(ax, axes: ChartAxes, margin, outside, fx, fy):
    """Hatch the cells ``outside`` (one rectangle per run of them along y) and draw the
    derived boundary, the zero contour of ``margin`` on the fine grid ``(fx, fy)``."""
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Rectangle

    if not np.any(outside):
        return None
    ex, ey = cell_edges(axes.xs), cell_edges(axes.ys)
    boxes = []
    for i in range(outside.shape[0]):
        col = np.concatenate([[False], outside[i], [False]]).astype(np.int8)
        starts, stops = np.flatnonzero(np.diff(col) == 1), np.flatnonzero(np.diff(col) == -1)
        boxes += [Rectangle((ex[i], ey[a]), ex[i + 1] - ex[i], ey[b] - ey[a])
                  for a, b in zip(starts, stops, strict=True)]
    hatch = PatchCollection(boxes, facecolor="#00000014", edgecolor="#666666", linewidth=0.0,
                            hatch="////", zorder=2)
    hatch.set_gid("unphysical side")
    ax.add_collection(hatch, autolim=False)
    m = np.ma.masked_invalid(np.where(np.isfinite(margin), margin, np.nan).T)
    finite = m.compressed()
    if finite.size and finite.min() < 0 < finite.max():
        ax.contour(fx, fy, m, levels=[0.0], colors="k", linewidths=1.6, zorder=4).set_gid("region boundary")
    return True


def _draw_curves(ax, axes: ChartAxes, curves, fx, fy):
    """The curves on ``ax``; legend handles, the label saying so where a curve does not
    cross the plotted range."""
    from matplotlib.lines import Line2D

    handles = []
    ylo, yhi = axes.limits(axes.y)
    for i, curve in enumerate(curves):
        colour, style = _CURVE_STYLES[i % len(_CURVE_STYLES)]
        if curve.explicit:
            v = curve.values(axes, fx)
            seen = bool(np.any((v >= ylo) & (v <= yhi)))
            ax.plot(fx, v, color=colour, ls=style, lw=1.4, zorder=5)
        else:
            FX, FY = np.meshgrid(fx, fy)
            v = curve.values(axes, FX, FY)
            finite = v[np.isfinite(v)]
            seen = bool(finite.size) and finite.min() < 0 < finite.max()
            if seen:
                ax.contour(fx, fy, v, levels=[0.0], colors=[colour], linestyles=[style],
                           linewidths=1.4, zorder=5)
        label = curve.text if seen else f"{curve.text} (not in the plotted range)"
        handles.append(Line2D([], [], color=colour, ls=style, lw=1.4, label=label))
    return handles


def _draw_bifurcations(ax, bifurcations):
    """Continued curves (solid lines, one colour each) and special points of branches
    (white markers edged in black, one legend entry per label) on ``ax``; the legend
    handles, on the lambda1 map only."""
    from matplotlib.lines import Line2D

    from sleigh.plotting.base import MARKS

    handles, seen = [], set()
    colours = ("#6a3d9a", "#b15928", "#1f78b4", "#000000")
    lines = [b for b in bifurcations if not b["point"]]
    for i, b in enumerate(lines):
        c = colours[i % len(colours)]
        ax.plot(b["x"], b["y"], "-", color=c, lw=1.8, zorder=6)
        if ax.get_label() == "lambda1":
            handles.append(Line2D([], [], color=c, lw=1.8, label=f"continued: {b['label']}"))
    for b in bifurcations:
        if not b["point"]:
            continue
        m = MARKS.get(b["label"], "x")
        ax.plot(b["x"], b["y"], m, color="k", mfc="white", ms=6, zorder=7)
        if b["label"] not in seen and ax.get_label() == "lambda1":
            seen.add(b["label"])
            handles.append(Line2D([], [], ls="", marker=m, color="k", mfc="white",
                                  label=f"continued: {b['label']}"))
    return handles


def chart_figure(ds, *, curves=(), panels=None, path=None, region: bool = True,
                 law_path=None, bifurcations=()):
    """The picture of a chart Dataset (the layout of docs/architecture.md's chart): the
    lambda1 map with a colour bar and the regimes with a legend, over the two charted
    parameters.

    ``curves`` are texts (see :func:`parse_curve`) or parsed :class:`Curve` objects, drawn
    on both maps; ``region`` draws the boundary of the derived physical region (the law
    found by name, in ``law_path`` too) and hatches its unphysical side; ``panels`` (a list
    of :class:`sleigh.charts.panels.Panel`) adds one small axes of map iterations per cell
    under the maps, and marks the cells on the lambda1 map; ``bifurcations`` (from
    :func:`sleigh.analysis.continuation.curves_on`) draws continued bifurcation curves and
    special points on both maps (docs/continuation.md). Saved atomically into ``path``
    when given. Returns the matplotlib Figure (the caller closes it); its axes are labelled
    ``"lambda1"``, ``"regime"`` and ``"panel (a)"``, ... (``Axes.get_label``).
    """
    plt = pyplot()
    from matplotlib.colors import BoundaryNorm, ListedColormap, TwoSlopeNorm
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    axes = chart_axes(ds, path=law_path)
    parsed = [c if isinstance(c, Curve) else parse_curve(c, axes) for c in curves]
    panels = list(panels or [])
    if "lambda1" in ds:
        lam = ds["lambda1"].transpose(axes.x, axes.y).values
    else:
        lam = ds["lyapunov"].transpose(axes.x, axes.y, ...).values[..., 0]
    regime = ds["regime"].transpose(axes.x, axes.y).values
    codes, names = _regimes(ds)

    per_row = 4
    rows = (len(panels) + per_row - 1) // per_row
    fig = plt.figure(figsize=(13, 5.6 + 3.4 * rows))
    grid = fig.add_gridspec(1 + rows, 1, height_ratios=[5.6] + [3.4] * rows, hspace=0.45)
    top = grid[0].subgridspec(1, 2, wspace=0.3)
    ax_lam, ax_reg = fig.add_subplot(top[0], label="lambda1"), fig.add_subplot(top[1], label="regime")

    # lambda1
    finite = lam[np.isfinite(lam)]
    lo = min(float(finite.min()), -1e-6) if finite.size else -1.0
    hi = max(float(finite.max()), 1e-6) if finite.size else 1.0
    cmap = plt.get_cmap("RdBu_r").with_extremes(bad="#9e9e9e")
    X, Y, L = _mesh(axes, lam)
    mesh = ax_lam.pcolormesh(X, Y, np.ma.masked_invalid(L), cmap=cmap, shading="nearest",
                             norm=TwoSlopeNorm(vmin=lo, vcenter=0.0, vmax=hi), zorder=1)
    fig.colorbar(mesh, ax=ax_lam, fraction=0.05, pad=0.02)

    # regimes
    colours = [REGIME_COLOURS.get(n, "#cccccc") for n in names]
    order = np.argsort(codes)
    sorted_codes = np.asarray(codes)[order]
    rcmap = ListedColormap([colours[i] for i in order])
    bounds = np.concatenate([sorted_codes - 0.5, [sorted_codes[-1] + 0.5]])
    Xr, Yr, R = _mesh(axes, regime)
    ax_reg.pcolormesh(Xr, Yr, np.ma.masked_where(~np.isin(R, codes), R), cmap=rcmap,
                      norm=BoundaryNorm(bounds, rcmap.N), shading="nearest", zorder=1)
    present = [i for i, c in enumerate(codes) if np.any(regime == c)]
    regime_handles = [Patch(facecolor=colours[i], edgecolor="0.3", label=names[i]) for i in present]

    fx, fy = axes.fine()
    extra = []
    if region:
        margin, _ = region_grid(axes, *np.meshgrid(fx, fy, indexing="ij"), path=law_path)
        outside = outside_cells(axes, path=law_path)
        drawn = [_draw_region(ax, axes, margin, outside, fx, fy) for ax in (ax_lam, ax_reg)]
        if drawn[0]:
            extra.append(Line2D([], [], color="k", lw=1.6, label="physical region boundary"))
            extra.append(Patch(facecolor="#00000014", edgecolor="#555555", hatch="////",
                               label="outside the physical region"))
    for ax in (ax_lam, ax_reg):
        handles = _draw_curves(ax, axes, parsed, fx, fy)
    extra.extend(handles)
    for ax in (ax_lam, ax_reg):
        extra.extend(_draw_bifurcations(ax, bifurcations))

    for ax in (ax_lam, ax_reg):
        ax.set_xlim(axes.limits(axes.x))
        ax.set_ylim(axes.limits(axes.y))
        ax.set_xlabel(_label(axes.x))
        ax.set_ylabel(_label(axes.y))
    ax_lam.set_title("largest Lyapunov exponent λ1 (> 0: chaotic, < 0: regular)", fontsize=9)
    ax_reg.set_title("regime", fontsize=9)
    if extra:
        ax_lam.legend(handles=extra, fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.12),
                      ncol=2, frameon=False)
    if regime_handles:
        ax_reg.legend(handles=regime_handles, fontsize=7, loc="upper center",
                      bbox_to_anchor=(0.5, -0.12), ncol=min(len(regime_handles), 4), frameon=False)

    if panels:
        cells = grid[1:].subgridspec(rows, per_row, wspace=0.35, hspace=0.6)
        for i, panel in enumerate(panels):
            ax = fig.add_subplot(cells[i // per_row, i % per_row], label=f"panel {panel.label}")
            draw_panel(ax, panel, axes)
            px, py = panel.values.get(axes.x), panel.values.get(axes.y)
            if px is not None and py is not None:
                ax_lam.plot(px, py, "o", ms=7, mfc="white", mec="k", zorder=6)
                ax_lam.annotate(panel.letter, (px, py), xytext=(5, 4), textcoords="offset points",
                                fontsize=9, fontweight="bold", zorder=6,
                                bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none",
                                      "alpha": 0.8})
    set_title(fig, _title(ds, axes), fontsize=10)
    if path is not None:
        save_figure(fig, path)
    return fig


def draw_panel(ax, panel: Panel, axes: ChartAxes | None = None) -> None:
    """One cell's map iterations into ``ax``: each orbit's points in its own colour, its
    start as a circle; titled with the letter and the cell's parameter values, and "outside
    the physical region" there."""
    plt = pyplot()
    cmap = plt.get_cmap("tab20" if panel.points.shape[1] > 10 else "tab10")
    k = panel.points.shape[1]
    for j in range(k):
        colour = cmap(j % cmap.N)
        pts = panel.points[:, j]
        if pts.shape[-1] > 1:
            ax.plot(pts[:, 0], pts[:, 1], ".", ms=1.2, color=colour, rasterized=True)
        else:  # one component: the map's graph, y_k+1 against y_k
            ax.plot(pts[:-1, 0], pts[1:, 0], ".", ms=1.2, color=colour, rasterized=True)
    shown = {n: panel.cell[n] for n in panel.cell}
    if axes is not None:
        shown = {n: panel.values[n] for n in (axes.x, axes.y) if n in panel.values} | shown
    text = f"{panel.label} " + ", ".join(f"{_label(n)}={v:g}" for n, v in shown.items())
    notes = []
    if not panel.physical:
        notes.append("outside the physical region")
    gone = int(np.count_nonzero(panel.escaped | panel.failed))
    if gone:
        notes.append(f"{gone} of {k} orbits escaped")
    if notes:
        text += "\n" + "; ".join(notes)
    ax.set_title(text, fontsize=8, color="#b2182b" if not panel.physical else "black")
    if len(panel.state) > 1:
        ax.set_xlabel(panel.state[0], fontsize=8)
        ax.set_ylabel(panel.state[1], fontsize=8)
    else:
        ax.set_xlabel(f"{panel.state[0]} (period k)", fontsize=8)
        ax.set_ylabel(f"{panel.state[0]} (period k + 1)", fontsize=8)
    ax.tick_params(labelsize=7)
