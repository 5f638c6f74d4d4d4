"""Limits before work (DESIGN.md, "Trust"), the scheduler rules ("Runtime") and a terminal
kept clean of a law's text.

- The memory a chart, a spectrum, sampled trajectories or a time series will need is
  estimated before any work and refused over the limit (``SLEIGH_MEMORY_LIMIT``, else half
  the available memory) in one line with the estimate and what to lower: a
  ``ParameterError`` from the API, exit 2 from the CLI; normal runs are not refused.
- ``--scheduler`` is parsed before use (``tcp://HOST:PORT`` only; ``tls://``, ``inproc://``
  and the rest refused), a connection failure is one line, ``DASK_SCHEDULER_ADDRESS`` is read
  only when ``--scheduler dask`` names it, the embedded LocalCluster is made explicitly on
  127.0.0.1, and the run says which scheduler it uses. Nothing here connects anywhere but
  127.0.0.1.
- ``sleigh laws`` writes control characters of a summary as escapes.

The refusals of runs far too large for any machine are run in a child process with its
address space capped, so that where a refusal is missing the test fails on a MemoryError
instead of running for days.
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import sleigh
from sleigh.core.errors import ParameterError, SleighError

from ..runner import run

REPO = Path(__file__).resolve().parents[2]
PARAMS = ["-p", "alpha=0.5", "-p", "delta=0.3", "-p", "mu=0.64", "-p", "J=0.25"]
CHART = ["chart", "transverse", "--x", "mu:0.2:0.9:2", "--y", "alpha:0.25:2:2", "-p",
         "delta=0.3", "-p", "J=0.25", "--periods", "8", "--transient", "0"]
FIXED = {"delta": 0.3, "J": 0.25}
CAP = 6 * 2**30  # address space of the child processes
ENV = "SLEIGH_MEMORY_LIMIT"


def _capped():
    resource.setrlimit(resource.RLIMIT_AS, (CAP, CAP))


def _sleigh(argv, limit="1GiB", **env):
    """``sleigh ARGV`` in a child process with its address space capped (exit status,
    stdout, stderr)."""
    e = dict(os.environ, **env)
    e.pop("DASK_SCHEDULER_ADDRESS", None)
    if limit is not None:
        e[ENV] = limit
    p = subprocess.run([sys.executable, "-m", "sleigh.cli", *argv], capture_output=True,
                       text=True, env=e, cwd=REPO, timeout=300, preexec_fn=_capped)
    return p.returncode, p.stdout, p.stderr


@pytest.fixture
def capped():
    """This process's address space capped at what it maps now plus 2 GiB (the soft limit,
    restored after), so that a refusal that is missing fails on a MemoryError instead of
    filling the machine."""
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    with open("/proc/self/status") as f:
        vm = next(int(line.split()[1]) * 1024 for line in f if line.startswith("VmSize:"))
    cap = vm + 2 * 2**30
    if hard != resource.RLIM_INFINITY:
        cap = min(cap, hard)
    resource.setrlimit(resource.RLIMIT_AS, (cap, hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


def _one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


# ---------------------------------------------------------------------- the limit itself
@pytest.mark.parametrize("text, value", [("8GiB", 8 * 2**30), ("512 MiB", 512 * 2**20),
                                         ("2GB", 2 * 10**9), ("1.5e9", 1_500_000_000),
                                         ("4096", 4096), ("1tib", 2**40)])
def test_sizes_are_read_with_their_units(text, value):
    from sleigh.core import limits

    assert limits.parse_size(text) == value


@pytest.mark.parametrize("text", ["lots", "8 GiBs", "-1GiB", "0", "nan", "1e999GiB"])
def test_a_bad_limit_is_one_line(text, monkeypatch):
    from sleigh.core import limits

    monkeypatch.setenv(ENV, text)
    with pytest.raises(SleighError, match=ENV):
        limits.memory_limit()


def test_the_default_limit_is_a_share_of_the_available_memory(monkeypatch):
    from sleigh.core import limits

    monkeypatch.delenv(ENV, raising=False)
    avail = limits.available_memory()
    assert avail is not None and avail > 0
    limit, source = limits.memory_limit()
    assert 0.2 * avail < limit <= avail and ENV in source
    monkeypatch.setenv(ENV, "3GiB")
    assert limits.memory_limit() == (3 * 2**30, f"{ENV}=3GiB")
    assert limits.fmt_bytes(8 * 10**9) == "7.45 GiB"


# ---------------------------------------------------------------------- the API refuses
def test_a_huge_chart_is_refused_by_the_api_before_any_work(capped, monkeypatch, tmp_path):
    monkeypatch.setenv(ENV, "1GiB")
    with pytest.raises(ParameterError) as exc:
        sleigh.chart("transverse", x=("mu", 0.01, 0.99, 30000), y=("alpha", 0.0, 2.0, 30000),
                     fixed=FIXED, y0=(5.0, 0.0), scheduler="serial", out=tmp_path / "c.nc")
    text = str(exc.value)
    assert "\n" not in text and "30000 x 30000 cells" in text and "GiB" in text
    assert "lower" in text and ENV in text
    assert list(tmp_path.iterdir()) == []                 # nothing was written


def test_spectra_and_charts_need_no_memory_per_period():
    """A spectrum over many periods counts its blocks' lengths instead of listing the
    periods (it once made an index array of 8 bytes a period: 7.45 GiB at 10**9)."""
    from sleigh.analysis.lyapunov import memory_estimate as spectrum
    from sleigh.analysis.stats import block_sizes
    from sleigh.charts.grid import memory_estimate as chart

    for n, k in ((10, 3), (1200, 32), (7, 7), (5, 8), (10**6 + 3, 32)):
        assert block_sizes(n, k) == [len(b) for b in np.array_split(np.arange(n), k)]
    assert sum(block_sizes(10**12, 32)) == 10**12
    assert spectrum(1, 2, 10**12, 32, True) == spectrum(1, 2, 100, 32, True) < 2**20
    assert chart(4, 2, 10**12, 32) == chart(4, 2, 100, 32) < 2**24


@pytest.mark.parametrize("limit", [None, "1GiB"])
def test_normal_charts_are_not_refused(monkeypatch, limit):
    from sleigh.charts import make_spec
    from sleigh.charts.grid import memory_estimate

    if limit is None:
        monkeypatch.delenv(ENV, raising=False)
    else:
        monkeypatch.setenv(ENV, limit)
    spec = make_spec("transverse", x=("mu", 0.01, 0.99, 200), y=("alpha", 0.0, 2.0, 200),
                     fixed=FIXED, y0=(5.0, 0.0), periods=1200, transient=200, steps=48)
    assert spec.cells == 40000
    assert memory_estimate(40000, 2, 1200, spec.blocks) < 200 * 2**20


def test_the_estimate_of_a_cell_covers_what_the_cells_allocate():
    from sleigh.charts import cells, grid

    assert grid._REASON_WIDTH == cells.REASON_WIDTH and grid._CHUNK == cells.CHUNK
    spec = sleigh.charts.make_spec("transverse", x=("mu", 0.1, 0.9, 2), y=("alpha", 0, 2, 2),
                                   fixed=FIXED, y0=(5.0, 0.0), periods=8, transient=0,
                                   steps=48)
    one = sum(v.nbytes for v in cells.empty(spec, 1).values()) + 1   # and its done mark
    assert grid.cell_bytes(2) >= one


def test_sampled_runs_and_time_series_are_refused_by_the_api(capped, monkeypatch):
    from sleigh.analysis.growth import fit_growth

    monkeypatch.setenv(ENV, "1GiB")
    s = sleigh.load("transverse", alpha=0.5, delta=0.3, mu=0.64, J=0.25)
    with pytest.raises(ParameterError, match=r"10000000000 periods x 1 samples .* lower"):
        fit_growth(s, [0.0, 0.3], periods=10**10)
    with pytest.raises(ParameterError, match=r"ensemble: .* need about .* lower"):
        sleigh.solve_ensemble(s, [0.0, 0.3], (0.0, 1e10 * s.period), steps=10**11,
                              save_every=1)
    grid = np.linspace(0.0, 1.0, 10**7)
    with pytest.raises(ParameterError, match=r"solve: 10000000 output times .* \(t_eval\)"):
        sleigh.solve(s, [0.0, 0.3], (0.0, 1.0), t_eval=grid, configuration=True)
    with pytest.raises(ParameterError, match=r"solve_casadi: 10000000 output times"):
        sleigh.solve_casadi(s, [[0.0, 0.3]] * 4, grid)


# ---------------------------------------------------------------------- the CLI refuses
@pytest.mark.parametrize("argv, what, lower", [
    (["growth", *PARAMS, "--periods", "1000000000"], "1000000000 periods x 1 samples",
     "lower periods"),
    (["simulate", *PARAMS, "--periods", "1000000000"],
     "simulate: 1000000000 periods x 32 samples a period (32000000001 samples)",
     "lower --periods or --samples-per-period"),
    (["simulate", *PARAMS, "--periods", "1000000000", "--method", "rk8"], "simulate: ",
     "lower --periods"),
    (CHART[:3] + ["mu:0.01:0.99:3000", "--y", "alpha:0:2:3000"] + CHART[6:]
     + ["--scheduler", "serial"], "chart: 3000 x 3000 cells", "lower N of --x and --y"),
])
def test_the_cli_refuses_in_one_line_with_the_estimate(argv, what, lower):
    rc, out, err = _sleigh(argv)
    line = _one_line(err)
    assert rc == 2 and out == ""
    assert what in line and "need about" in line and lower in line
    assert "SLEIGH_MEMORY_LIMIT=1GiB" in line


def test_normal_runs_are_not_refused_under_a_small_limit(capsys, monkeypatch):
    monkeypatch.setenv(ENV, "64MiB")
    rc, out, err = run(["simulate", *PARAMS, "--periods", "20", "--json"], capsys)
    assert rc == 0, err
    assert json.loads(out)["samples"] == 20 * 32 + 1
    rc, out, err = run(["lyapunov", *PARAMS, "--periods", "50", "--transient", "10",
                        "--json"], capsys)
    assert rc == 0, err


def test_a_bad_limit_variable_is_one_line_from_the_cli(capsys, monkeypatch):
    monkeypatch.setenv(ENV, "lots")
    rc, out, err = run(["simulate", *PARAMS, "--periods", "2"], capsys)
    assert rc == 2 and "SLEIGH_MEMORY_LIMIT='lots': expected a memory size" in _one_line(err)


# ---------------------------------------------------------------------- the scheduler
@pytest.mark.parametrize("address, message", [
    ("foo://x", "protocol foo:// is not supported"),
    ("tcp://", "no port"),
    ("tcp://[::1", "an IPv6 address is written [ADDRESS]:PORT"),
    ("inproc://x", "protocol inproc:// is not supported"),
    ("tls://127.0.0.1:1", "tls:// is not supported"),
    ("tcp://127.0.0.1:99999", "port '99999': expected a whole number from 1 to 65535"),
    ("tcp://127.0.0.1:0", "port '0'"),
    ("tcp://127.0.0.1", "no port"),
    ("tcp://::1:8786", "an IPv6 address is written tcp://[ADDRESS]:PORT"),
    ("tcp://[zz::1]:8786", "'zz::1' is not an IPv6 address"),
    ("tcp://999.0.0.1:8786", "'999.0.0.1' is not a host name"),
    ("tcp://127.0.0.1 :8786", "'127.0.0.1 ' is not a host name"),
    ("tcp://user@127.0.0.1:8786", "'user@127.0.0.1' is not a host name"),
    ("tcp://127.0.0.1:8786/x", "port '8786/x'"),
    ("127.0.0.1:8786", "expected serial, local, dask"),
    ("env", "expected serial, local, dask"),
])
def test_a_malformed_scheduler_is_one_line_before_any_work(address, message, capsys):
    import time

    t0 = time.perf_counter()
    rc, out, err = run(CHART + ["--scheduler", address], capsys)
    line = _one_line(err)
    assert rc == 2 and line.startswith("sleigh: error: scheduler: ") and message in line, line
    assert time.perf_counter() - t0 < 4.0                # no connection was tried


@pytest.mark.parametrize("address, normal", [
    ("tcp://LocalHost:8786", "tcp://localhost:8786"), ("tcp://[::1]:8786", "tcp://[::1]:8786"),
    ("tcp://10.1.2.3:1", "tcp://10.1.2.3:1"), ("TCP://node-7.cluster.example:65535",
                                               "tcp://node-7.cluster.example:65535"),
    ("serial", "serial"), ("local", "local"),
])
def test_good_addresses_are_normalised(address, normal):
    from sleigh.charts.engine import scheduler_of

    assert scheduler_of(address) == normal


def test_the_dask_variable_is_used_only_when_named(monkeypatch):
    import dask

    from sleigh.charts.engine import scheduler_of

    monkeypatch.setenv("DASK_SCHEDULER_ADDRESS", "tcp://192.0.2.7:8786")
    dask.config.refresh()
    try:
        assert dask.config.get("scheduler-address") == "tcp://192.0.2.7:8786"
        assert scheduler_of(None) == "local"
        assert scheduler_of("dask") == "tcp://192.0.2.7:8786"
        monkeypatch.setenv("DASK_SCHEDULER_ADDRESS", "inproc://x")
        dask.config.refresh()
        with pytest.raises(SleighError, match=r"scheduler: dask \(DASK_SCHEDULER_ADDRESS\): "
                                              r"'inproc://x': protocol inproc://"):
            scheduler_of("dask")
        monkeypatch.delenv("DASK_SCHEDULER_ADDRESS")
        dask.config.refresh()
        with pytest.raises(SleighError, match="no scheduler address in dask's configuration"):
            scheduler_of("dask")
    finally:
        monkeypatch.delenv("DASK_SCHEDULER_ADDRESS", raising=False)
        dask.config.refresh()


class _Recorder:
    """Stand-ins for dask's Client and LocalCluster that record how they were made."""

    def __init__(self):
        self.calls = []
        rec = self

        class Cluster:
            def __init__(self, **kw):
                rec.calls.append(("LocalCluster", kw))

            def close(self):
                rec.calls.append(("close cluster", None))

        class Client:
            def __init__(self, address=None, **kw):
                rec.calls.append(("Client", address))
                self.dashboard_link = "http://127.0.0.1:0/status"

            def scheduler_info(self, **kw):
                return {"workers": {"a": {}, "b": {}}}

            def close(self):
                rec.calls.append(("close client", None))

        self.Cluster, self.Client = Cluster, Client


