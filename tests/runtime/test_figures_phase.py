"""The phase-plane figures the reproduction adds to the catalogue of sleigh.plotting.figures:
fig27 (level lines of F+ and F-), Scatt02 (trajectories of ZZ1) and fig42 (level lines of F0),
with parameters outside the physical region eqN (3.4) drawn and marked."""

import pytest

from sleigh.core.system import load
from sleigh.plotting.figures import FIGURES, make_figure, outside_region


@pytest.mark.parametrize("params, outside", [
    ({"alpha": -0.5, "delta": 0.3, "mu": 0.3, "J": 0.25}, True),   # fig42 a)
    ({"alpha": 0.3, "delta": 0.3, "mu": 0.3, "J": 0.25}, False),   # fig42 b)
    ({"alpha": 2.0, "delta": 0.3, "mu": 0.3, "J": 0.25}, True),    # fig42 c)
    ({"alpha": 0.5, "delta": 0.3, "mu": 0.64, "J": 0.25}, False),  # fig22
])
def test_outside_region_is_eqN(params, outside):
    s = load("transverse", allow_unphysical=True, **params)
    a, d, m, J = (params[k] for k in ("alpha", "delta", "mu", "J"))
    assert ((1 - m) * (J - d ** 2) - m * (a - d) ** 2 <= 0) == outside  # eqN (3.4) as printed
    assert outside_region(s) == outside


def test_fig42_marks_the_panels_outside_the_region():
    fig = make_figure("fig42", periods=2)
    titles = [ax.get_title() for ax in fig.axes if ax.get_title()]
    assert len(titles) == 3
    assert ["OUTSIDE" in t for t in titles] == [True, False, True]


@pytest.mark.parametrize("name", ["fig27", "Scatt02"])
def test_level_line_and_trajectory_figures_draw(name, tmp_path):
    assert name in FIGURES
    fig = make_figure(name, periods=2)
    assert fig.axes and all(ax.has_data() for ax in fig.axes if ax.get_title())
    fig.savefig(tmp_path / "f.png")
    assert (tmp_path / "f.png").read_bytes()[:4] == b"\x89PNG"
