"""Parameter charts: the Lyapunov spectrum and the regime of one trajectory per cell over a
plane of two parameters of any law, on dask, resumable (docs/architecture.md, "The
parameter chart").

    import sleigh
    ds = sleigh.chart("transverse", x=("mu", 0.01, 0.99, 100), y=("alpha", 0, 2, 100),
                      fixed={"delta": 0.3, "J": 0.25}, y0=(5, 0), periods=1000,
                      transient=200, out="chart.nc")
    ds.lambda1.plot()          # the paper's chart figure (e)

The parts: :mod:`~sleigh.charts.grid` (the arguments and their checks), :mod:`~sleigh.charts.cells`
(one block of cells on the compiled tangent path, the regimes), :mod:`~sleigh.charts.store`
(the resumable Zarr / NetCDF store) and :mod:`~sleigh.charts.engine` (serial, LocalCluster or
an existing dask cluster; the progress bar).
"""

from __future__ import annotations

import functools
import json
import os

from sleigh.charts.cells import REGIMES
from sleigh.charts.engine import Bar, blocks_of, default_block_cells, run, scheduler_of
from sleigh.charts.grid import Axis, ChartSpec, make_spec, parse_axis
from sleigh.charts.store import Store, check_out
from sleigh.core.errors import SleighError

DEFAULT_PERIODS = 1000
DEFAULT_TRANSIENT = 200
DEFAULT_STEPS = 48


def chart(system_or_law, *, x=None, y=None, fixed=None, y0=None, periods: int = DEFAULT_PERIODS,
          transient: int = DEFAULT_TRANSIENT, steps: int = DEFAULT_STEPS, blocks=None,
          out=None, overwrite: bool = False, scheduler=None, workers=None,
          threads_per_worker=None, block_cells=None, progress=None, announce=None,
          form=None, path=None, backend: str = "auto"):
    """The chart of ``system_or_law`` over the parameters ``x`` and ``y``, each
    ``(name, lo, hi, n)``: an ``xarray.Dataset`` with coordinates named after them (see
    docs/architecture.md, "The parameter chart", for its variables and attributes).

    ``system_or_law`` may also be a :class:`ChartSpec` from :func:`make_spec` (the
    arguments of the chart, checked), which replaces ``x`` ... ``path``. ``fixed``: the other
    parameters (a System's own values are the defaults); ``y0`` the
    initial state of every cell; ``periods`` measured after ``transient`` periods, ``steps``
    RK8 steps a period. ``out``: a ``.nc`` or ``.zarr`` path; blocks are written as they
    finish and a rerun resumes (other arguments into an existing store are refused, naming
    the one that differs; ``overwrite=True`` replaces it). ``scheduler``: ``"local"``
    (an embedded LocalCluster of ``workers`` processes, default: one per core),
    ``"serial"`` (this process, ``threads_per_worker`` threads), ``"tcp://HOST:PORT"`` or
    ``"dask"`` (the address in ``DASK_SCHEDULER_ADDRESS`` / dask's ``scheduler-address``,
    read only when so named); default local. ``block_cells``: cells per task.
    ``progress``: True for a bar on stderr, or a callable ``(cells_done_now)``;
    ``announce(text)`` receives the dashboard address.
    """
    if isinstance(system_or_law, ChartSpec):  # already checked (the CLI checks first)
        spec = system_or_law
    else:
        spec = make_spec(system_or_law, x=x, y=y, fixed=fixed, y0=y0, periods=periods,
                         transient=transient, steps=steps, blocks=blocks, form=form,
                         path=path)
    sched = scheduler_of(scheduler)
    for name, v in (("workers", workers), ("threads_per_worker", threads_per_worker),
                    ("block_cells", block_cells)):
        if v is not None and (isinstance(v, bool) or int(v) != v or int(v) < 1):
            raise SleighError(f"{name}: expected a whole number >= 1, got {v!r}")
    target = check_out(out)
    store = Store(target, spec, attributes(spec, backend))
    if sched not in ("serial", "local"):
        _probe_scheduler(sched)
    done = store.open(overwrite)
    nworkers = workers or (1 if sched == "serial" else os.cpu_count() or 1)
    bc = int(block_cells) if block_cells else default_block_cells(spec.cells, nworkers)
    todo = blocks_of(done, bc)
    if todo:
        _build_kernel(spec, backend)
        bar = Bar(spec.cells, int(done.sum())) if progress is True else progress
        run(spec, todo, store.write, scheduler=sched, workers=workers,
            threads_per_worker=threads_per_worker, progress=bar or None, announce=announce,
            backend=backend)
    return store.finish()


@functools.lru_cache(maxsize=1)
def _version() -> str:
    """The installed sleigh's version, read once a process (reading the package metadata
    cost a small chart some 5% of its time)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("sleigh")
    except PackageNotFoundError:
        return "unknown"


def attributes(spec: ChartSpec, backend: str) -> dict:
    """The Dataset's attributes (NetCDF-safe: numbers and strings)."""
    ver = _version()
    return {"law": spec.law, "form": spec.form, "inputs_digest": spec.digest,
            "fixed": json.dumps(dict(spec.fixed)), "y0": list(spec.y0),
            "periods": spec.periods, "transient": spec.transient, "steps": spec.steps,
            "blocks": spec.blocks, "x": spec.x.name, "y": spec.y.name, "time": spec.time,
            "sleigh_version": ver, "backend": backend, "regimes": " ".join(REGIMES)}


def _probe_scheduler(address: str) -> None:
    """Refuse an unreachable scheduler before any work (one line)."""
    from sleigh.charts.engine import Cluster

    with Cluster(address, None, None):
        pass


def _build_kernel(spec, backend):
    """Build (or find in the cache) the compiled kernel in this process, so that workers on
    this machine load it instead of compiling it each."""
    from sleigh.charts.grid import load_system
    from sleigh.tangent import period_map

    period_map(load_system((spec.law, spec.form, spec.path)), steps=spec.steps, backend=backend)


__all__ = ["Axis", "ChartSpec", "REGIMES", "chart", "make_spec", "parse_axis"]
