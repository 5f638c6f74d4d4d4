"""``sleigh optimize gait``: the summary and its JSON against the API, the data and the
picture, and the refusals (one line: exit 2 for bad input, exit 1 for an optimisation IPOPT
did not accept, nothing on disk)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ..runner import run

FIXED = ["-p", "m_s=1.5", "-p", "I_z=0.00975", "-p", "J_r=0.001", "-p", "Omega=10",
         "-p", "c_s=0.85", "-p", "c_w=0.5"]
BASE = ["optimize", "gait", "reaction_wheel", "--vary", "b:0.005:0.05,A:20:45", *FIXED]


def test_gait_json_data_and_picture(tmp_path, capsys):
    out, png = tmp_path / "g.csv", tmp_path / "g.png"
    rc, stdout, err = run(BASE + ["--json", "--out", str(out), "--plot", str(png)], capsys)
    assert rc == 0, err
    r = json.loads(stdout)
    assert r["status"] == "solve succeeded" and r["objective"] == "mean-speed"
    assert r["optimum"]["A"] == pytest.approx(45.0, abs=1e-6)
    assert 0.005 < r["optimum"]["b"] < 0.05
    assert r["resimulated"] == pytest.approx(r["value"], rel=1e-6)
    assert set(r["sensitivity"]) == {"b", "A"} and r["sensitivity"]["A"] > 0
    data = np.genfromtxt(out, delimiter=",", names=True)
    assert np.mean(data["v1"][:-1]) == pytest.approx(r["resimulated"], rel=1e-12)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_gait_summary_text(capsys):
    rc, stdout, err = run(BASE, capsys)
    assert rc == 0, err
    assert "IPOPT: solve succeeded" in stdout and "active: A = 45 (upper bound)" in stdout


@pytest.mark.parametrize("args, message", [
    (["optimize", "gait", "transverse", "--vary", "alpha:0.2:0.8", "-p", "delta=0.3",
      "-p", "mu=0.64", "-p", "J=0.25"],
     "mean-speed needs a dissipative law: transverse has no [dissipation]"),
    (["optimize", "gait", "reaction_wheel", "--vary", "b:0.05:0.01", *FIXED, "-p", "A=45"],
     "--vary b: expected finite LO < HI"),
    (["optimize", "gait", "reaction_wheel", "--vary", "b", *FIXED, "-p", "A=45"],
     "--vary 'b': expected NAME:LO:HI"),
    (BASE + ["--objective", "speed"], "invalid choice"),
    (BASE + ["--out", "g.txt"], "expected a file name ending in .csv or .npz"),
])
def test_refusals_exit_2(args, message, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rc, stdout, err = run(args, capsys)
    assert rc == 2
    assert message in err and len(err.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []


def test_infeasible_exit_1(capsys, tmp_path):
    out = tmp_path / "g.csv"
    rc, stdout, err = run(["optimize", "gait", "reaction_wheel", "--vary", "b:0.01:0.05", *FIXED,
                           "-p", "A=45", "--limit", "omega=0.001", "--out", str(out)], capsys)
    assert rc == 1
    assert "no optimum reported" in err and len(err.strip().splitlines()) == 1
    assert stdout == "" and not out.exists()
