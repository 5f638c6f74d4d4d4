"""The parameter chart (sleigh.chart): the cells' statistics against independent numbers, the
identity of results whatever the engine, the number of workers and the block size (an
embedded LocalCluster, and a real ``dask scheduler`` with two ``dask worker`` processes
started here), a worker killed mid-run, and the store (resume, refusals)."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import sleigh
from sleigh.analysis.poincare import find_periodic_point
from sleigh.charts import REGIMES, make_spec
from sleigh.charts.engine import blocks_of, default_block_cells
from sleigh.core.errors import SleighError

xr = pytest.importorskip("xarray")
pytest.importorskip("dask.distributed")

REPO = Path(__file__).resolve().parents[2]
FIXED = {"delta": 0.3, "J": 0.25}
SMALL = dict(x=("mu", 0.2, 0.9, 6), y=("alpha", 0.25, 2.0, 5), fixed=FIXED, y0=(5.0, 0.0),
             periods=160, transient=40)
VARIABLES = ("lyapunov", "lyapunov_stderr", "lambda1", "lambda1_stderr", "divergence_mean",
             "sum_error", "regime", "period", "growth_exponent", "final_state", "physical",
             "converged", "reason")


def same(a, b) -> None:
    """Bitwise equality of every variable of two charts (NaN equal to NaN)."""
    for k in VARIABLES:
        va, vb = np.asarray(a[k].values), np.asarray(b[k].values)
        if va.dtype.kind == "f":
            assert np.array_equal(va, vb, equal_nan=True), k
            assert np.array_equal(va.view(np.int64), vb.view(np.int64)), k  # the bits
        else:
            assert np.array_equal(va.astype(str) if va.dtype.kind in "OU" else va,
                                  vb.astype(str) if vb.dtype.kind in "OU" else vb), k


@pytest.fixture(scope="module")
def serial_small():
    return sleigh.chart("transverse", scheduler="serial", **SMALL)


# ------------------------------------------------------------------ the Dataset
def test_dataset_layout(serial_small):
    ds = serial_small
    assert ds.lambda1.dims == ("mu", "alpha") and ds.sizes["mu"] == 6 and ds.sizes["alpha"] == 5
    assert ds.lyapunov.dims == ("mu", "alpha", "exponent") and ds.sizes["exponent"] == 3
    assert list(ds.state.values) == ["Z1", "Z2"]
    np.testing.assert_allclose(ds.mu.values, np.linspace(0.2, 0.9, 6))
    assert ds.regime.attrs["flag_meanings"].split() == list(REGIMES)
    for key in ("law", "form", "inputs_digest", "fixed", "y0", "periods", "transient",
                "steps", "sleigh_version"):
        assert key in ds.attrs, key
    assert ds.attrs["law"] == "transverse" and ds.attrs["periods"] == 160
    # the physical flag is the derived region, checked against the paper's form of it
    # (the physical region lies left of (1 - mu)(J - delta^2) - mu (alpha - delta)^2 = 0) and
    # I_s = (J - alpha^2 mu)/mu > 0
    mu, al = np.meshgrid(ds.mu.values, ds.alpha.values, indexing="ij")
    paper = ((1 - mu) * (0.25 - 0.09) - mu * (al - 0.3) ** 2 > 0) & (0.25 - al ** 2 * mu > 0)
    assert np.array_equal(ds.physical.values, paper)


def test_cells_sum_rule_and_periodic_points(serial_small):
    """Liouville: the exponents add up to the mean divergence; a cell said to sit on a
    periodic point of period k has one that Newton's method finds from its final state,
    stable, with exponents log|multiplier|/(kT) < 0."""
    ds = serial_small
    ok = ds.regime.values != REGIMES.index("failed")
    assert np.all(np.abs(ds.sum_error.values[ok]) < 1e-6)
    per = ds.period.values
    idx = np.argwhere(per > 0)
    assert len(idx), "no periodic cell in the small chart"
    for i, j in idx[:3]:
        s = sleigh.load("transverse", allow_unphysical=True, mu=float(ds.mu[i]),
                        alpha=float(ds.alpha[j]), **FIXED)
        pp = find_periodic_point(s, ds.final_state.values[i, j], k=int(per[i, j]))
        assert bool(pp.converged) and str(pp.stability) == "stable"


# ------------------------------------------------------------------ statistics
@pytest.fixture(scope="module")
def coarse():
    return sleigh.chart("transverse", x=("mu", 0.2, 1.0, 5), y=("alpha", 0.25, 2.0, 8),
                        fixed=FIXED, y0=(5.0, 0.0), periods=600, transient=100,
                        scheduler="serial")


def test_coarse_chart_regimes(coarse):
    ds = coarse
    code = ds.regime.values
    lam, se = ds.lambda1.values, ds.lambda1_stderr.values
    mu, al = np.meshgrid(ds.mu.values, ds.alpha.values, indexing="ij")
    chaotic = code == REGIMES.index("chaotic")
    assert chaotic.sum() >= 5
    assert np.all(lam[chaotic] > 3 * se[chaotic])
    # eq33 (4.4): acceleration for alpha > (J + mu(1 - mu))/delta (sufficient)
    region = al > (0.25 + mu * (1 - mu)) / 0.3 + 0.05
    assert region.sum() >= 8
    assert np.all(code[region] == REGIMES.index("accelerating"))
    k = ds.growth_exponent.values[region]
    assert np.all((k > 0.1) & (k < 1.0))
    quasi = code == REGIMES.index("quasi-periodic")
    T = 600 * 2 * np.pi
    assert np.all(np.abs(lam[quasi]) <= np.maximum(2.27 * se[quasi], np.log(T) / T))


def test_quasi_periodic_cells_tend_to_zero(coarse):
    """An independent, 4 times longer run of each quasi-periodic cell: its exponent stays
    within the resolution of that run (it is not a slow chaotic orbit)."""
    ds = coarse
    idx = np.argwhere(ds.regime.values == REGIMES.index("quasi-periodic"))
    assert len(idx)
    mu = np.array([float(ds.mu[i]) for i, _ in idx])
    al = np.array([float(ds.alpha[j]) for _, j in idx])
    s = sleigh.load("transverse", allow_unphysical=True, mu=mu, alpha=al, **FIXED)
    r = sleigh.lyapunov_spectrum(s, [5.0, 0.0], periods=2400, transient=100)
    lam = r.extra["state_exponents"][:, 0]
    T = 2400 * 2 * np.pi
    assert np.all(np.abs(lam) <= np.maximum(2.27 * r.extra["state_stderr"][:, 0],
                                            np.log(T) / T))


def test_strange_attractor_cell_against_an_independent_run():
    """The chart's cell (alpha=0.5, mu=0.64) from Z = (5, 0) and the spectrum from fig22's
    start (0, 0.3) are two trajectories on one attractor: lambda1 agrees within the combined
    standard errors (4 sigma), and is the paper's 0.11 to within 0.02."""
    ds = sleigh.chart("transverse", x=("mu", 0.64, 0.64, 1), y=("alpha", 0.5, 0.5, 1),
                      fixed=FIXED, y0=(5.0, 0.0), periods=2000, transient=200,
                      scheduler="serial")
    assert REGIMES[int(ds.regime.values[0, 0])] == "chaotic"
    lam, se = float(ds.lambda1[0, 0]), float(ds.lambda1_stderr[0, 0])
    s = sleigh.load("transverse", alpha=0.5, mu=0.64, **FIXED)
    r = sleigh.lyapunov_spectrum(s, [0.0, 0.3], periods=2000, transient=300)
    assert abs(lam - r.exponents[0]) < 4 * np.hypot(se, r.stderr[0])
    assert abs(lam - 0.11) < 0.02


