"""The chart's store: an xarray Dataset written block by block, so that a run can be
resumed (docs/architecture.md, "The parameter chart").

The working store is always Zarr (each chunk file is written under a temporary name and
renamed, so a killed run leaves whole chunks only). For ``out.zarr`` it is the output itself;
for ``out.nc`` it is ``out.nc.partial.zarr`` beside it, turned into the NetCDF file (written
under a temporary name and renamed) when every cell is done and then removed. A block's
results are written first and its cells marked in the ``done`` variable after, so a kill
between the two only recomputes the block, which gives the same bits. The arguments
(:meth:`sleigh.charts.grid.ChartSpec.arguments`) are recorded in the attributes; a store
made with other arguments is refused, naming the first argument that differs.
"""

from __future__ import annotations

import json
import os
import shutil
import warnings
from pathlib import Path

import numpy as np

from sleigh.core import files
from sleigh.core.errors import SleighError

from .cells import CODE, REGIMES, empty
from .grid import ChartSpec, differing_argument

SUFFIXES = (".nc", ".zarr")
ARGUMENTS = "chart_arguments"


def check_out(out) -> Path | None:
    """The output path, checked before any work: a ``.nc`` or ``.zarr`` name in an existing,
    writable folder."""
    if out is None:
        return None
    path = Path(out).expanduser()
    if path.suffix not in SUFFIXES:
        raise SleighError(f"out: {out}: expected a path ending in .nc (NetCDF) or .zarr (Zarr)")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise SleighError(f"out: {out}: folder {parent} does not exist")
    if not os.access(parent, os.W_OK):
        raise SleighError(f"out: {out}: folder {parent} is not writable")
    if path.exists() and not os.access(path, os.W_OK):
        raise SleighError(f"out: {out}: not writable")
    return path


def template(spec: ChartSpec, attrs: dict):
    """The Dataset of a chart with every cell missing, and the ``done`` mask."""
    import xarray as xr

    nx, ny = spec.shape
    dims = (spec.x.name, spec.y.name)
    blank = empty(spec, nx * ny)
    data = {}
    for key, v in blank.items():
        tail = {2: ("exponent",), 1: ()}.get(v.ndim, ())
        if key == "final_state":
            tail = ("state",)
        data[key] = (dims + tail, v.reshape((nx, ny) + v.shape[1:]), _var_attrs(key))
    data["done"] = (dims, np.zeros((nx, ny), dtype=bool),
                    {"description": "the cell is computed (resume skips it)"})
    n = len(spec.state)
    coords = {spec.x.name: spec.x.values, spec.y.name: spec.y.values,
              "exponent": np.arange(1, n + 2), "state": list(spec.state)}
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _var_attrs(key: str) -> dict:
    texts = {
        "lyapunov": "Lyapunov spectrum of the extended system (state and time, the time "
                    "direction's exact zero included), sorted descending, per unit time",
        "lyapunov_stderr": "standard error of each exponent (batch means)",
        "lambda1": "largest Lyapunov exponent of the map (time direction left out)",
        "lambda1_stderr": "standard error of lambda1 (batch means)",
        "divergence_mean": "time average of the divergence (Liouville: the sum of the exponents)",
        "sum_error": "sum of the exponents minus divergence_mean (0 up to integration error)",
        "period": "period k of the periodic point of the map the orbit sits on (0: none)",
        "growth_exponent": "exponent k of |y| ~ time^k where accelerating",
        "final_state": "state at the end of the run",
        "physical": "inside the derived physical region of the law",
        "converged": "the block estimates of the spectrum do not drift",
        "reason": "why this regime (or why the cell failed)",
    }
    out = {"description": texts.get(key, key)}
    if key == "regime":
        out = {"description": "regime of the orbit", "flag_values": list(range(len(REGIMES))),
               "flag_meanings": " ".join(REGIMES)}
    return out


