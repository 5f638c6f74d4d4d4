"""Limits before work: the memory a run will need, estimated from the arrays it allocates,
checked against a limit before anything is computed (DESIGN.md, "Trust").

The limit is ``SLEIGH_MEMORY_LIMIT`` when set (bytes, or a size such as ``8GiB``,
``512MiB``, ``2GB``, ``1.5e9``), else :data:`FRACTION` of the memory the machine has
available (``MemAvailable`` of ``/proc/meminfo``, else its physical memory). Over the limit,
:func:`check_memory` refuses in one line (a :class:`~sleigh.core.errors.ParameterError`)
that gives the estimate, the limit and what to lower.

The estimates (where each run allocates) live beside the code that allocates:
``sleigh.charts.grid`` (a chart), ``sleigh.analysis.lyapunov`` (a spectrum),
``sleigh.tangent.sampled`` (sampled trajectories: growth, poincare, diffusion, ...),
``sleigh.integrate`` (a time series) and ``sleigh.cli.dynamics`` (``simulate``'s output).
"""

from __future__ import annotations

import math
import os
import re

from sleigh.core.errors import ParameterError, SleighError

ENV = "SLEIGH_MEMORY_LIMIT"
#: the share of the available memory one run may plan to use, where ENV is not set
FRACTION = 0.5

_UNITS = {"": 1, "b": 1, "k": 10**3, "kb": 10**3, "m": 10**6, "mb": 10**6, "g": 10**9,
          "gb": 10**9, "t": 10**12, "tb": 10**12, "kib": 2**10, "mib": 2**20, "gib": 2**30,
          "tib": 2**40}


def parse_size(text: str, name: str = ENV) -> int:
    """``"8GiB"`` -> 8589934592; bytes, or a number with a unit (B, kB, MB, GB, TB, KiB,
    MiB, GiB, TiB; case-insensitive). One line naming ``name`` when it is not a size."""
    m = re.fullmatch(r"\s*([0-9]*\.?[0-9]+(?:[eE][+-]?[0-9]+)?)\s*([A-Za-z]*)\s*", str(text))
    unit = m.group(2).lower() if m else ""
    if not m or unit not in _UNITS:
        raise SleighError(f"{name}={text!r}: expected a memory size such as 8GiB, 512MiB, "
                          "2GB or a number of bytes")
    value = float(m.group(1)) * _UNITS[unit]
    if not math.isfinite(value) or value < 1:
        raise SleighError(f"{name}={text!r}: expected a positive memory size")
    return int(value)


def available_memory() -> int | None:
    """Bytes the machine has available now (``MemAvailable``), else its physical memory;
    None where neither can be read."""
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_PHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (AttributeError, OSError, ValueError):
        return None


def memory_limit() -> tuple[float, str]:
    """``(bytes, where it comes from)``: ``SLEIGH_MEMORY_LIMIT``, else :data:`FRACTION` of
    the available memory (no limit where that cannot be read)."""
    text = os.environ.get(ENV, "").strip()
    if text:
        return float(parse_size(text)), f"{ENV}={text}"
    avail = available_memory()
    if avail is None:
        return math.inf, "no limit: the available memory is unknown"
    return FRACTION * avail, (f"{FRACTION:g} of the {fmt_bytes(avail)} available; "
                              f"{ENV} sets it")


def fmt_bytes(n: float) -> str:
    """``8.0e9`` -> ``"7.45 GiB"``."""
    n = float(n)
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if abs(n) < 1024 or unit == "PiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.3g} {unit}"
        n /= 1024
    return f"{n:.3g} EiB"  # pragma: no cover


def check_memory(needed: float, what: str, lower: str) -> None:
    """Refuse a run that would need more than the limit: one line with ``what`` (the run,
    e.g. ``"lyapunov: 1000000000 periods"``), the estimate, the limit and ``lower`` (what to
    lower, e.g. ``"periods"``)."""
    limit, source = memory_limit()
    if needed > limit:
        raise ParameterError(f"{what} need about {fmt_bytes(needed)} of memory, over the "
                             f"limit of {fmt_bytes(limit)} ({source}); lower {lower}")


__all__ = ["ENV", "FRACTION", "available_memory", "check_memory", "fmt_bytes",
           "memory_limit", "parse_size"]
