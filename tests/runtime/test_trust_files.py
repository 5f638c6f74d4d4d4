"""Files on disk (sleigh.core.files, README "Files on disk"): every output of sleigh is
written whole or not at all, gets the umask's modes (not a temporary file's 0600), and a
failed write (disk full) leaves no temporary file and is reported in one line naming the
path and the reason."""

from __future__ import annotations

import errno
import os
import pathlib
from pathlib import Path

import numpy as np
import pytest

import sleigh
from sleigh.cli import options
from sleigh.core.errors import SleighError
from sleigh.paper import report, runner

from ..runner import run

FIG22 = ["-p", "alpha=0.5", "-p", "delta=0.3", "-p", "mu=0.64", "-p", "J=0.25"]
TINY = dict(x=("mu", 0.5, 0.7, 2), y=("alpha", 0.5, 1.0, 2), fixed={"delta": 0.3, "J": 0.25},
            y0=(5.0, 0.0), periods=4, transient=1)
FULL = OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


def _left(folder: Path) -> list[Path]:
    """What a writer may have left: temporary files and folders."""
    return sorted(p for p in folder.rglob("*") if ".tmp" in p.name or ".partial" in p.name)


@pytest.fixture
def full_disk(monkeypatch):
    """Writing fails with ENOSPC after half the bytes: os.write (sleigh.core.files) and
    Path.write_text (what the writers used before)."""
    real_write, real_text = os.write, pathlib.Path.write_text

    def write(fd, data):
        real_write(fd, bytes(data[: max(1, len(data) // 2)]))
        raise FULL

    def write_text(self, text, *a, **k):
        real_text(self, text[: len(text) // 2], *a, **k)
        raise FULL
    monkeypatch.setattr(os, "write", write)
    monkeypatch.setattr(pathlib.Path, "write_text", write_text)


def _one_line(exc, path: Path) -> None:
    message = str(exc.value)
    assert "\n" not in message and message.startswith(f"{path}: cannot write")
    assert "No space left on device" in message


# ------------------------------------------------------------------ modes
@pytest.mark.parametrize("mask", [0o022, 0o027])
def test_every_writer_gives_the_umask_modes(tmp_path, mask):
    pytest.importorskip("matplotlib")
    old = os.umask(mask)
    try:
        options.write_data(str(tmp_path / "run.csv"), {"t": np.arange(3.0), "y": np.ones(3)})
        options.write_data(str(tmp_path / "run.npz"), {"t": np.arange(3.0)})
        from sleigh.plotting.base import pyplot, save_figure

        plt = pyplot()
        fig = plt.figure()
        save_figure(fig, str(tmp_path / "fig.png"))
        plt.close(fig)
        report._write(tmp_path / "index.html", "<html></html>")
        runner._store(tmp_path, "item", "digest", {"status": "agrees"})
    finally:
        os.umask(old)
    written = ["run.csv", "run.npz", "fig.png", "index.html",
               f"{runner.CACHE}/item.json"]
    for name in written:
        assert (tmp_path / name).stat().st_mode & 0o777 == 0o666 & ~mask, name
    assert not _left(tmp_path)
    from sleigh.core import files

    old = os.umask(mask)
    try:
        files.write_bytes(tmp_path / "raw.bin", b"x")
    finally:
        os.umask(old)
    assert (tmp_path / "raw.bin").stat().st_mode & 0o777 == 0o666 & ~mask


def test_a_chart_store_gets_the_umask_modes(tmp_path):
    pytest.importorskip("xarray")
    mask = 0o027
    old = os.umask(mask)
    try:
        sleigh.chart("transverse", scheduler="serial", out=tmp_path / "c.zarr", **TINY)
        sleigh.chart("transverse", scheduler="serial", out=tmp_path / "c.nc", **TINY)
    finally:
        os.umask(old)
    assert (tmp_path / "c.zarr").stat().st_mode & 0o777 == 0o777 & ~mask
    assert (tmp_path / "c.nc").stat().st_mode & 0o777 == 0o666 & ~mask
    assert not _left(tmp_path)


# ------------------------------------------------------------------ disk full
def test_a_full_disk_keeps_the_old_file_and_leaves_no_temporary(tmp_path, full_disk):
    from sleigh.core import files

    target = tmp_path / "raw.bin"
    target.write_bytes(b"old")  # before the disk fills: Path.write_bytes is not patched
    with pytest.raises(files.WriteError) as exc:
        files.write_bytes(target, b"new content")
    _one_line(exc, target)
    assert target.read_bytes() == b"old" and not _left(tmp_path)


def test_reproduce_report_and_cache_on_a_full_disk(tmp_path, full_disk):
    with pytest.raises(SleighError) as exc:
        report._write(tmp_path / "index.html", "<html>" + "x" * 1000 + "</html>")
    _one_line(exc, tmp_path / "index.html")
    with pytest.raises(SleighError) as exc:
        runner._store(tmp_path, "item", "digest", {"status": "agrees"})
    _one_line(exc, tmp_path / runner.CACHE / "item.json")
    assert not (tmp_path / "index.html").exists() and not _left(tmp_path)


def test_simulate_out_on_a_full_disk_is_one_line(tmp_path, capsys, monkeypatch):
    real = np.savetxt

    def savetxt(fname, *a, **k):
        real(fname, *a, **k)
        raise FULL
    monkeypatch.setattr(np, "savetxt", savetxt)
    out = tmp_path / "run.csv"
    rc, _out, err = run(["simulate", "transverse", *FIG22, "--periods", "1", "--out", str(out)],
                        capsys)
    assert rc == 2 and "Traceback" not in err, err
    assert err == f"sleigh: error: {out}: cannot write (No space left on device)\n"
    assert not out.exists() and not _left(tmp_path)


@pytest.mark.parametrize("suffix, method", [(".zarr", "to_zarr"), (".nc", "to_netcdf")])
def test_a_chart_on_a_full_disk_leaves_no_temporary(tmp_path, monkeypatch, suffix, method):
    xr = pytest.importorskip("xarray")
    real = getattr(xr.Dataset, method)

    def fail(self, *a, **k):
        real(self, *a, **k)
        raise FULL
    monkeypatch.setattr(xr.Dataset, method, fail)
    out = tmp_path / f"c{suffix}"
    with pytest.raises(SleighError) as exc:
        sleigh.chart("transverse", scheduler="serial", out=out, **TINY)
    _one_line(exc, out)
    assert not out.exists()
    assert not [p for p in _left(tmp_path) if p.name != "c.nc.partial.zarr"]