class Store:
    """Where the blocks of one chart go (``out=None``: memory only)."""

    def __init__(self, out: Path | None, spec: ChartSpec, attrs: dict):
        self.out, self.spec, self.attrs = out, spec, attrs
        self.mem = None
        self.work = None
        if out is not None:
            self.work = out if out.suffix == ".zarr" else out.with_name(out.name + ".partial.zarr")

    # ------------------------------------------------------------------ opening
    def open(self, overwrite: bool) -> np.ndarray:
        """The ``done`` mask (flat) after creating or reopening the store; refuses a store
        made with other arguments unless ``overwrite``."""
        wanted = self.spec.arguments()
        if self.out is None:
            self.mem = empty(self.spec, self.spec.cells)
            self.mem_done = np.zeros(self.spec.cells, dtype=bool)
            return self.mem_done
        if overwrite:
            self._remove_existing()
        elif self.out.suffix == ".nc" and self.out.exists() and not self.work.exists():
            recorded = _recorded_nc(self.out)
            why = differing_argument(recorded, wanted)
            if why:
                raise SleighError(f"out: {self.out} holds a chart made with a different "
                                  f"{why}; use the same arguments or --overwrite")
            return np.ones(self.spec.cells, dtype=bool)
        if self.work.exists():
            recorded = _recorded_zarr(self.work)
            if recorded is None:
                raise SleighError(f"out: {self.work} exists and is not a sleigh chart store; "
                                  "choose another path")
            why = differing_argument(recorded, wanted)
            if why:
                raise SleighError(f"out: {self.work} holds a chart made with a different "
                                  f"{why}; use the same arguments or --overwrite")
            return self._checked_done()
        self._create()
        return np.zeros(self.spec.cells, dtype=bool)

    def _checked_done(self) -> np.ndarray:
        """The ``done`` mask of the work store (flat), believed only where the cells hold what
        their regime says they must (:func:`invalid_cells`); the others are marked not done
        in the store, recomputed by the run, and counted in one line on stderr."""
        import sys

        import zarr

        names = ["done", *empty(self.spec, 1)]
        bad, done = invalid_cells(self.work, self.spec.shape, names)
        redo = bad & done
        if redo.any():
            done = done & ~redo
            g = zarr.open_group(str(self.work), mode="r+")
            g["done"][...] = done
            n = int(redo.sum())
            print(f"chart: {n} cell{'s' if n != 1 else ''} marked done in {self.work} "
                  f"{'have' if n != 1 else 'has'} missing, unreadable or non-finite values; "
                  f"recomputing {'them' if n != 1 else 'it'}", file=sys.stderr, flush=True)
        return done.reshape(-1)

    def _remove_existing(self):
        for p in (self.work, self.out):
            if p is None or not p.exists():
                continue
            if p.is_dir():
                if _recorded_zarr(p) is None:
                    raise SleighError(f"out: {p} exists and is not a sleigh chart store; "
                                      "--overwrite replaces only charts")
                shutil.rmtree(p)
            else:
                p.unlink()

    def _create(self):
        ds = template(self.spec, dict(self.attrs, **{ARGUMENTS: json.dumps(self.spec.arguments())}))
        nx, ny = self.spec.shape
        enc = {k: {"chunks": _chunks(ds[k].shape, ny)} for k in ds.data_vars}

        def write(tmp: Path) -> None:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                ds.to_zarr(str(tmp), mode="w", encoding=enc, zarr_format=2, consolidated=False)

        files.write_folder(self.work, write)

    # ------------------------------------------------------------------ writing
    def write(self, start: int, stop: int, res: dict) -> None:
        """The results of the flat cells ``start..stop-1``; then their ``done`` marks."""
        if self.mem is not None:
            for k, v in res.items():
                self.mem[k][start:stop] = v
            self.mem_done[start:stop] = True
            return
        import zarr

        g = zarr.open_group(str(self.work), mode="r+")
        segments = list(_row_segments(start, stop, self.spec.y.n))
        try:
            for key, v in res.items():
                arr = g[key]
                for i, j0, j1, a, b in segments:
                    arr[i, j0:j1] = v[a - start:b - start]
            for i, j0, j1, _a, _b in segments:
                g["done"][i, j0:j1] = True
        except OSError as exc:  # the cells marked done so far are whole (zarr renames chunks)
            raise files.WriteError(f"{self.work}: cannot write ({exc.strerror or exc}); the "
                                   "cells done so far are kept: run the same command again "
                                   "to go on") from None

    # ------------------------------------------------------------------ finishing
    def finish(self):
        """The whole Dataset (without ``done``); writes the NetCDF file for ``.nc``."""
        import xarray as xr

        if self.mem is not None:
            ds = template(self.spec, self.attrs).drop_vars("done")
            nx, ny = self.spec.shape
            for k, v in self.mem.items():
                ds[k].values[...] = v.reshape((nx, ny) + v.shape[1:])
            ds.attrs[ARGUMENTS] = json.dumps(self.spec.arguments())
            return ds
        if self.out.suffix == ".nc" and not self.work.exists():
            return xr.load_dataset(self.out)
        ds = xr.open_zarr(str(self.work), consolidated=False).load().drop_vars("done")
        if self.out.suffix == ".zarr":
            return ds
        files.write_with(self.out, lambda tmp: ds.to_netcdf(tmp, engine="netcdf4"))
        shutil.rmtree(self.work)
        return xr.load_dataset(self.out)


