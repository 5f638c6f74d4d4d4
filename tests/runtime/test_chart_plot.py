"""The picture of a parameter chart (sleigh.plotting.chart), its curves (the whitelisting
parser's numeric evaluator, derive.law.grammar.numeric_expr) and the period-map panels
(sleigh.charts.panels).

The Dataset is built by hand following the chart's contract (docs/architecture.md): a
made-up lambda1 and regimes on a 12 x 10 grid of (mu, alpha) for the transverse law with
delta = 0.3, J = 0.25, so the drawing is tested apart from the computation of charts.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from derive.errors import LawError
from derive.law.grammar import MAX_NODES, numeric_expr, parse_expr
from sleigh.charts.panels import default_starts, inside_region, panel_orbits, parse_cell
from sleigh.core.errors import ParameterError
from sleigh.core.system import load

xr = pytest.importorskip("xarray")
pytest.importorskip("matplotlib")

from sleigh.plotting.chart import chart_axes, chart_figure, parse_curve, plane, region_grid  # noqa: E402

DELTA, J = 0.3, 0.25
REGIMES = ("accelerating", "periodic", "quasi-periodic", "chaotic", "unresolved", "failed")
PNG = b"\x89PNG\r\n\x1a\n"


def _dataset(nx=12, ny=10):
    """A chart Dataset shaped as the chart computation returns it, with made-up values."""
    mu = np.linspace(0.01, 0.99, nx)
    alpha = np.linspace(0.0, 2.0, ny)
    M, A = np.meshgrid(mu, alpha, indexing="ij")
    lam1 = 0.15 * np.sin(6 * M) * np.cos(3 * A) - 0.02
    lam1[0, 0] = np.nan                                   # a failed cell
    spectrum = np.stack([lam1, np.zeros_like(lam1), -0.26 - lam1], axis=-1)
    regime = np.where(lam1 > 0, 3, np.where(lam1 > -0.03, 2, 1)).astype(np.int8)
    regime[A > (J + M * (1 - M)) / DELTA] = 0            # eq33 (4.4): accelerating
    regime[0, 0] = 5
    regime[-1, 0] = 4
    physical = inside_region(load("transverse", allow_unphysical=True, delta=DELTA, J=J, mu=M, alpha=A))
    ds = xr.Dataset(
        {
            "lyapunov": (("mu", "alpha", "exponent"), spectrum),
            "lyapunov_stderr": (("mu", "alpha", "exponent"), np.full(spectrum.shape, 0.01)),
            "regime": (("mu", "alpha"), regime, {"flag_values": np.arange(6, dtype=np.int8),
                                                 "flag_meanings": " ".join(REGIMES)}),
            "period": (("mu", "alpha"), np.where(regime == 1, 1, 0).astype(np.int16)),
            "growth_exponent": (("mu", "alpha"), np.where(regime == 0, 1.0, np.nan)),
            "final_state": (("mu", "alpha", "state"), np.zeros((nx, ny, 2))),
            "physical": (("mu", "alpha"), physical),
            "converged": (("mu", "alpha"), regime != 4),
            "reason": (("mu", "alpha"), np.full((nx, ny), "made up")),
        },
        coords={"mu": mu, "alpha": alpha, "exponent": np.arange(1, 4), "state": ["Z1", "Z2"]},
        attrs={"law": "transverse", "form": "dimensionless", "inputs_digest": "0" * 64,
               "fixed": json.dumps({"delta": DELTA, "J": J}), "y0": [5.0, 0.0], "periods": 1000,
               "transient": 200, "steps": 48, "x": "mu", "y": "alpha", "sleigh_version": "0",
               "time": "tau"},
    )
    return ds


# ---------------------------------------------------------------------- the picture
def _ax(fig, label):
    (ax,) = [a for a in fig.axes if a.get_label() == label]
    return ax


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    import matplotlib.pyplot as plt

    plt.close("all")


def test_the_chart_is_drawn_into_a_png(tmp_path):
    ds = _dataset()
    out = tmp_path / "chart.png"
    fig = chart_figure(ds, curves=["(J + mu*(1 - mu))/delta", "J/delta"], path=str(out))
    data = out.read_bytes()
    assert data.startswith(PNG) and len(data) > 20000
    width, height = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    assert width > 800 and height > 400
    assert not list(tmp_path.glob(".tmp-*"))           # the save is atomic
    lam_ax, reg_ax = _ax(fig, "lambda1"), _ax(fig, "regime")
    assert lam_ax.get_xlabel() == "μ" and lam_ax.get_ylabel() == "α"
    assert reg_ax.get_xlabel() == "μ" and reg_ax.get_ylabel() == "α"
    title = fig._suptitle.get_text()
    assert "transverse" in title and "δ=0.3" in title and "J=0.25" in title
    labels = [t.get_text() for t in lam_ax.get_legend().get_texts()]
    assert "physical region boundary" in labels and "(J + mu*(1 - mu))/delta" in labels
    present = sorted({REGIMES[c] for c in np.unique(ds.regime.values)})
    assert sorted(t.get_text() for t in reg_ax.get_legend().get_texts()) == present


def test_without_the_region_nothing_is_hatched_and_curves_out_of_range_are_said_so():
    fig = chart_figure(_dataset(), region=False)
    assert _ax(fig, "lambda1").get_legend() is None
    assert not [c for c in _ax(fig, "regime").collections if c.get_gid()]
    fig = chart_figure(_dataset(), region=False, curves=["3 + mu", "mu = 2"])
    labels = [t.get_text() for t in _ax(fig, "lambda1").get_legend().get_texts()]
    assert labels == ["3 + mu (not in the plotted range)", "mu = 2 (not in the plotted range)"]


def test_curves_can_be_checked_before_the_chart_is_computed():
    axes = plane("transverse", ("mu", 0.01, 0.99, 50), ("alpha", 0.0, 2.0, 40), {"delta": 0.3, "J": 0.25})
    assert axes.parameters == ("alpha", "delta", "mu", "J") and len(axes.xs) == 50
    assert parse_curve("J/delta", axes).values(axes, 0.5) == pytest.approx(0.25 / 0.3)
    with pytest.raises(ParameterError, match="unknown name 'Jx'"):
        parse_curve("Jx/delta", axes)
    with pytest.raises(ParameterError, match="unknown parameter"):
        plane("transverse", ("mu", 0.1, 0.9, 5), ("alpha", 0.0, 2.0, 4), {"delta": 0.3, "K": 1.0})


# ---------------------------------------------------------------------- the physical region
def _paper_region(mu, alpha):
    """Inside the physical region, from the paper's own statement (left of
    (1 - mu)(J - delta^2) - mu(alpha - delta)^2 = 0) and I_s = J - alpha^2 mu > 0, 0 < mu < 1
    (typed in here as an independent oracle)."""
    return (((1 - mu) * (J - DELTA**2) - mu * (alpha - DELTA) ** 2 > 0)
            & (J - alpha**2 * mu > 0) & (mu > 0) & (mu < 1))


def test_the_region_drawn_is_the_derived_one_and_agrees_with_the_paper():
    axes = chart_axes(_dataset())
    rng = np.random.default_rng(3)
    mu, alpha = rng.uniform(0.01, 0.99, 400), rng.uniform(0.0, 2.0, 400)
    margin, inside = region_grid(axes, mu, alpha)
    assert np.array_equal(inside, _paper_region(mu, alpha))
    assert np.array_equal(margin > 0, inside)
    # cells known inside / outside
    _, pts = region_grid(axes, np.array([0.25, 0.64, 0.1, 0.9, 0.5]), np.array([0.5, 0.5, 0.95, 0.5, 1.5]))
    assert pts.tolist() == [True, True, True, False, False]
    # the module's own region() says the same at the points
    s = load("transverse", allow_unphysical=True, delta=DELTA, J=J, mu=mu, alpha=alpha)
    vals = s.functions.region(s.p)
    assert np.array_equal(np.all(vals > 0, axis=-1), inside)


def test_the_boundary_contour_lies_on_the_paper_curve():
    ds = _dataset()
    fig = chart_figure(ds)
    for label in ("lambda1", "regime"):
        (line,) = [c for c in _ax(fig, label).collections if c.get_gid() == "region boundary"]
    verts = np.concatenate([p.vertices for p in line.get_paths() if len(p.vertices)])
    mu, alpha = verts[:, 0], verts[:, 1]
    # on one of the curves bounding the region: the paper's, I_s = 0, or mu = 0 (the drawn
    # range reaches half a cell below the first cell, mu = 0.01)
    residual = np.min([np.abs((1 - mu) * (J - DELTA**2) - mu * (alpha - DELTA) ** 2),
                       np.abs(J - alpha**2 * mu), np.abs(mu), np.abs(1 - mu)], axis=0)
    assert len(verts) > 50 and np.max(residual) < 2e-3
    on_paper_curve = np.abs((1 - mu) * (J - DELTA**2) - mu * (alpha - DELTA) ** 2) < 2e-3
    assert np.count_nonzero(on_paper_curve) > 0.5 * len(verts)


# ---------------------------------------------------------------------- curves
def test_an_explicit_curve_is_evaluated_as_by_hand():
    axes = chart_axes(_dataset())
    curve = parse_curve("(J + mu*(1 - mu))/delta", axes)
    mu = np.array([0.01, 0.25, 0.64, 0.99])
    assert curve.explicit
    np.testing.assert_allclose(curve.values(axes, mu), (0.25 + mu * (1 - mu)) / 0.3, rtol=1e-15)
    const = parse_curve("J/delta", axes)
    np.testing.assert_allclose(const.values(axes, mu), np.full(4, 0.25 / 0.3))


def test_an_implicit_curve_is_lhs_minus_rhs():
    axes = chart_axes(_dataset())
    curve = parse_curve("(1 - mu)*(J - delta**2) = mu*(alpha - delta)**2", axes)
    mu, alpha = np.array([0.2, 0.7]), np.array([0.4, 1.9])
    assert not curve.explicit
    np.testing.assert_allclose(curve.values(axes, mu, alpha),
                               (1 - mu) * (J - DELTA**2) - mu * (alpha - DELTA) ** 2, rtol=1e-14)
    root = parse_curve("alpha*delta = J + sqrt(mu)*sin(pi/2)", axes)
    np.testing.assert_allclose(root.values(axes, 0.36, 1.0), 0.3 - 0.25 - 0.6, atol=1e-15)


@pytest.mark.parametrize("text, expected", [
    ("(J + foo*(1 - mu))/delta",
     "unknown name 'foo': not a parameter of transverse (its parameters: alpha, delta, mu, J)"),
    ("__import__('os')", "unknown function '__import__'"),
    ("mu.real", "attribute access is not allowed"),
    ("(lambda: 1)()", "lambda is not allowed"),
    ("+".join(["mu"] * (MAX_NODES + 1)), f"too large (at most {MAX_NODES}"),
    ("alpha*2", "write an implicit curve LHS = RHS"),
    ("mu = alpha = J", "one equation LHS = RHS"),
    ("mu**100", "exponent 100.0 is too large"),
])
def test_bad_curves_are_refused_in_one_line(text, expected):
    with pytest.raises(ParameterError) as info:
        parse_curve(text, chart_axes(_dataset()))
    message = str(info.value)
    assert message.startswith("--curve ") and expected in message and "\n" not in message
    assert len(message) < 300


def test_numeric_and_symbolic_parsers_share_the_whitelist():
    import sympy as sp

    names = {"x": sp.Symbol("x"), "y": sp.Symbol("y")}
    for text in ["x**2 - 3*y/(1 + x)", "Abs(x - y) + atan2(y, x)", "-x**-2 + exp(-y) - pi"]:
        expr = parse_expr(text, names, where="t")
        num = numeric_expr(text, names, where="t")
        value = float(expr.subs({names["x"]: 0.7, names["y"]: -1.3}))
        assert num({"x": 0.7, "y": -1.3}) == pytest.approx(value, rel=1e-13)
    for text in ["x.y", "open('f')", "x[0]", "x if y else 1", "(lambda: 1)()", "x < y"]:
        with pytest.raises(LawError) as a:
            parse_expr(text, names, where="t")
        with pytest.raises(LawError) as b:
            numeric_expr(text, names, where="t")
        assert str(a.value) == str(b.value)


# ---------------------------------------------------------------------- panels
def test_cells_are_parsed_and_the_default_starts_lie_on_a_line_through_y0():
    assert parse_cell("alpha=0.5, mu=0.25") == {"alpha": 0.5, "mu": 0.25}
    for bad in ["alpha", "alpha=x", "alpha=0.5,alpha=1", "2a=1", "mu=nan"]:
        with pytest.raises(ParameterError, match="--panels"):
            parse_cell(bad)
    s = default_starts((5.0, 0.0))
    assert s.shape == (11, 2) and np.array_equal(s[-1], [5.0, 0.0]) and np.all(s[:, 1] == 0)
    assert np.allclose(default_starts((0.0, 0.0))[:, 1], 0)


def test_panels_give_orbits_and_tell_chaos_from_convergence():
    ds = _dataset()
    cells = [{"alpha": 0.5, "mu": 0.64}, {"alpha": 0.95, "mu": 0.1}]
    starts = np.array([[0.0, 0.3], [0.0, 1.0], [0.5, 0.0]])
    b, d = panel_orbits(ds, cells, starts=starts, periods=120, transient=200, letters="bd")
    assert b.points.shape == d.points.shape == (121, 3, 2)
    assert (b.label, d.label) == ("(b)", "(d)")
    assert b.physical and d.physical and b.values["delta"] == DELTA and b.values["J"] == J
    assert np.all(np.isfinite(b.points)) and np.all(np.isfinite(d.points))
    # the strange attractor (paper: lambda1 ~ 0.11) keeps its iterates spread; at (d) every
    # orbit tends to the stable point, so the last iterates hardly move
    spread_b = np.std(b.points[-60:], axis=0).mean()
    step_d = np.abs(np.diff(d.points[-60:], axis=0)).max()
    assert spread_b > 0.1 and step_d < 0.01
    # the default starts come from the Dataset's y0
    (a,) = panel_orbits(ds, ["alpha=0.5,mu=0.25"], periods=10, transient=0)
    assert a.points.shape == (11, 11, 2) and np.array_equal(a.starts[-1], [5.0, 0.0])
    assert a.letter == "a"


def test_a_cell_outside_the_physical_region_is_computed_and_titled_so():
    ds = _dataset()
    (p,) = panel_orbits(ds, [{"alpha": 1.5, "mu": 0.9}], starts=[[0.0, 0.3]], periods=5, transient=0)
    assert not p.physical and any("J - alpha**2*mu" in v for v in p.violated)
    fig = chart_figure(ds, panels=[p])
    assert any("outside the physical region" in ax.get_title() for ax in fig.axes)
    with pytest.raises(ParameterError, match="charted parameter"):
        panel_orbits(ds, [{"alpha": 0.5}], starts=[[0.0, 0.3]], periods=5, transient=0)
