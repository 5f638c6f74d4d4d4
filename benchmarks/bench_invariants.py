"""Wall time of ``sleigh verify transverse`` and of the invariant search
(``sleigh invariants transverse --degree N``, N = 2 and 3): the median of three runs, each a
separate process, so that every run derives from scratch with cold sympy caches.

    .venv/bin/python benchmarks/bench_invariants.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time

CASES = [
    ("sleigh verify transverse", ["verify", "transverse"]),
    ("sleigh invariants transverse --degree 2", ["invariants", "transverse", "--degree", "2"]),
    ("sleigh invariants transverse --degree 3", ["invariants", "transverse", "--degree", "3"]),
]


def timed(args: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "sleigh.cli", *args], check=True,
                   stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    print(f"{'command':<44} {'median':>8} {'min':>8} {'max':>8}  (seconds, {args.repeat} runs)")
    for label, cmd in CASES:
        times = [timed(cmd) for _ in range(args.repeat)]
        print(f"{label:<44} {statistics.median(times):8.1f} {min(times):8.1f} {max(times):8.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
