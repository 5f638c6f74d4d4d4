"""The reproduction's item ``continuation`` (sleigh/paper/bifurcations.py) at small
settings: fig55's point is born inside the paper's region and escapes below the paper's
threshold, as the simulations on both sides say; the chart's period-1 cells lie inside the
continued band; the window's cascade has the periods the orbits between its flips show."""

import math

import pytest

from sleigh.paper.catalogue import BY_LABEL

SMALL = {"mu_range": (0.06, 0.18), "mu_cells": 3, "alpha_cells": 4, "periods": 40,
         "transient": 0, "scan_cells": 74, "refine_cells": 41, "switch": 2,
         "drift_periods": 200}


@pytest.fixture(scope="module")
def outcome(tmp_path_factory):
    item = BY_LABEL["continuation"]
    settings = item.settings_for(True)
    settings.update(SMALL)
    out = tmp_path_factory.mktemp("continuation")
    return item.compute(settings, out), out


def _numbers(outcome):
    return {n["tex"]: n for n in outcome[0]["numbers"]}


def test_fig55_birth_and_escape_against_the_paper(outcome):
    n = _numbers(outcome)
    J, delta, mu = 0.25, 0.3, 0.1
    born, esc = n[r"\alpha_{LP}"], n[r"\alpha_\infty"]
    assert born["status"] == "agrees" and J / delta < born["measured"] < 0.9
    assert esc["paper"] == pytest.approx((J + mu * (1 - mu)) / delta)
    assert esc["status"] == "differs" and esc["measured"] == pytest.approx(1.05833, abs=1e-4)
    # the orbits fall below the escape and grow above it and on both sides of the paper's
    assert [x for x in outcome[0]["numbers"] if x["tex"] == r"\mathrm{sim}"][0]["status"] == \
        "agrees"


def test_band_and_cascade(outcome):
    n = _numbers(outcome)
    # too few periods here for a cell to converge to the degenerate point: no period-1 cell
    p1 = n[r"N_{\mathrm{p1,in}}/N_{\mathrm{p1}}"]
    assert p1["status"] == "none" or p1["measured"] >= 0.9
    # the escape values at the grid's mu, each from its own one-parameter continuation
    assert n[r"\max|\Delta\alpha_\infty|"]["measured"] < 1e-3
    flips = [n[rf"\alpha_{{PD,{i}}}"]["measured"] for i in (1, 2, 3)]
    assert flips == sorted(flips) and 0.28 < flips[0] < 0.3
    sims = [x for x in outcome[0]["numbers"] if x["tex"] == r"\mathrm{sim}"]
    assert all(x["status"] == "agrees" for x in sims)
    ratio = n[r"\delta_{1}"]["measured"]
    assert math.isfinite(ratio) and abs(ratio - 4.669) < 0.5
    (fig,) = outcome[0]["figures"]
    assert (outcome[1] / fig["file"]).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
