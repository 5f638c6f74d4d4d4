"""The chart's picture hatches exactly the cells that the chart's ``physical`` flag, and so
its summary, counts outside the physical region: one function decides
(``sleigh.charts.panels.inside_region`` on ``sleigh.core.system.region_conditions``, which
keeps the non-strict conditions of ``REGION``, a friction coefficient ``>= 0``).

The reaction wheel charted over its friction coefficients from exactly 0: those cells are
inside (the summary counts them so) and must not be hatched, not even in part.
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("xarray")
pytest.importorskip("matplotlib")

import sleigh  # noqa: E402
from sleigh.charts.panels import inside_region  # noqa: E402
from sleigh.cli.chart import _summary  # noqa: E402
from sleigh.core.system import load  # noqa: E402
from sleigh.plotting.chart import chart_figure  # noqa: E402

CASES = {
    "dimensionless": dict(x=("gamma_s", 0.0, 0.4, 3), y=("gamma_w", -0.2, 0.2, 3),
                          fixed={"beta": 0.5, "epsilon": 1.0}, y0=(1.0, 0.0)),
    "dimensional": dict(x=("c_s", 0.0, 0.4, 3), y=("c_w", -0.2, 0.2, 3),
                        fixed={"m_s": 1.0, "b": 0.5, "I_z": 1.0, "J_r": 0.4, "A": 1.0,
                               "Omega": 1.0}, y0=(0.5, 0.0)),
}


def _edges(v):
    """The edges of the cells centred at ``v`` as ``pcolormesh(shading="nearest")`` draws
    them: midpoints, the ends half a cell out."""
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[2 * v[0] - mid[0]], mid, [2 * v[-1] - mid[-1]]])


def _hatched_fraction(fig, ds) -> dict[str, np.ndarray]:
    """Per axes, per cell: the share of 7 x 7 points spread over the cell (its centre
    among them) that lie in the hatched area."""
    xs, ys = ds[ds.attrs["x"]].values, ds[ds.attrs["y"]].values
    ex, ey = _edges(xs), _edges(ys)
    t = np.linspace(0.05, 0.95, 7)
    out = {}
    for ax in fig.axes:
        if ax.get_label() not in ("lambda1", "regime"):
            continue
        paths = [p for art in ax.get_children() if getattr(art, "get_gid", lambda: None)()
                 == "unphysical side" for p in art.get_paths()]
        frac = np.zeros((xs.size, ys.size))
        for i in range(xs.size):
            for j in range(ys.size):
                px = ex[i] + t * (ex[i + 1] - ex[i])
                py = ey[j] + t * (ey[j + 1] - ey[j])
                pts = np.stack(np.meshgrid(px, py), axis=-1).reshape(-1, 2)
                hit = np.zeros(len(pts), dtype=bool)
                for p in paths:
                    hit |= p.contains_points(pts)
                frac[i, j] = hit.mean()
        out[ax.get_label()] = frac
    return out


@pytest.fixture(scope="module", params=sorted(CASES))
def chart(request):
    form = request.param
    ds = sleigh.chart("reaction_wheel", form=form, periods=8, transient=0, steps=24,
                      scheduler="serial", threads_per_worker=1, **CASES[form])
    return form, ds


def test_cells_at_friction_zero_are_inside_for_the_region_and_the_summary(chart):
    form, ds = chart
    xname, yname = ds.attrs["x"], ds.attrs["y"]
    assert ds[xname].values[0] == 0.0 and ds[yname].values[1] == 0.0
    phys = ds.physical.values
    assert phys[:, 1:].all() and not phys[:, 0].any()     # c_w = -0.2 only is outside
    X, Y = np.meshgrid(ds[xname].values, ds[yname].values, indexing="ij")
    fixed = {k: v for k, v in CASES[form]["fixed"].items()}
    s = load("reaction_wheel", form=form, allow_unphysical=True, **fixed, **{xname: X, yname: Y})
    assert np.array_equal(inside_region(s), phys)


def test_the_picture_hatches_exactly_the_cells_the_summary_counts_outside(chart):
    import matplotlib.pyplot as plt

    _form, ds = chart

    class Args:
        out = plot = None

    summary = _summary(ds, sleigh.charts.REGIMES, 0.0, Args)
    outside = ~ds.physical.values.astype(bool)
    assert summary["cells"] - summary["physical_cells"] == int(outside.sum()) == 3
    fig = chart_figure(ds)
    try:
        for label, frac in _hatched_fraction(fig, ds).items():
            hatched = frac > 0
            assert np.array_equal(hatched, outside), (label, frac)
            assert np.all(frac[outside] == 1.0), (label, frac)   # the whole cell, not part
    finally:
        plt.close(fig)


def test_cell_edges_are_those_pcolormesh_draws():
    from sleigh.plotting.chart import cell_edges

    assert cell_edges([0.0, 0.2, 0.4]).tolist() == pytest.approx([-0.1, 0.1, 0.3, 0.5])
    assert cell_edges([1.0, 2.0, 4.0]).tolist() == pytest.approx([0.5, 1.5, 3.0, 5.0])
    assert cell_edges([2.0]).tolist() == [1.0, 3.0]
