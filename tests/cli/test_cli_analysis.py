"""The analysis commands of the CLI: exit status and one-line errors, --json shapes,
--out files written atomically, --plot pictures."""

import json
import subprocess
import sys

import numpy as np
import pytest

from ..runner import run

FIG22 = ["-p", "alpha=0.5", "-p", "delta=0.3", "-p", "mu=0.64", "-p", "J=0.25"]
BAL = ["-p", "alpha=0.3333", "-p", "delta=0", "-p", "mu=0.25", "-p", "J=0.0625"]
SCATT = ["-p", "alpha=0", "-p", "delta=0.3", "-p", "mu=0.6", "-p", "J=0.7"]
FAST = ["--rtol", "1e-7"]




@pytest.mark.parametrize("argv", [
    ["poincare", "-p", "alpha=x"],
    ["poincare", "-p", "alpha=0.5"],
    ["poincare", *FIG22, "-p", "nu=1"],
    ["poincare", *FIG22, "--plot", "map.jpg"],
    ["poincare", *FIG22, "--out", "map.txt"],
    ["poincare", *FIG22, "--out", "/no/such/folder/map.csv"],
    ["poincare", *FIG22, "--periods", "0"],
    ["poincare", *FIG22, "--y0", "1"],
    ["poincare", *FIG22, "--grid=0:1"],
    ["poincare", *FIG22, "--classify", "--periods", "10"],
    ["poincare", "nosuchlaw", *FIG22],
    ["poincare", *FIG22, "-p", "mu=1.5"],
    ["growth", *BAL, "--component", "W", "--periods", "3"],
    ["growth", *BAL, "--confidence", "abc"],
    ["growth", *BAL, "--windows", "0"],
    ["poincare", *FIG22, "--k", "0", "--find-periodic"],
    ["growth", *BAL, "--method", "euler"],
    ["growth", *BAL, "--steps-per-period", "0"],
    ["growth", "classic", "-p", "m_s=1", "-p", "I_s=0.5", "-p", "d1=0.2", "-p", "d2=0"],
    ["diffusion", *FIG22, "--segments", "3", "--periods", "1", "--transient", "0"],
    ["scattering", "-p", "alpha=0.1", "-p", "delta=0.3", "-p", "mu=0.6", "-p", "J=0.7"],
    ["scattering", *SCATT, "--z1=a:b:c"],
    ["scattering", *SCATT, "--eps", "-1"],
    ["figure", "nope", "--plot", "x.png"],
    ["figure", "fig20"],
    ["figure", "fig20", "--plot", "x.png", "-p", "nu=1"],
])
def test_user_errors_exit_2_with_one_line(argv, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rc, out, err = run(argv, capsys)
    assert rc == 2
    assert len(err.strip().splitlines()) == 1, err
    assert "Traceback" not in err
    assert list(tmp_path.iterdir()) == []  # nothing written on failure


def test_entry_point_error_is_one_line(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "sleigh.cli", "growth", "-p", "alpha=1"],
                          capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1
    assert proc.stderr.startswith("sleigh: error:")


def test_growth_json(capsys):
    rc, out, _ = run(["growth", *BAL, "--y0", "0,0.1", "--periods", "20", "--json"], capsys)
    assert rc == 0
    d = json.loads(out)
    assert isinstance(d["exponent"], float) and d["accelerating"] is True
    assert len(d["interval"]) == 2 and d["interval"][0] <= d["exponent"] <= d["interval"][1]
    assert d["rate"] == pytest.approx(-1 / 9, rel=1e-3)  # <g> for alpha = 0.3333


@pytest.mark.parametrize("method", ["DOP853", "Radau", "cvodes"])
def test_growth_methods_agree(method, capsys):
    """The fixed-step default and the adaptive methods give the same samples (delta = 0:
    no chaos; the map error of either is below 1e-9 a period)."""
    argv = ["growth", *BAL, "--y0", "0,0.1", "--periods", "6", "--json"]
    rc, out, err = run(argv, capsys)
    assert rc == 0, err
    rc, out2, err = run(argv + ["--method", method], capsys)
    assert rc == 0, err
    a, b = json.loads(out), json.loads(out2)
    for k in a["final_state"]:
        assert a["final_state"][k] == pytest.approx(b["final_state"][k], abs=1e-6)


def test_growth_text_out_and_plot(capsys, tmp_path):
    out_file, png = tmp_path / "g.csv", tmp_path / "g.png"
    rc, out, _ = run(["growth", *BAL, "--y0", "0,0.1", "--periods", "10", "--out",
                      str(out_file), "--plot", str(png)], capsys)
    assert rc == 0 and "accelerating: yes" in out
    data = np.genfromtxt(out_file, delimiter=",", names=True)
    assert data.dtype.names == ("tau", "Z1", "Z2") and data.size == 11
    assert png.read_bytes()[:4] == b"\x89PNG"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["g.csv", "g.png"]  # no temporaries


def test_out_replaces_an_existing_file_atomically(capsys, tmp_path):
    target = tmp_path / "m.npz"
    target.write_bytes(b"old")
    rc, _, _ = run(["poincare", *FIG22, "--y0", "0,0.3", "--periods", "3", *FAST,
                    "--out", str(target)], capsys)
    assert rc == 0
    with np.load(target) as z:
        assert z["points"].shape == (4, 1, 2)
    assert [p.name for p in tmp_path.iterdir()] == ["m.npz"]


def test_poincare_classify_json_and_grid(capsys, tmp_path):
    rc, out, _ = run(["poincare", *BAL, "--grid=0:0.5:2,0.1:0.2:2", "--periods", "40",
                      "--transient", "0", "--classify", "--json", "--out",
                      str(tmp_path / "o.csv"), "--plot", str(tmp_path / "o.png")], capsys)
    assert rc == 0
    d = json.loads(out)
    assert len(d["orbits"]) == 4
    assert {o["class"] for o in d["orbits"]} == {"escape"}  # delta = 0, alpha != 0
    data = np.genfromtxt(tmp_path / "o.csv", delimiter=",", names=True)
    assert data.dtype.names == ("orbit", "iterate", "tau", "Z1", "Z2") and data.size == 4 * 41


def test_poincare_find_periodic(capsys):
    rc, out, _ = run(["poincare", *SCATT, "--y0", "0.5,0", "--periods", "2",
                      "--find-periodic", "--json"], capsys)
    assert rc == 0
    pp = json.loads(out)["periodic_points"][0]
    assert pp["converged"] and pp["period"] == 1
    assert sorted(pp["multipliers"]["abs"])[1] == pytest.approx(1.0, abs=1e-8)


def test_diffusion_json(capsys, tmp_path):
    rc, out, _ = run(["diffusion", *FIG22, "--periods", "3", "--segments", "24",
                      "--transient", "5", "--trajectories", "8", "--groups", "4", *FAST,
                      "--json", "--out", str(tmp_path / "d.csv")], capsys)
    assert rc == 0
    d = json.loads(out)
    assert set(d) >= {"D", "D_stderr", "rayleigh_p", "uniform_p", "segments"}
    assert d["segments"] == 24 and d["D"] > 0
    data = np.genfromtxt(tmp_path / "d.csv", delimiter=",", names=True)
    assert data.dtype.names == ("dX", "dY", "r", "theta") and data.size == 24


def test_scattering_json_and_plot(capsys, tmp_path):
    rc, out, _ = run(["scattering", *SCATT, "--z1=-20,-5", "--json", "--plot",
                      str(tmp_path / "s.png")], capsys)
    assert rc == 0
    pts = json.loads(out)["points"]
    assert [p["z1_minus"] for p in pts] == [-20.0, -5.0]
    assert all(p["converged"] and p["z1_plus"] > 0 for p in pts)
    assert (tmp_path / "s.png").exists()
    rc, out, _ = run(["scattering", *SCATT, "--y0=-2,1e-7"], capsys)
    assert rc == 0 and "Delta Z" in out


def test_figure(capsys, tmp_path):
    png = tmp_path / "f.png"
    rc, out, _ = run(["figure", "fig07", "--periods", "2", "--plot", str(png), "--json"], capsys)
    assert rc == 0 and json.loads(out)["figure"] == "fig07"
    assert png.read_bytes()[:4] == b"\x89PNG"
    rc, out, _ = run(["figure", "--list"], capsys)
    assert rc == 0 and "fig55" in out and "Scatt" in out


CLASSIC = ["classic", "-p", "m_s=1", "-p", "I_s=0.5", "-p", "d1=0.2", "-p", "d2=0"]


@pytest.mark.parametrize("command", ["poincare", "growth", "simulate"])
def test_autonomous_law_needs_the_one_period_option(command, capsys):
    """Every command names the same option for the time unit of a law without a period,
    and accepts it."""
    rc, _, err = run([command, *CLASSIC, "--periods", "3"], capsys)
    assert rc == 2 and "--period-length" in err, err
    rc, out, err = run([command, *CLASSIC, "--periods", "3", "--period-length", "1.5",
                        "--json"], capsys)
    assert rc == 0, err
    assert json.loads(out)


def test_poincare_find_periodic_failure_exits_1(capsys):
    """No fixed point (delta = 0, alpha != 0): "not converged", one line, exit status 1,
    and no multipliers printed."""
    rc, out, _ = run(["poincare", *BAL, "--y0", "0,0.1", "--periods", "2", *FAST,
                      "--find-periodic"], capsys)
    assert rc == 1
    lines = [ln for ln in out.splitlines() if "periodic point" in ln]
    assert len(lines) == 1 and "not converged" in lines[0]
    assert "nan" not in out.lower() and "multipliers" not in out
    rc, out, _ = run(["poincare", *BAL, "--y0", "0,0.1", "--periods", "2", *FAST,
                      "--find-periodic", "--json"], capsys)
    assert rc == 1 and json.loads(out)["periodic_points"][0]["converged"] is False


def test_poincare_find_periodic_prints_exact_exponents(capsys):
    rc, out, _ = run(["poincare", *SCATT, "--y0", "0.5,0", "--periods", "2",
                      "--find-periodic"], capsys)
    assert rc == 0 and "exponents log|multiplier|/(k T)" in out and "converged after" in out


def test_poincare_map_says_escaping(capsys):
    """Linear growth far below the threshold is "escaping", not "bounded"."""
    rc, out, _ = run(["poincare", *BAL, "--y0", "0,0.1", "--periods", "40", *FAST], capsys)
    assert rc == 0 and "escaping" in out and "bounded" not in out
    rc, out, _ = run(["poincare", *BAL, "--y0", "0,0.1", "--periods", "40", *FAST, "--json"],
                     capsys)
    assert json.loads(out)["orbits"][0]["fate"] == "escaping"


def test_poincare_classify_reports_grid_points_and_plot_legend(capsys, tmp_path, monkeypatch):
    """With a transient the orbits are reported by their grid points; the plot has a legend
    naming the classes."""
    from sleigh.plotting import analyses

    seen = []
    real = analyses.save_figure

    def keep(fig, path):
        seen.append(sorted(t.get_text() for ax in fig.axes if ax.get_legend()
                           for t in ax.get_legend().get_texts()))
        real(fig, path)

    monkeypatch.setattr(analyses, "save_figure", keep)
    rc, out, _ = run(["poincare", *FIG22, "--grid=0:0.5:2,0.3:0.3:1", "--periods", "40",
                      "--transient", "10", "--classify", *FAST, "--json", "--plot",
                      str(tmp_path / "c.png")], capsys)
    assert rc == 0
    starts = [o["start"] for o in json.loads(out)["orbits"]]
    assert starts == [[0.0, 0.3], [0.5, 0.3]]
    assert len(seen) == 1 and "start" in seen[0]
    classes = {o["class"] for o in json.loads(out)["orbits"]}
    assert classes <= set(seen[0])
    assert (tmp_path / "c.png").exists()


def test_growth_names_the_time_of_a_dimensional_law(capsys):
    rc, out, _ = run(["growth", "--form", "dimensional", "-p", "m_s=1", "-p", "I_s=1",
                      "-p", "d1=-0.05", "-p", "m_p=0.5", "-p", "a=0.1", "-p", "b=0.3",
                      "-p", "Omega=4", "--y0", "0,0.1", "--periods", "30"], capsys)
    assert rc == 0
    assert "|P| ~ t^k" in out and "t^1" in out and "tau" not in out
    assert "windows" in out


def test_growth_says_when_the_exponent_drifts(capsys):
    rc, out, _ = run(["growth", "-p", "alpha=-0.1", "-p", "delta=0.3", "-p", "mu=0.3",
                      "-p", "J=0.25", "--periods", "40", "--rtol", "1e-8", "--json"], capsys)
    assert rc == 0
    d = json.loads(out)
    assert d["converged"] is False and "not converged" in d["convergence"]
    assert d["interval"][0] < d["regression_interval"][0]
