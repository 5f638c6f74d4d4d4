"""Caches are checked before they are believed: a cached C library whose bytes no longer match
the sha256 recorded when it was built is rebuilt, not loaded (loading a truncated or altered
library crashes the process); the digest of a cached `reproduce` item covers the sources of
the package that compute it; a resumed chart recomputes the cells marked done whose stored
values are missing."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sleigh.tangent import toolchain

ROOT = Path(__file__).resolve().parents[2]

CONSUMER = """
import numpy as np, sleigh
from sleigh.analysis.lyapunov import lyapunov_spectrum
s = sleigh.load("transverse", alpha=0.5, delta=0.3, mu=0.25, J=0.25)
r = lyapunov_spectrum(s, [0.0, 0.3], periods=2, transient=0, blocks=2, steps_per_period=16,
                      backend="compiled")
print(r.backend, repr(np.asarray(r.exponents).tolist()))
"""


def _consume(cache: Path):
    env = dict(os.environ, SLEIGH_CACHE_DIR=str(cache))
    env.pop("SLEIGH_NO_COMPILE", None)
    return subprocess.run([sys.executable, "-c", CONSUMER], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=600)


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """One cache with the period map built, and the numbers it gives."""
    if toolchain.unavailable_reason() is not None:
        pytest.skip(toolchain.unavailable_reason())
    cache = tmp_path_factory.mktemp("cache")
    r = _consume(cache)
    assert r.returncode == 0, r.stderr
    libs = sorted(cache.glob("sleigh_period_map-*.so"))
    assert len(libs) == 1
    return cache, libs[0], r.stdout


def _recorded(lib: Path) -> bool:
    """The library's bytes match the sha256 recorded beside it when it was built."""
    side = lib.with_name(lib.name + ".sha256")
    return side.is_file() and side.read_text().strip() == hashlib.sha256(lib.read_bytes()).hexdigest()