def test_the_embedded_cluster_is_made_explicitly_whatever_dask_is_configured(monkeypatch):
    import dask
    import dask.distributed
    import distributed

    from sleigh.charts import engine

    rec = _Recorder()
    for mod in (dask.distributed, distributed):
        monkeypatch.setattr(mod, "Client", rec.Client)
        monkeypatch.setattr(mod, "LocalCluster", rec.Cluster)
    monkeypatch.setenv("DASK_SCHEDULER_ADDRESS", "tcp://192.0.2.7:8786")
    dask.config.refresh()
    try:
        with engine.Cluster(engine.scheduler_of(None), 2, 1) as cl:
            assert cl.describe() == "embedded LocalCluster (2 workers)"
    finally:
        monkeypatch.delenv("DASK_SCHEDULER_ADDRESS")
        dask.config.refresh()
    (kind, kw), (client, address) = rec.calls[:2]
    assert kind == "LocalCluster" and kw["host"] == "127.0.0.1" and kw["n_workers"] == 2
    assert client == "Client" and isinstance(address, rec.Cluster)   # never an address


def test_a_named_scheduler_is_reached_at_its_parsed_address_and_announced(monkeypatch):
    import dask.distributed
    import distributed

    from sleigh.charts import engine

    rec = _Recorder()
    for mod in (dask.distributed, distributed):
        monkeypatch.setattr(mod, "Client", rec.Client)
    with engine.Cluster(engine.scheduler_of("tcp://LOCALHOST:8786"), None, None) as cl:
        assert cl.describe() == "tcp://localhost:8786 (2 workers)"
    assert rec.calls[0] == ("Client", "tcp://localhost:8786")


