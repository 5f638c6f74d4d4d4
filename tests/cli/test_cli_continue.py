"""``sleigh continue``: one-line errors with exit 2 and nothing written, --json, --out and
--plot (docs/continuation.md)."""

import json

import pytest

from ..runner import run

RW = ["reaction_wheel", "--form", "dimensional", "-p", "m_s=1.5", "-p", "b=0.03", "-p",
      "I_z=0.00975", "-p", "J_r=0.001", "-p", "A=30", "-p", "c_s=0.85", "-p", "c_w=0.5"]
F55 = ["transverse", "-p", "delta=0.3", "-p", "mu=0.1", "-p", "J=0.25"]


@pytest.mark.parametrize("argv", [
    ["continue", *F55, "--param", "alpha"],
    ["continue", *F55, "--param", "alpha:1:0.5"],
    ["continue", *F55, "--param", "alpha:a:b"],
    ["continue", *F55, "--param", "beta:0:1"],
    ["continue", *F55, "--param", "alpha:0.5:2", "--point", "1,2,3"],
    ["continue", *F55, "--param", "alpha:0.5:2", "--iterate", "0"],
    ["continue", *F55, "--param", "alpha:0.5:2", "--out", "x.txt"],
    ["continue", *F55, "--param", "alpha:0.5:2", "--out", "x\ny.txt"],
    ["continue", *F55, "--param", "alpha:0.5:2", "--plot", "x.jpg"],
    ["continue", *F55, "--param", "alpha:0.5:2", "-p", "alpha=3"],
    ["continue", *F55, "--param", "alpha:0.5:2", "--second", "gamma:0:1"],
    ["continue", "classic", "-p", "m_s=1", "-p", "I_s=0.5", "-p", "d2=0", "--param", "d1:0:1"],
])
def test_user_errors_exit_2_with_one_line(argv, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rc, out, err = run(argv, capsys)
    assert rc == 2, (out, err)
    assert len(err.strip().splitlines()) == 1, err
    assert "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


def test_continue_json_out_and_plot(capsys, tmp_path):
    out, png = tmp_path / "b.json", tmp_path / "b.png"
    rc, text, err = run(["continue", *RW, "--param", "Omega:8:12", "-p", "Omega=10", "--y0",
                         "0,0", "--json", "--out", str(out), "--plot", str(png)], capsys)
    assert rc == 0, err
    d = json.loads(text)
    assert d["parameter"] == "Omega" and d["law"] == "reaction_wheel"
    (b,) = d["branches"]
    assert min(b["values"]) == pytest.approx(8) and max(b["values"]) == pytest.approx(12)
    assert set(b["stability"]) == {"stable"} and max(b["residuals"]) < 1e-8
    assert json.loads(out.read_text())["branches"][0]["values"] == b["values"]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_continue_summary_and_netcdf(capsys, tmp_path):
    xr = pytest.importorskip("xarray")
    out = tmp_path / "b.nc"
    rc, text, err = run(["continue", *RW, "--param", "Omega:9:11", "-p", "Omega=10", "--y0",
                         "0,0", "--out", str(out)], capsys)
    assert rc == 0, err
    assert "branch of period 1" in text and "stopped" in text
    ds = xr.open_dataset(out)
    assert ds.attrs["parameter"] == "Omega" and float(ds["branch0_Omega"].max()) == pytest.approx(11)
    ds.close()