def test_a_failing_cell_is_labelled_not_a_crash():
    ds = sleigh.chart("transverse", x=("mu", 0.5, 0.6, 2), y=("alpha", 0.5, 0.5, 1),
                      fixed=FIXED, y0=(1e9, 0.0), periods=8, transient=0, scheduler="serial")
    assert np.all(ds.regime.values == REGIMES.index("failed"))
    assert all("blow-up" in str(r) or "NaN" in str(r) for r in ds.reason.values.ravel())
    assert np.all(np.isnan(ds.lambda1.values))


# ------------------------------------------------------------------ identity
def test_block_size_and_local_cluster_give_the_same_bits(serial_small):
    b = sleigh.chart("transverse", scheduler="local", workers=2, block_cells=7, **SMALL)
    same(serial_small, b)
    c = sleigh.chart("transverse", scheduler="serial", block_cells=11, threads_per_worker=1,
                     **SMALL)
    same(serial_small, c)


def test_blocks_cover_only_missing_cells():
    done = np.array([1, 1, 0, 0, 1, 0, 0, 0, 1, 0], dtype=bool)
    assert blocks_of(done, 4) == [(2, 4), (5, 8), (9, 10)]
    assert blocks_of(np.zeros(5, bool), 2) == [(0, 2), (2, 4), (4, 5)]
    assert default_block_cells(40000, 2) == 1024 and default_block_cells(10, 2) == 256


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class RealCluster:
    """A ``dask scheduler`` and ``workers`` ``dask worker`` processes on 127.0.0.1, started
    as subprocesses and stopped by their process ids."""

    def __init__(self, workers: int = 2):
        self.port = _free_port()
        self.address = f"tcp://127.0.0.1:{self.port}"
        env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
        quiet = dict(stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env, cwd=REPO)
        self.scheduler = subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
             "--port", str(self.port), "--no-dashboard"], **quiet)
        self.workers = [subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_worker", self.address, "--nthreads",
             "1", "--no-nanny", "--no-dashboard", "--host", "127.0.0.1"], **quiet)
            for _ in range(workers)]
        from dask.distributed import Client

        deadline = time.time() + 60
        while True:
            try:
                with Client(self.address, timeout="2s") as c:
                    c.wait_for_workers(workers, timeout=60)
                break
            except (OSError, TimeoutError):
                if time.time() > deadline:
                    self.stop()
                    raise

    def stop(self):
        for p in [*self.workers, self.scheduler]:
            if p.poll() is None:
                os.kill(p.pid, signal.SIGTERM)
        for p in [*self.workers, self.scheduler]:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.kill(p.pid, signal.SIGKILL)
                p.wait()