def test_an_unreachable_scheduler_is_one_line(capsys, monkeypatch):
    import socket

    from sleigh.charts import engine

    monkeypatch.setattr(engine, "CONNECT_TIMEOUT", "1s")
    with socket.socket() as s:                            # a port nothing listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    rc, out, err = run(CHART + ["--scheduler", f"tcp://127.0.0.1:{port}"], capsys)
    line = _one_line(err)
    assert rc == 2 and f"scheduler: cannot reach tcp://127.0.0.1:{port} (" in line


def test_the_run_says_which_scheduler_it_uses(capsys, monkeypatch):
    monkeypatch.setenv("DASK_SCHEDULER_ADDRESS", "tcp://192.0.2.7:8786")
    rc, out, err = run(CHART + ["--scheduler", "serial", "--threads-per-worker", "1"], capsys)
    assert rc == 0, err
    assert "scheduler: serial (this process, 1 threads)" in err.splitlines()


# ---------------------------------------------------------------------- laws
def test_laws_writes_control_characters_of_a_summary_as_escapes(tmp_path, capsys):
    from sleigh.core import registry

    data = dict(registry.entries()["transverse"].data)
    data["summary"] = ("ok \x1b]0;owned\x07\x1b[2J\x1b[31mred\x1b[0m\r\u202egnp.exe "
                       "\u200bzero-width\x9b31m")
    (tmp_path / "registry.py").write_text(f"LAWS = {{'ansi_law': {data!r}}}\n")
    rc, out, err = run(["laws", "--path", str(tmp_path)], capsys)
    assert rc == 0, err
    (row,) = [r for r in out.splitlines() if r.startswith("ansi_law")]
    assert not any(c != "\n" and (ord(c) < 32 or 0x7f <= ord(c) < 0xa0 or c in "\u202e\u200b")
                   for c in out)
    assert "\\x1b]0;owned\\x07\\x1b[2J\\x1b[31mred\\x1b[0m\\r\\u202egnp.exe" in row
    assert "\\u200bzero-width\\x9b31m" in row
    rc, out, err = run(["laws", "--path", str(tmp_path), "--json"], capsys)
    assert rc == 0 and "\x1b" not in out                 # JSON escapes them itself
    (item,) = [d for d in json.loads(out) if d["name"] == "ansi_law"]
    assert item["summary"] == data["summary"]
