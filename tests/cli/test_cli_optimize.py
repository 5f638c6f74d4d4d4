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
    assert r["optimality"] == "optimal (second-order condition holds)" and r["optimal"]
    assert len(r["values"]) == 4 and r["second_order"]["free"] == ["b"]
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
    assert "optimal gait" in stdout and "optimal (second-order condition holds)" in stdout
    assert "4 starts, 4 solved" in stdout


@pytest.mark.parametrize("args, message", [
    (["optimize", "gait", "transverse", "--vary", "alpha:0.2:0.8", "-p", "delta=0.3",
      "-p", "mu=0.64", "-p", "J=0.25"],
     "mean-speed needs a stable limit cycle of the speed: transverse has no [dissipation]"),
    (BASE + ["--starts", "0"], "--starts"),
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


SLIDER = ["-p", "m_s=1", "-p", "I_s=0.1", "-p", "d1=0", "-p", "m_p=0.25", "-p", "a=0.3",
          "-p", "Omega=6.283185307179586"]
STEER = ["optimize", "steer", "slider", "--vary", "h:-0.3:0.3,b:-0.3:0.3", *SLIDER,
         "--from", "v1=1,omega=0.5", "--to", "4,2.7,0.97", "--end", "omega=0", "--periods", "6"]


def test_steer_json_data_and_picture(tmp_path, capsys):
    out, png = tmp_path / "s.csv", tmp_path / "s.png"
    rc, stdout, err = run(STEER + ["--json", "--out", str(out), "--plot", str(png)], capsys)
    assert rc == 0, err
    r = json.loads(stdout)
    assert r["status"] == "solve succeeded" and len(r["schedule"]) == 6
    assert r["miss"] < 1e-6 and abs(r["end_velocities"]["omega"]) < 1e-6
    assert r["resimulated_effort"] == pytest.approx(r["effort"], rel=1e-6)
    data = np.genfromtxt(out, delimiter=",", names=True)
    assert (data["x"][-1], data["y"][-1], data["phi"][-1]) == pytest.approx((4, 2.7, 0.97),
                                                                            abs=1e-6)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_steer_summary_text(capsys):
    rc, stdout, err = run(STEER[:-2] + ["--periods", "6"], capsys)
    assert rc == 0, err
    assert "least-effort manoeuvre in 6 period(s)" in stdout and "IPOPT: solve succeeded" in stdout
    assert len([ln for ln in stdout.splitlines() if ln.strip()[:1].isdigit()]) == 6


@pytest.mark.parametrize("change, message", [
    (["--to", "4,2.7"], "--to '4,2.7': expected X,Y,PHI"),
    (["--to", "4,north,1"], "--to y: expected a number or *"),
    (["--end", "speed=1"], "end speed: expected one of v1, omega, curvature"),
    (["--from", "v1=1,spin=2"], "from spin: expected v1 and omega"),
    (["--limit", "slider.torque=3"], "limits slider.torque: expected one of"),
    (["--vary", "h:0.3:-0.3"], "--vary h: expected finite LO < HI"),
])
def test_steer_bad_input_exit_2(change, message, capsys, tmp_path):
    args = list(STEER)
    key = change[0]
    if key in args:
        i = args.index(key)
        args[i:i + 2] = change
    else:
        args += change
    rc, _, err = run(args + ["--out", str(tmp_path / "s.csv")], capsys)
    assert rc == 2
    assert message in err and len(err.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []


def test_steer_unreachable_exit_1(capsys, tmp_path):
    out = tmp_path / "s.csv"
    rc, stdout, err = run(["optimize", "steer", "slider", "--vary", "h:-0.01:0.01,b:-0.01:0.01",
                           *SLIDER, "--to", "0,3,3", "--periods", "2", "--out", str(out)], capsys)
    assert rc == 1
    assert "no schedule reported" in err and len(err.strip().splitlines()) == 1
    assert stdout == "" and not out.exists()
