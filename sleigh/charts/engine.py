"""Where the blocks of a chart run: in this process (``"serial"``), on an embedded dask
``LocalCluster`` sized to the machine (``"local"``, the default) or on an existing dask
cluster (``"tcp://HOST:PORT"``, or ``DASK_SCHEDULER_ADDRESS``) (docs/architecture.md, "The
parameter chart").

A task is one block of cells, :func:`sleigh.charts.cells.compute_block`; the compiled kernel
is built once (in this process before the tasks go out, so workers on this machine find it
in the cache) and loaded once per worker process. A worker that dies takes its running
block with it; the scheduler gives that block to another worker. Results come back to this
process, which alone writes the store, in the order they finish: the result of a cell does
not depend on where or with what it ran, so the order does not matter.
"""

from __future__ import annotations

import logging
import os
import sys
import time

from sleigh.core.errors import SleighError

from .cells import CHUNK, compute_block

SERIAL, LOCAL = "serial", "local"


def scheduler_of(scheduler) -> str:
    """The scheduler asked for: ``serial``, ``local`` or a ``tcp://`` address (the default:
    ``DASK_SCHEDULER_ADDRESS`` if set, else ``local``)."""
    if scheduler is None:
        scheduler = os.environ.get("DASK_SCHEDULER_ADDRESS") or LOCAL
    scheduler = str(scheduler)
    if scheduler in (SERIAL, LOCAL) or "://" in scheduler:
        return scheduler
    raise SleighError(f"scheduler: expected serial, local or an address tcp://HOST:PORT, "
                      f"got {scheduler!r}")


def default_block_cells(cells: int, workers: int) -> int:
    """Cells per task: a multiple of the kernel's chunk, about four tasks per worker (so
    that a slow or lost worker costs little), at most 1024 cells (a few seconds of work:
    checkpoints stay frequent)."""
    per = -(-cells // max(1, 4 * workers))
    per = -(-per // CHUNK) * CHUNK
    return int(max(CHUNK, min(1024, per)))


def blocks_of(done, block_cells: int) -> list[tuple[int, int]]:
    """The ``(start, stop)`` blocks of at most ``block_cells`` cells covering the cells not
    yet done (runs of missing cells, cut at block boundaries of the whole grid)."""
    out = []
    n = len(done)
    for a in range(0, n, block_cells):
        b = min(n, a + block_cells)
        i = a
        while i < b:
            if done[i]:
                i += 1
                continue
            j = i
            while j < b and not done[j]:
                j += 1
            out.append((i, j))
            i = j
    return out


class Cluster:
    """A dask client for the asked scheduler (connects, or starts a LocalCluster), closed on
    exit. Refuses an unreachable scheduler with one line."""

    def __init__(self, scheduler: str, workers: int | None, threads_per_worker: int | None):
        self.scheduler, self.workers, self.tpw = scheduler, workers, threads_per_worker
        self.client = self.cluster = None

    def __enter__(self):
        try:
            from dask.distributed import Client, LocalCluster
        except ImportError:
            raise SleighError("scheduler: dask.distributed is not installed; install the "
                              "'dist' extra (pip install 'sleigh[dist]') or use "
                              "--scheduler serial") from None
        if self.scheduler == LOCAL:
            n = self.workers or os.cpu_count() or 1
            dash = ":0" if _has_bokeh() else None
            self.cluster = LocalCluster(n_workers=n, threads_per_worker=self.tpw or 1,
                                        processes=True, dashboard_address=dash,
                                        silence_logs=logging.ERROR)
            self.client = Client(self.cluster)
        else:
            try:
                self.client = Client(self.scheduler, timeout="5s")
            except (OSError, TimeoutError) as exc:
                raise SleighError(f"scheduler: cannot reach {self.scheduler} ({exc})") from None
        return self

    @property
    def dashboard(self) -> str | None:
        try:
            link = self.client.dashboard_link
        except Exception:
            return None
        return link if _has_bokeh() or self.scheduler != LOCAL else None

    def n_workers(self) -> int:
        return max(1, len(self.client.scheduler_info(n_workers=-1).get("workers", {})))

    def __exit__(self, *exc):
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def _has_bokeh() -> bool:
    import importlib.util

    return importlib.util.find_spec("bokeh") is not None


def run(spec, blocks, write, *, scheduler: str, workers=None, threads_per_worker=None,
        progress=None, announce=None, backend: str = "auto") -> None:
    """Compute ``blocks`` and hand each result to ``write(start, stop, result)`` as it
    finishes; ``progress(cells_done_now)`` after each, ``announce(text)`` for the dashboard
    address."""
    if not blocks:
        return
    if scheduler == SERIAL:
        for a, b in blocks:
            write(a, b, compute_block(spec, a, b, threads=threads_per_worker, backend=backend))
            if progress:
                progress(b - a)
        return
    from dask.distributed import as_completed

    with Cluster(scheduler, workers, threads_per_worker) as cl:
        if announce and cl.dashboard:
            announce(f"dask dashboard: {cl.dashboard}")
        futures = [cl.client.submit(compute_block, spec, a, b, threads=threads_per_worker or 1,
                                    backend=backend, pure=False, retries=2)
                   for a, b in blocks]
        where = {f.key: ab for f, ab in zip(futures, blocks, strict=True)}
        for fut in as_completed(futures):
            a, b = where[fut.key]
            try:
                res = fut.result()
            except Exception as exc:
                raise SleighError(f"chart: block of cells {a}..{b - 1} failed on the cluster: "
                                  f"{type(exc).__name__}: {exc}") from None
            write(a, b, res)
            fut.release()
            if progress:
                progress(b - a)


class Bar:
    """A progress line on stderr: cells done, rate and ETA (redrawn in place on a terminal,
    a line every 10% otherwise)."""

    def __init__(self, total: int, already: int = 0, stream=None):
        self.total, self.done, self.start_done = total, already, already
        self.t0 = time.perf_counter()
        self.stream = stream or sys.stderr
        self.tty = getattr(self.stream, "isatty", lambda: False)()
        self.next_mark = 0.1

    def __call__(self, cells: int) -> None:
        self.done += cells
        frac = self.done / max(self.total, 1)
        dt = time.perf_counter() - self.t0
        rate = (self.done - self.start_done) / dt if dt > 0 else 0.0
        left = (self.total - self.done) / rate if rate > 0 else float("nan")
        text = (f"chart: {self.done}/{self.total} cells ({100 * frac:.0f}%), "
                f"{dt:.0f} s, ETA {_fmt_s(left)}")
        if self.tty:
            end = "\n" if self.done >= self.total else ""
            print("\r" + text + " " * 8, end=end, file=self.stream, flush=True)
        elif frac >= self.next_mark or self.done >= self.total:
            print(text, file=self.stream, flush=True)
            while self.next_mark <= frac:
                self.next_mark += 0.1


def _fmt_s(s: float) -> str:
    if s != s:
        return "?"
    if s < 90:
        return f"{s:.0f} s"
    return f"{s / 60:.1f} min"
