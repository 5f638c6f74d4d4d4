"""``sleigh chart --bifurcations FILE``: the curves of ``sleigh continue --second --out``
drawn over a chart in its own axes (swapped where the continuation's order differs), and a
file that is not such a result, or one of another law, plane or slice, refused before any
work in one line with exit 2 (docs/continuation.md)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from sleigh.analysis.continuation import curves_on, read_result
from sleigh.core.errors import SleighError

from ..runner import run

xr = pytest.importorskip("xarray")

F55 = ["transverse", "-p", "alpha=0.95", "-p", "delta=0.3", "-p", "mu=0.1", "-p", "J=0.25"]
CHART = ["chart", "transverse", "--x", "mu:0.05:0.2:3", "--y", "alpha:0.8:1.1:3", "-p",
         "delta=0.3", "-p", "J=0.25", "--periods", "40", "--transient", "0", "--scheduler",
         "serial"]


@pytest.fixture(scope="module")
def continued(tmp_path_factory):
    """fig55's point continued in alpha, its fold followed in (alpha, mu): a JSON and a
    NetCDF result of sleigh continue."""
    folder = tmp_path_factory.mktemp("continued")
    paths = {}
    for suffix in ("json", "nc"):
        path = folder / f"fold.{suffix}"
        argv = ["continue", *F55, "--param", "alpha:0.5:2", "--point", "0.768,0.0377",
                "--direction", "down", "--max-steps", "40", "--second", "mu:0.01:0.3",
                "--out", str(path)]
        from sleigh.cli import main

        assert main(argv) == 0
        paths[suffix] = path
    return paths


def test_curves_read_and_swapped_into_the_chart_plane(continued):
    a = read_result(continued["json"])
    b = read_result(continued["nc"])
    (curve,) = a["curves"]
    assert curve["kind"] == "fold" and (curve["first"], curve["second"]) == ("alpha", "mu")
    assert np.array_equal(curve["values"], b["curves"][0]["values"])
    drawn = curves_on(a, "transverse", "dimensionless", "mu", "alpha", {"delta": 0.3, "J": 0.25})
    (line,) = [d for d in drawn if not d["point"]]
    assert np.array_equal(line["x"], curve["values"][:, 1])  # the chart's x is mu
    assert np.array_equal(line["y"], curve["values"][:, 0])
    # the branch's fold, at fig55's mu
    (lp,) = [d for d in drawn if d["point"] and d["label"] == "LP"]
    assert lp["x"][0] == pytest.approx(0.1) and 0.85 < lp["y"][0] < 0.95


def test_chart_draws_the_curves(continued, tmp_path, capsys):
    png = tmp_path / "c.png"
    rc, out, err = run(CHART + ["--plot", str(png), "--bifurcations", str(continued["json"])],
                       capsys)
    assert rc == 0, err
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    from sleigh.charts import chart
    from sleigh.plotting.base import pyplot
    from sleigh.plotting.chart import chart_figure

    ds = chart("transverse", x=("mu", 0.05, 0.2, 3), y=("alpha", 0.8, 1.1, 3),
               fixed={"delta": 0.3, "J": 0.25}, y0=(5.0, 0.0), periods=40, transient=0,
               scheduler="serial")
    drawn = curves_on(read_result(continued["json"]), "transverse", "dimensionless", "mu",
                      "alpha", {"delta": 0.3, "J": 0.25})
    fig = chart_figure(ds, bifurcations=drawn)
    (ax,) = [a for a in fig.axes if a.get_label() == "lambda1"]
    (line,) = [d for d in drawn if not d["point"]]
    assert any(np.array_equal(ln.get_xdata(), line["x"]) and np.array_equal(ln.get_ydata(),
               line["y"]) for ln in ax.get_lines())
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "continued: fold (period 1)" in labels and "continued: LP" in labels
    pyplot().close(fig)


def _file(case, src, tmp_path):
    """The file given to --bifurcations in each refused case."""
    data = json.loads(src.read_text())
    if case == "missing":
        return tmp_path / "none.json"
    if case == "garbage":
        text = "{not json"
    elif case == "object":
        text = json.dumps({"form": "dimensionless"})
    elif case == "law":
        text = json.dumps(dict(data, law="classic"))
    elif case == "nan":
        data["curves"][0]["values"][3][0] = "NaN"
        text = json.dumps(data)
    else:
        return src
    path = tmp_path / f"{case}.json"
    path.write_text(text)
    return path


PLANE = ["chart", "transverse", "--x", "J:0.2:0.3:3", "--y", "alpha:0.8:1.1:3", "-p",
         "delta=0.3", "-p", "mu=0.1", "--periods", "40", "--transient", "0", "--scheduler",
         "serial"]


@pytest.mark.parametrize("case,argv,match", [
    ("missing", CHART, "no such file"),
    ("garbage", CHART, "not a result of sleigh continue"),
    ("object", CHART, "field 'law'"),
    ("law", CHART, "a continuation of classic"),
    ("nan", CHART, "curves[0].values"),
    ("slice", [a.replace("delta=0.3", "delta=0.31") for a in CHART], "differs from the chart's delta"),
    ("plane", PLANE, "the chart's axes are (J, alpha)"),
    ("noplot", CHART, "give --plot"),
])
def test_bad_files_refused_before_any_work(case, argv, match, continued, tmp_path, capsys,
                                           monkeypatch):
    path = _file(case, continued["json"], tmp_path)
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    monkeypatch.chdir(out_dir)
    plot = [] if case == "noplot" else ["--plot", str(out_dir / "c.png")]
    rc, out, err = run(list(argv) + plot + ["--out", str(out_dir / "c.nc"),
                                            "--bifurcations", str(path)], capsys)
    assert rc == 2, (out, err)
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    assert "--bifurcations" in err and match in err, err
    assert list(out_dir.iterdir()) == []


def test_read_result_refuses_a_file_of_another_kind(tmp_path):
    path = tmp_path / "x.nc"
    xr.Dataset(attrs={"law": "transverse"}).to_netcdf(path, engine="netcdf4")
    with pytest.raises(SleighError, match="without the attribute 'result'"):
        read_result(path)
