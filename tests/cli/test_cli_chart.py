"""``sleigh chart``: the summary, the picture, refusals before any work (one line, exit 2,
nothing on disk), and a run killed with SIGKILL and resumed, against an uninterrupted run."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from ..runner import run

xr = pytest.importorskip("xarray")
pytest.importorskip("dask.distributed")

REPO = Path(__file__).resolve().parents[2]
BASE = ["chart", "transverse", "--x", "mu:0.2:0.9:6", "--y", "alpha:0.25:2:5", "-p", "delta=0.3",
        "-p", "J=0.25", "--periods", "120", "--transient", "20", "--scheduler", "serial"]


def test_chart_summary_json_and_picture(tmp_path, capsys):
    png, out = tmp_path / "c.png", tmp_path / "c.nc"
    rc, stdout, err = run(BASE + ["--out", str(out), "--plot", str(png), "--json",
                                  "--curve", "(J + mu*(1 - mu))/delta", "--curve", "J/delta",
                                  "--panels", "b:mu=0.64,alpha=0.5"], capsys)
    assert rc == 0, err
    s = json.loads(stdout)
    assert s["cells"] == 30 and sum(s["regimes"].values()) == 30
    ds = xr.load_dataset(out)
    assert s["not_converged"] == int(np.sum(~ds.converged.values.astype(bool)
                                            & (ds.regime.values != 5)))
    assert s["x"] == ["mu", 0.2, 0.9, 6] and s["y0"] == [5.0, 0.0]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert xr.load_dataset(out).sizes["mu"] == 6
    # the same command again: nothing left to compute, the picture redrawn
    png.unlink()
    rc, stdout, err = run(BASE + ["--out", str(out), "--plot", str(png)], capsys)
    assert rc == 0 and png.is_file()
    assert "30 cells" in stdout and "regimes:" in stdout


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize("change, message", [
    (["--x", "foo:0:1:3"], "x: 'foo' is not a parameter of transverse"),
    (["--x", "mu:0.5:0.5:3"], "--x: empty range mu 0.5..0.5"),
    (["--y", "alpha:2:0:3"], "--y: reversed range alpha 2..0"),
    (["--y", "alpha:0:2:0"], "--y: a grid of 0 cells"),
    (["--x", "mu:0:1"], "--x: expected NAME:LO:HI:N"),
    (["-p", "delta=0.3x"], "-p delta: expected a number"),
    (["--out", "{tmp}/no/c.nc"], "does not exist"),
    (["--out", "{tmp}/c.csv"], "expected a path ending in .nc (NetCDF) or .zarr"),
    (["--plot", "{tmp}/c.jpg"], "--plot"),
    (["--scheduler", "tcp://127.0.0.1:{port}"], "scheduler: cannot reach tcp://127.0.0.1:"),
    (["--plot", "{tmp}/c.png", "--curve", "__import__('os')"], "--curve"),
    (["--plot", "{tmp}/c.png", "--curve", "foo*mu"], "unknown name 'foo'"),
    (["--curve", "J/delta"], "--curve: draws on the picture; give --plot"),
    (["--plot", "{tmp}/c.png", "--panels", "mu=0.1"], "--panels 'mu=0.1': expected mu=VALUE,alpha=VALUE"),
    (["--y0", "1,2,3"], "--y0 '1,2,3': expected 2"),
])
def test_bad_input_is_one_line_and_exit_2_before_any_work(tmp_path, capsys, change, message):
    argv = BASE + [a.format(tmp=tmp_path, port=_free_port()) for a in change]
    if change[0] == "--x" or change[0] == "--y":
        i = argv.index(change[0])  # the later one wins in argparse: drop the first
        del argv[i:i + 2]
    rc, stdout, err = run(argv, capsys)
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], err
    assert list(tmp_path.iterdir()) == []


def test_other_arguments_into_a_store_are_refused_by_name(tmp_path, capsys):
    out = tmp_path / "c.zarr"
    assert run(BASE + ["--out", str(out)], capsys)[0] == 0
    argv = BASE + ["--out", str(out), "--transient", "21"]
    rc, _, err = run(argv, capsys)
    assert rc == 2 and "different transient (store: 20, now: 21)" in err
    rc, _, err = run(argv + ["--overwrite"], capsys)
    assert rc == 0
    assert xr.open_zarr(out, consolidated=False).attrs["transient"] == 21


def _done_cells(store: Path) -> int:
    try:
        import zarr

        return int(np.sum(zarr.open_group(str(store), mode="r")["done"][...]))
    except Exception:  # not created yet
        return 0


def test_killed_and_resumed_equals_an_uninterrupted_run(tmp_path):
    import sleigh

    argv = ["chart", "transverse", "--x", "mu:0.2:0.9:32", "--y", "alpha:0.25:2:16",
            "-p", "delta=0.3", "-p", "J=0.25", "--periods", "400", "--transient", "50",
            "--scheduler", "serial", "--block-cells", "64", "--threads-per-worker", "1"]
    out = tmp_path / "c.nc"
    partial = tmp_path / "c.nc.partial.zarr"
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    cmd = [sys.executable, "-m", "sleigh.cli", *argv, "--out", str(out)]
    proc = subprocess.Popen(cmd, env=env, cwd=REPO, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while _done_cells(partial) < 64 and proc.poll() is None and time.time() < deadline:
        time.sleep(0.02)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    done = _done_cells(partial)
    assert 0 < done < 512, f"the kill came too late or too early: {done} of 512 cells done"
    assert not out.exists()
    r = subprocess.run(cmd, env=env, cwd=REPO, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert out.is_file() and not partial.exists()
    resumed = xr.load_dataset(out)
    ref = sleigh.chart("transverse", x=("mu", 0.2, 0.9, 32), y=("alpha", 0.25, 2.0, 16),
                       fixed={"delta": 0.3, "J": 0.25}, y0=(5.0, 0.0), periods=400,
                       transient=50, scheduler="serial")
    for k in ref.data_vars:
        a, b = np.asarray(ref[k].values), np.asarray(resumed[k].values)
        if a.dtype.kind == "f":
            assert np.array_equal(a.view(np.int64), b.view(np.int64)), k
        else:
            assert np.array_equal(a.astype(str) if a.dtype.kind in "OU" else a,
                                  b.astype(str) if b.dtype.kind in "OU" else b), k


def test_a_missing_parameter_is_named_as_the_command_line_spells_it(tmp_path, capsys):
    argv = list(BASE)
    i = argv.index("J=0.25")
    del argv[i - 1:i + 1]  # -p J=0.25
    rc, _, err = run(argv + ["--out", str(tmp_path / "c.nc")], capsys)
    assert rc == 2 and err.strip().endswith("-p: missing parameter(s) J for transverse; give -p J=...")
    assert list(tmp_path.iterdir()) == []