#: per regime, the variables that must be finite in a computed cell (a ``failed`` cell
#: may hold NaN anywhere); every regime but failed has a spectrum and a final state
_FINITE = ("lyapunov", "lyapunov_stderr", "lambda1", "lambda1_stderr", "divergence_mean",
           "sum_error", "final_state")


def invalid_cells(work: Path, shape, names) -> tuple[np.ndarray, np.ndarray]:
    """``(bad, done)`` on the (x, y) grid of the Zarr store ``work`` (``names``: its
    variables, ``done`` included): ``done`` as stored (False where it cannot be read),
    ``bad`` where a cell's stored values cannot be believed: a chunk of a variable that
    cannot be read (its file is removed, so that the recomputed cells can be written), a
    regime code out of range, no reason, or a non-finite value where the regime says there
    is one (:data:`_FINITE` outside ``failed``, ``growth_exponent`` when ``accelerating``).
    A missing chunk file reads as the variable's fill value (zarr does not write a chunk
    that holds only that value), so it is judged by the same rules: a lost chunk of
    ``lambda1`` is NaN where the regime says there is an exponent."""
    import zarr

    nx, ny = shape
    g = zarr.open_group(str(work), mode="r")
    bad = np.zeros((nx, ny), dtype=bool)
    values: dict[str, np.ndarray] = {}
    for name in names:
        try:
            arr = g[name]
        except Exception:  # the variable itself is gone: nothing of it can be believed
            bad[:] = True
            continue
        out = None
        rows = int(arr.chunks[0])
        for c in range(-(-nx // rows)):
            r0, r1 = c * rows, min(nx, (c + 1) * rows)
            try:
                part = np.asarray(arr[r0:r1])
            except Exception:  # a damaged chunk file: remove it, the cells are redone
                bad[r0:r1] = True
                chunk = _chunk_file(work, name, c, arr.ndim)
                if chunk is not None:
                    chunk.unlink(missing_ok=True)
                continue
            if out is None:
                out = np.zeros(arr.shape, dtype=part.dtype)
            out[r0:r1] = part
        if out is not None:
            values[name] = out
    done = values.get("done", np.zeros((nx, ny), dtype=bool)).astype(bool)
    regime = values.get("regime")
    if regime is not None:
        bad |= (regime < 0) | (regime >= len(REGIMES))
        computed = regime != CODE["failed"]
        for name in _FINITE:
            v = values.get(name)
            if v is not None:
                finite = np.isfinite(v).reshape(nx, ny, -1).all(axis=2)
                bad |= computed & ~finite
        reason = values.get("reason")
        if reason is not None:
            bad |= np.char.str_len(reason.astype(str)) == 0
        g_exp = values.get("growth_exponent")
        if g_exp is not None:
            bad |= (regime == CODE["accelerating"]) & ~np.isfinite(g_exp)
    return bad, done


def _chunk_file(work: Path, name: str, index: int, ndim: int) -> Path | None:
    """The file of chunk ``index`` (along the first axis) of variable ``name`` in a Zarr v2
    store (the other axes are whole, one chunk each), or None if the layout is not known."""
    try:
        meta = json.loads((work / name / ".zarray").read_text())
    except (OSError, ValueError):
        return None
    sep = meta.get("dimension_separator") or "."
    if any(int(s) > int(c) for s, c in zip(meta["shape"][1:], meta["chunks"][1:],
                                           strict=False)):
        return None  # the other axes are chunked too: not a layout this store writes
    return work / name / sep.join([str(index)] + ["0"] * (ndim - 1))


def _chunks(shape, ny):
    """Chunks of about 4096 cells: whole rows of y."""
    rows = max(1, 4096 // max(ny, 1))
    return (min(rows, shape[0]),) + tuple(shape[1:])


def _row_segments(start, stop, ny):
    """``(row, j0, j1, flat start, flat stop)`` pieces of the flat range on the (x, y) grid."""
    a = start
    while a < stop:
        i, j0 = divmod(a, ny)
        j1 = min(ny, j0 + (stop - a))
        yield i, j0, j1, a, a + (j1 - j0)
        a += j1 - j0


def _recorded_zarr(path: Path) -> dict | None:
    try:
        import zarr

        attrs = dict(zarr.open_group(str(path), mode="r").attrs)
        return json.loads(attrs[ARGUMENTS])
    except Exception:  # not a chart store (or not Zarr at all)
        return None


def _recorded_nc(path: Path) -> dict:
    import xarray as xr

    try:
        with xr.open_dataset(path) as ds:
            return json.loads(ds.attrs[ARGUMENTS])
    except Exception:
        raise SleighError(f"out: {path} exists and is not a sleigh chart; choose another path "
                          "or --overwrite") from None


__all__ = ["CODE", "REGIMES", "Store", "check_out", "template"]
