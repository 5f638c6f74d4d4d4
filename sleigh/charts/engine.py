"""Where the blocks of a chart run: in this process (``"serial"``), on an embedded dask
``LocalCluster`` sized to the machine (``"local"``, the default) or on an existing dask
cluster (``"tcp://HOST:PORT"``, or ``"dask"``: the address ``DASK_SCHEDULER_ADDRESS`` gives
dask's configuration, read only when so named) (docs/architecture.md, "The parameter
chart"). The address is parsed before use, the LocalCluster is made explicitly (it never
picks up a configured address), and the run announces the scheduler it uses.

A task is one block of cells, :func:`sleigh.charts.cells.compute_block`; the compiled kernel
is built once (in this process before the tasks go out, so workers on this machine find it
in the cache) and loaded once per worker process. A worker that dies takes its running
block with it; the scheduler gives that block to another worker. Results come back to this
process, which alone writes the store, in the order they finish: the result of a cell does
not depend on where or with what it ran, so the order does not matter.
"""

from __future__ import annotations

import ipaddress
import logging
import os
import re

from sleigh.core.errors import SleighError
from sleigh.core.progress import Reporter

from .cells import CHUNK, compute_block

SERIAL, LOCAL = "serial", "local"
#: the word that takes the address from dask's configuration (``DASK_SCHEDULER_ADDRESS``, or
#: ``scheduler-address`` in a dask config file): only when the user names it
FROM_DASK = "dask"
#: how long a connection to a scheduler is tried before the run is refused
CONNECT_TIMEOUT = "5s"
_LABEL = re.compile(r"(?!-)[A-Za-z0-9-]{1,63}(?<!-)")


def scheduler_of(scheduler) -> str:
    """The scheduler asked for, checked before use: ``"serial"``, ``"local"`` (the default:
    an embedded LocalCluster), ``"tcp://HOST:PORT"`` (HOST a name, an IPv4 address or an
    IPv6 address in brackets; PORT 1..65535; returned normalised) or ``"dask"`` (the address
    of dask's configuration, ``DASK_SCHEDULER_ADDRESS``, checked the same way). dask's
    configuration is read only when ``"dask"`` is named. One line for anything else."""
    if scheduler is None:
        return LOCAL
    text = str(scheduler).strip()
    if text in (SERIAL, LOCAL):
        return text
    if text == FROM_DASK:
        try:
            import dask
        except ImportError:
            raise SleighError("scheduler: dask is not installed; install the 'dist' extra "
                              "(pip install 'sleigh[dist]') or use --scheduler serial") from None
        configured = dask.config.get("scheduler-address", None)
        if not configured:
            raise SleighError("scheduler: dask: no scheduler address in dask's configuration "
                              "(set DASK_SCHEDULER_ADDRESS=tcp://HOST:PORT)")
        return parse_address(str(configured), "scheduler: dask (DASK_SCHEDULER_ADDRESS)")
    return parse_address(text, "scheduler")


def parse_address(text: str, option: str = "scheduler") -> str:
    """``"tcp://HOST:PORT"`` normalised, or one line naming ``option`` that says what is
    wrong. ``tls://`` is refused (no certificates are passed to dask), as are ``inproc://``,
    ``ws://`` and every other protocol."""
    expected = ("expected serial, local, dask (the address in DASK_SCHEDULER_ADDRESS) or "
                "tcp://HOST:PORT (HOST a name, IPv4 or [IPv6]; PORT 1..65535)")
    scheme, sep, rest = text.partition("://")
    if not sep:
        raise SleighError(f"{option}: {expected}, got {text!r}")
    scheme = scheme.lower()
    if scheme == "tls":
        raise SleighError(f"{option}: {text!r}: tls:// is not supported (sleigh passes no TLS "
                          "certificates to dask); reach the scheduler over tcp://, e.g. "
                          "through an SSH tunnel to tcp://127.0.0.1:PORT")
    if scheme != "tcp":
        raise SleighError(f"{option}: {text!r}: protocol {scheme}:// is not supported; "
                          f"{expected}")
    if rest.startswith("["):
        host, close, tail = rest[1:].partition("]")
        if not close or not tail.startswith(":"):
            raise SleighError(f"{option}: {text!r}: an IPv6 address is written [ADDRESS]:PORT")
        port_text = tail[1:]
        try:
            host = str(ipaddress.IPv6Address(host))
        except ValueError:
            raise SleighError(f"{option}: {text!r}: {host!r} is not an IPv6 address") from None
        shown = f"[{host}]"
    else:
        host, colon, port_text = rest.rpartition(":")
        if not colon:
            raise SleighError(f"{option}: {text!r}: no port; expected tcp://HOST:PORT")
        if ":" in host:
            raise SleighError(f"{option}: {text!r}: an IPv6 address is written "
                              "tcp://[ADDRESS]:PORT")
        if not _valid_host(host):
            raise SleighError(f"{option}: {text!r}: {host!r} is not a host name or IPv4 "
                              "address")
        shown = host.lower()
    if not (port_text.isascii() and port_text.isdigit()) or not 1 <= int(port_text) <= 65535:
        raise SleighError(f"{option}: {text!r}: port {port_text!r}: expected a whole number "
                          "from 1 to 65535")
    return f"tcp://{shown}:{int(port_text)}"


def _valid_host(host: str) -> bool:
    """A dotted IPv4 address, or a DNS name of letters, digits and hyphens (RFC 1123)."""
    if not host or len(host) > 253:
        return False
    if re.fullmatch(r"[0-9.]+", host):
        try:
            ipaddress.IPv4Address(host)
            return True
        except ValueError:
            return False
    return all(_LABEL.fullmatch(label) for label in host.removesuffix(".").split("."))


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
            dash = "127.0.0.1:0" if _has_bokeh() else None
            self.cluster = LocalCluster(n_workers=n, threads_per_worker=self.tpw or 1,
                                        processes=True, dashboard_address=dash,
                                        host="127.0.0.1", silence_logs=logging.ERROR)
            self.client = Client(self.cluster)
        else:
            address = parse_address(self.scheduler)
            try:
                self.client = Client(address, timeout=CONNECT_TIMEOUT)
            except Exception as exc:  # OSError, TimeoutError, CommClosedError, ValueError ...
                why = " ".join(str(exc).split()) or type(exc).__name__
                raise SleighError(f"scheduler: cannot reach {address} "
                                  f"({why[:200]})") from None
        return self

    def describe(self) -> str:
        """``"embedded LocalCluster (2 workers)"`` or ``"tcp://HOST:PORT (3 workers)"``."""
        n = self.n_workers()
        what = "embedded LocalCluster" if self.scheduler == LOCAL else self.scheduler
        return f"{what} ({n} worker{'s' if n != 1 else ''})"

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
        if announce:
            announce(f"scheduler: serial (this process, "
                     f"{threads_per_worker or os.cpu_count() or 1} threads)")
        for a, b in blocks:
            write(a, b, compute_block(spec, a, b, threads=threads_per_worker, backend=backend))
            if progress:
                progress(b - a)
        return
    from dask.distributed import as_completed

    with Cluster(scheduler, workers, threads_per_worker) as cl:
        if announce:
            announce(f"scheduler: {cl.describe()}")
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


def Bar(total: int, already: int = 0, stream=None) -> Reporter:
    """The chart's progress, ``bar(cells_done_now)`` after each block: the one reporter
    (sleigh.core.progress) counting cells from ``already`` (a resumed chart), with rate and
    ETA; a tqdm bar on a terminal, a plain line every 10 s otherwise."""
    return Reporter(total, "chart", done=already, stream=stream, unit="cells")