def test_real_scheduler_and_two_worker_processes(serial_small):
    cl = RealCluster(2)
    try:
        b = sleigh.chart("transverse", scheduler=cl.address, block_cells=5, **SMALL)
    finally:
        cl.stop()
    same(serial_small, b)


def test_a_worker_killed_mid_run_is_survived():
    kw = dict(SMALL, x=("mu", 0.2, 0.9, 8), y=("alpha", 0.25, 2.0, 8), periods=300)
    ref = sleigh.chart("transverse", scheduler="serial", **kw)
    cl = RealCluster(2)
    killed = threading.Event()

    def progress(cells):
        if not killed.is_set():
            os.kill(cl.workers[0].pid, signal.SIGKILL)
            killed.set()

    try:
        got = sleigh.chart("transverse", scheduler=cl.address, block_cells=4,
                           progress=progress, **kw)
        assert cl.workers[0].wait(timeout=10) == -signal.SIGKILL
    finally:
        cl.stop()
    assert killed.is_set()
    same(ref, got)


# ------------------------------------------------------------------ the store
def test_resume_into_a_store_computes_only_missing_cells(tmp_path, serial_small):
    out = tmp_path / "c.zarr"
    calls = []
    a = sleigh.chart("transverse", scheduler="serial", out=out, progress=calls.append, **SMALL)
    same(serial_small, a)
    assert sum(calls) == 30
    import zarr

    g = zarr.open_group(str(out), mode="r+")
    done = np.asarray(g["done"][...])
    done[2:4, :] = False  # as if a run had stopped before these rows
    g["done"][...] = done
    calls.clear()
    b = sleigh.chart("transverse", scheduler="serial", out=out, progress=calls.append, **SMALL)
    assert sum(calls) == 10
    same(serial_small, b)


def test_netcdf_store_and_refusals(tmp_path, serial_small):
    out = tmp_path / "c.nc"
    a = sleigh.chart("transverse", scheduler="serial", out=out, **SMALL)
    assert out.is_file() and not (tmp_path / "c.nc.partial.zarr").exists()
    same(serial_small, xr.load_dataset(out))
    same(serial_small, a)
    with pytest.raises(SleighError, match=r"different periods \(store: 160, now: 161\)"):
        sleigh.chart("transverse", scheduler="serial", out=out, **dict(SMALL, periods=161))
    b = sleigh.chart("transverse", scheduler="serial", out=out, overwrite=True,
                     **dict(SMALL, periods=161))
    assert b.attrs["periods"] == 161


@pytest.mark.parametrize("change, message", [
    (dict(x=("foo", 0, 1, 3)), r"x: 'foo' is not a parameter of transverse"),
    (dict(x=("mu", 0.5, 0.5, 3)), r"x: empty range mu 0.5..0.5"),
    (dict(y=("alpha", 2, 0, 3)), r"y: reversed range alpha 2..0"),
    (dict(y=("alpha", 0, 2, 0)), r"y: a grid of 0 cells"),
    (dict(y=("mu", 0, 1, 3)), r"y: the two axes must be different"),
    (dict(fixed={"delta": 0.3}), r"fixed: missing parameter\(s\) J"),
    (dict(fixed=dict(FIXED, mu=0.5)), r"fixed: mu is charted"),
    (dict(y0=(1.0,)), r"y0: expected 2 finite numbers"),
    (dict(periods=1), r"periods: expected at least 2"),
])
def test_bad_arguments_are_refused_before_any_work(change, message):
    with pytest.raises(SleighError, match=message):
        sleigh.chart("transverse", scheduler="serial", **dict(SMALL, **change))


def test_bad_output_and_scheduler_are_refused(tmp_path):
    with pytest.raises(SleighError, match=r"out: .*expected a path ending in .nc"):
        sleigh.chart("transverse", out=tmp_path / "c.txt", **SMALL)
    with pytest.raises(SleighError, match=r"out: .*does not exist"):
        sleigh.chart("transverse", out=tmp_path / "no" / "c.nc", **SMALL)
    with pytest.raises(SleighError, match=r"scheduler: cannot reach tcp://127.0.0.1:\d+"):
        sleigh.chart("transverse", scheduler=f"tcp://127.0.0.1:{_free_port()}", **SMALL)
    with pytest.raises(SleighError, match=r"scheduler: expected serial, local"):
        sleigh.chart("transverse", scheduler="nowhere", **SMALL)
    assert list(tmp_path.iterdir()) == []


def test_spec_records_what_the_result_depends_on():
    a = make_spec("transverse", **SMALL, steps=48).arguments()
    b = make_spec(sleigh.load("transverse", alpha=0.1, mu=0.3, **FIXED), x=SMALL["x"],
                  y=SMALL["y"], y0=SMALL["y0"], periods=160, transient=40, steps=48).arguments()
    assert a == b  # a System's values fill `fixed`; the axes replace its own
    assert "block_cells" not in a and "workers" not in a
