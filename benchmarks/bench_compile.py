"""What a user waits for when a law's compiled period map is first built, and what the
compile flags cost at run time: gcc time and kernel time of the period map, for the flags
sleigh uses (``sleigh.tangent.toolchain.CFLAGS``) against plain ``-O3`` and ``-O2``, in one
run. Each variant is compiled into a fresh cache folder; the kernel is timed on the same
ensemble (``--trajectories`` random states near the origin, one thread, 4 periods, a QR
every period), the variants interleaved, medians of ``--repeats``; the states after the
run are compared bit for bit with plain ``-O3``'s.

    python benchmarks/bench_compile.py [--laws three_points deforming_rod transverse]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import sleigh  # noqa: E402
from sleigh.core import registry  # noqa: E402
from sleigh.tangent import compiled, toolchain  # noqa: E402

SLEIGH = toolchain.CFLAGS
COMMON = tuple(f for f in SLEIGH if not f.startswith(("-O", "-fno-gcse")))
VARIANTS = {"sleigh": SLEIGH, "-O3": ("-O3", *COMMON), "-O2": ("-O2", *COMMON)}


def _system(law: str):
    entry = registry.find(law)
    form = entry.forms[-1]
    names = entry.data["forms"][form]["parameters"]
    return sleigh.load(law, form=form, allow_unphysical=True, **{n: 0.2 for n in names}), form


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--laws", nargs="+", default=["three_points", "deforming_rod", "transverse"])
    ap.add_argument("--trajectories", type=int, default=2048)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--steps", type=int, default=32)
    args = ap.parse_args(argv)
    print(f"load average {os.getloadavg()[0]:.1f}; {os.cpu_count()} cores; {toolchain.compiler()}")
    print("| law, form | flags | gcc s | kernel s (median) | kernel / -O3 | states equal -O3 |")
    print("| --- | --- | ---: | ---: | ---: | --- |")
    for law in args.laws:
        s, form = _system(law)
        maps, build = {}, {}
        with tempfile.TemporaryDirectory() as tmp:
            for name, flags in VARIANTS.items():
                toolchain.CFLAGS = flags
                os.environ["SLEIGH_CACHE_DIR"] = str(Path(tmp) / name.strip("-"))
                compiled._LOADED.clear()
                t = time.perf_counter()
                maps[name] = compiled.CompiledPeriodMap(s, steps=args.steps, threads=1)
                build[name] = time.perf_counter() - t
            toolchain.CFLAGS = SLEIGH
            n, N = s.dimension, args.trajectories
            y = np.random.default_rng(0).normal(0.0, 0.1, (N, n))
            Q = np.broadcast_to(np.eye(n), (N, n, n)).copy()
            p = np.tile(np.full(len(s.parameters), 0.2), (N, 1))
            per = s.period or 1.0
            times = {name: [] for name in maps}
            out = {}
            for _ in range(args.repeats):
                for name, m in maps.items():
                    t = time.perf_counter()
                    out[name] = m.advance(y, Q, 0.0, p, per / args.steps, 4, 1e6, 1)[0]
                    times[name].append(time.perf_counter() - t)
        ref = statistics.median(times["-O3"])
        for name in maps:
            med = statistics.median(times[name])
            same = "yes" if np.array_equal(out[name], out["-O3"], equal_nan=True) else \
                f"no ({np.nanmax(abs(out[name] - out['-O3'])):.1e})"
            print(f"| {law}, {form} | {name} | {build[name]:.1f} | {med:.4f} | {med / ref:.2f} | {same} |",
                  flush=True)
    print(f"sleigh's flags: {' '.join(SLEIGH)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
