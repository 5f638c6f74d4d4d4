"""``sleigh simulate`` and ``sleigh lyapunov``: summaries, --json, --out, --plot, errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ..runner import run

FIG22 = ["-p", "alpha=0.5", "-p", "delta=0.3", "-p", "mu=0.64", "-p", "J=0.25"]




def test_simulate_summary(capsys):
    rc, out, err = run(["simulate", *FIG22, "--y0", "0,0.3", "--periods", "3"], capsys)
    assert rc == 0, err
    assert "status: ok" in out
    assert "final state" in out and "Z1 = " in out and "Z2 = " in out
    assert "max |Z1|" in out
    assert "phi = " in out and "X = " in out


@pytest.mark.parametrize("method", ["DOP853", "cvodes", "rk8"])
def test_simulate_json_methods_agree(method, capsys):
    rc, out, err = run(["simulate", *FIG22, "--periods", "2", "--json", "--method", method],
                       capsys)
    assert rc == 0, err
    d = json.loads(out)
    assert d["status"] == "ok" and d["law"] == "transverse"
    assert set(d["final_state"]) == {"Z1", "Z2"}
    assert set(d["final_configuration"]) == {"phi", "X", "Y"}
    assert d["t_end"] == pytest.approx(4 * np.pi)
    # the same final state from every method (two periods: chaos has not amplified much)
    rc, out_ref, _ = run(["simulate", *FIG22, "--periods", "2", "--json"], capsys)
    ref = json.loads(out_ref)["final_state"]
    for k in ref:
        assert d["final_state"][k] == pytest.approx(ref[k], abs=1e-7)


def test_simulate_out_and_plot(tmp_path, capsys):
    csv, npz, png = tmp_path / "s.csv", tmp_path / "s.npz", tmp_path / "s.png"
    rc, _, err = run(["simulate", *FIG22, "--periods", "2", "--out", str(csv),
                      "--plot", str(png)], capsys)
    assert rc == 0, err
    data = np.genfromtxt(csv, delimiter=",", names=True)
    assert data.dtype.names == ("tau", "Z1", "Z2", "phi", "X", "Y")
    assert data.shape == (65,)
    assert png.stat().st_size > 1000
    rc, _, err = run(["simulate", *FIG22, "--periods", "1", "--out", str(npz)], capsys)
    assert rc == 0, err
    with np.load(npz) as z:
        assert z["Z1"].shape == (33,)


def test_simulate_reports_blowup(capsys):
    rc, out, err = run(["simulate", "-p", "alpha=-0.1", "-p", "delta=0.3", "-p", "mu=0.3",
                        "-p", "J=0.25", "--y0", "0,0", "--periods", "20", "--blowup", "1",
                        "--json"], capsys)
    assert rc == 0, err
    d = json.loads(out)
    assert d["status"] == "blowup" and "blow-up" in d["message"]
    assert d["t_end"] < 20 * 2 * np.pi


def test_lyapunov_json(capsys):
    rc, out, err = run(["lyapunov", *FIG22, "--y0", "0,0.3", "--periods", "200",
                        "--transient", "20", "--json"], capsys)
    assert rc == 0, err
    d = json.loads(out)
    assert len(d["exponents"]) == 3 and len(d["stderr"]) == 3
    assert isinstance(d["divergence_mean"], float)
    assert d["exponents"][0] > 0.05 and d["exponents"][1] == 0.0 and d["exponents"][2] < -0.1
    assert sum(d["exponents"]) == pytest.approx(d["divergence_mean"], rel=1e-6)
    assert d["status"] == "ok"


def test_lyapunov_summary_out_plot(tmp_path, capsys):
    csv, png = tmp_path / "l.csv", tmp_path / "l.png"
    rc, out, err = run(["lyapunov", *FIG22, "--periods", "40", "--transient", "5",
                        "--blocks", "4", "--backend", "numpy", "--steps-per-period", "24",
                        "--out", str(csv), "--plot", str(png)], capsys)
    assert rc == 0, err
    assert "lambda1 = " in out and "(time direction, exact)" in out and "<div>" in out
    data = np.genfromtxt(csv, delimiter=",", names=True)
    assert data.dtype.names == ("block", "lambda1", "lambda2", "lambda3") and data.shape == (4,)
    assert png.stat().st_size > 1000


def test_lyapunov_short_run_without_blocks(capsys):
    """--periods 2 without --blocks: two blocks, no complaint about --blocks."""
    rc, out, err = run(["lyapunov", *FIG22, "--periods", "2", "--transient", "1", "--json"],
                       capsys)
    assert rc == 0, err
    assert json.loads(out)["blocks"] == 2


@pytest.mark.parametrize("argv", [
    ["simulate", "-p", "alpha=x"],
    ["simulate", *FIG22, "-p", "nu=1"],
    ["simulate", "-p", "alpha=0.5"],
    ["simulate", *FIG22, "-p", "mu=1.5"],
    ["simulate", *FIG22, "--y0", "1"],
    ["simulate", *FIG22, "--periods", "0"],
    ["simulate", *FIG22, "--plot", "x.jpg"],
    ["simulate", *FIG22, "--out", "x.txt"],
    ["simulate", *FIG22, "--rtol", "-1"],
    ["simulate", "classic", "-p", "m_s=1", "-p", "I_s=1", "-p", "d1=0.1", "-p", "d2=0"],
    ["lyapunov", "-p", "mu"],
    ["lyapunov", *FIG22, "--blocks", "50", "--periods", "10"],
    ["lyapunov", *FIG22, "--transient", "-3"],
    ["lyapunov", *FIG22, "--find-periodic", "--k", "0"],
    ["lyapunov", "nosuchlaw", *FIG22],
])
def test_user_errors_exit_2_with_one_line(argv, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rc, out, err = run(argv, capsys)
    assert rc == 2
    assert len(err.strip().splitlines()) == 1, err
    assert "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


FIG55 = ["-p", "alpha=0.95", "-p", "delta=0.3", "-p", "mu=0.1", "-p", "J=0.25"]


def test_lyapunov_not_converged_text_and_json(capsys):
    """fig55 from (0, 1) creeps onto a fixed point: the spectrum is "not converged" in the
    text and in --json, and --find-periodic gives the exact exponents from the multipliers."""
    argv = ["lyapunov", *FIG55, "--y0", "0,1", "--periods", "300", "--transient", "50"]
    rc, out, err = run([*argv, "--find-periodic"], capsys)
    assert rc == 0, err
    assert "status: not converged" in out and "transient" in out
    assert "(not converged: block estimates drift" in out
    assert "exponents log|multiplier|/(k T)" in out and "-0.00102" in out
    rc, out, err = run([*argv, "--json"], capsys)
    d = json.loads(out)
    assert d["status"] == "not converged" and d["converged"] is False
    assert "--find-periodic" in d["message"]


def test_lyapunov_find_periodic_failure_exits_1(capsys):
    rc, out, err = run(["lyapunov", "-p", "alpha=0.3333", "-p", "delta=0", "-p", "mu=0.25",
                        "-p", "J=0.0625", "--y0", "0,0.1", "--periods", "20", "--transient",
                        "0", "--find-periodic"], capsys)
    assert rc == 1, err
    assert "not converged after" in out