def _truncate(lib: Path):
    data = lib.read_bytes()
    lib.write_bytes(data[: len(data) // 2])


def _flip(lib: Path):
    data = bytearray(lib.read_bytes())
    # a byte inside the code, not the ELF header: the header alone would fail to load cleanly
    i = len(data) // 3
    data[i] ^= 0xFF
    lib.write_bytes(bytes(data))


def _empty(lib: Path):
    lib.write_bytes(b"")


@pytest.mark.parametrize("corrupt", [_truncate, _flip, _empty], ids=["truncated", "flipped",
                                                                     "empty"])
def test_a_corrupted_cached_library_is_rebuilt(built, corrupt):
    cache, lib, numbers = built
    corrupt(lib)
    r = _consume(cache)   # before the fix: exit 135 (bus error), 132 (illegal instruction), 1
    assert r.returncode == 0, (r.returncode, r.stderr[-2000:])
    assert r.stdout == numbers
    assert _recorded(lib)
    assert len([x for x in r.stderr.splitlines() if "rebuilding" in x]) == 1


def test_a_library_without_its_recorded_sha256_is_rebuilt(built):
    cache, lib, numbers = built
    lib.with_name(lib.name + ".sha256").unlink(missing_ok=True)
    assert not toolchain.verified(lib)
    r = _consume(cache)
    assert r.returncode == 0 and r.stdout == numbers, r.stderr
    assert toolchain.verified(lib) and _recorded(lib)


# --- reproduce: the digest covers the package's sources -----------------------------------

def _trivial(settings, out):
    return {"figures": [], "numbers": []}


def test_a_changed_source_file_misses_the_reproduce_cache(tmp_path, monkeypatch):
    from sleigh.paper import catalogue, runner

    copy = tmp_path / "sleigh"
    shutil.copytree(Path(runner.__file__).resolve().parents[1], copy,
                    ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.setattr(runner, "SOURCES", copy, raising=False)
    item = dataclasses.replace(catalogue.BY_LABEL["averages"], compute=_trivial)
    monkeypatch.setitem(catalogue.BY_LABEL, "averages", item)
    out = tmp_path / "paper"
    out.mkdir()

    def cached():
        return [r["cached"] for r in runner.run([item], out, quick=True, progress=None)]

    assert cached() == [False]
    assert cached() == [True]
    # the command line and the report writer do not reach a cached outcome
    (copy / "cli" / "app.py").write_text((copy / "cli" / "app.py").read_text() + "\n# x\n")
    assert cached() == [True]
    # an analysis does: its exponents scaled by 10 must not come back as "cached (agrees)"
    lyap = copy / "analysis" / "lyapunov.py"
    lyap.write_text(lyap.read_text() + "\nSCALE = 10.0\n")
    assert cached() == [False]
    assert cached() == [True]
    data = json.loads((out / ".cache" / "averages.json").read_text())
    assert data["digest"] == runner.digest(item, item.settings_for(True, None))


# --- chart resume: the cells marked done are checked ---------------------------------------

CHART = dict(x=("mu", 0.2, 0.9, 3), y=("alpha", 0.25, 2.0, 2), fixed={"delta": 0.3, "J": 0.25},
             y0=(5.0, 0.0), periods=60, transient=10)
EXPONENTS = ("lyapunov", "lyapunov_stderr", "lambda1", "lambda1_stderr", "divergence_mean")


@pytest.fixture(scope="module")
def chart_store(tmp_path_factory):
    """A finished chart in a Zarr store, and its Dataset."""
    pytest.importorskip("zarr")
    import sleigh

    folder = tmp_path_factory.mktemp("chart")
    ds = sleigh.chart("transverse", scheduler="serial", out=folder / "whole.zarr", **CHART)
    return folder / "whole.zarr", ds


def _as_partial(chart_store, tmp_path) -> tuple[Path, Path]:
    """A copy of the store as the partial store of ``c.nc`` (every cell marked done)."""
    out = tmp_path / "c.nc"
    work = tmp_path / "c.nc.partial.zarr"
    shutil.copytree(chart_store[0], work)
    return out, work


def _expected_finite(ds):
    from sleigh.charts import REGIMES

    computed = ds["regime"].values != REGIMES.index("failed")
    assert computed.any()
    for k in EXPONENTS:
        v = ds[k].values.reshape(computed.shape + (-1,))
        assert np.isfinite(v[computed]).all(), k


def _same_exponents(a, b):
    for k in (*EXPONENTS, "regime", "final_state"):
        assert np.array_equal(a[k].values, b[k].values, equal_nan=True), k


def test_resume_recomputes_cells_whose_exponent_chunk_is_gone(chart_store, tmp_path, capsys):
    import sleigh

    _expected_finite(chart_store[1])
    out, work = _as_partial(chart_store, tmp_path)
    chunks = [p for p in (work / "lambda1").iterdir() if not p.name.startswith(".")]
    assert chunks
    for p in chunks:
        p.unlink()
    capsys.readouterr()
    ds = sleigh.chart("transverse", scheduler="serial", out=out, **CHART)
    err = capsys.readouterr().err
    assert "chart: 6 cells marked done" in err and "recomputing them" in err
    assert out.is_file() and not work.exists()
    _expected_finite(ds)
    _same_exponents(ds, chart_store[1])


def test_resume_recomputes_cells_overwritten_with_nan(chart_store, tmp_path, capsys):
    import zarr

    import sleigh

    out, work = _as_partial(chart_store, tmp_path)
    g = zarr.open_group(str(work), mode="r+")
    lam = np.asarray(g["lyapunov"][...])
    lam[1, 0, :] = np.nan
    g["lyapunov"][...] = lam
    capsys.readouterr()
    ds = sleigh.chart("transverse", scheduler="serial", out=out, **CHART)
    assert "chart: 1 cell marked done" in capsys.readouterr().err
    _expected_finite(ds)
    _same_exponents(ds, chart_store[1])


def test_resume_recomputes_cells_of_a_damaged_chunk(chart_store, tmp_path, capsys):
    import sleigh

    out, work = _as_partial(chart_store, tmp_path)
    for p in (work / "regime").iterdir():
        if not p.name.startswith("."):
            p.write_bytes(b"not a zarr chunk")
    capsys.readouterr()
    ds = sleigh.chart("transverse", scheduler="serial", out=out, **CHART)
    assert "chart: 6 cells marked done" in capsys.readouterr().err
    _same_exponents(ds, chart_store[1])


def test_resume_of_a_sound_store_recomputes_nothing(chart_store, tmp_path, capsys):
    import sleigh

    out, work = _as_partial(chart_store, tmp_path)
    calls = []
    capsys.readouterr()
    ds = sleigh.chart("transverse", scheduler="serial", out=out, progress=calls.append, **CHART)
    assert calls == [] and "recomputing" not in capsys.readouterr().err
    _same_exponents(ds, chart_store[1])
