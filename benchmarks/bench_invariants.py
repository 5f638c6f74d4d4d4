"""Wall time of ``sleigh verify transverse`` and of the invariant search on the shipped
laws (``sleigh invariants LAW --degree N``): the median of three runs, each a separate
process, so that every run derives from scratch with cold sympy caches. Each row shows its
target and the time of the search before the ring of several angles and the modular
screening (measured on the same 2-core machine; "-" where it did not end or could not run).

    .venv/bin/python benchmarks/bench_invariants.py [--repeat 3] [--only SUBSTRING]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time

#: (label, arguments, target s or None, before s or None: see the module docstring)
CASES = [
    ("sleigh verify transverse", ["verify", "transverse"], None, 9.4),
    ("sleigh invariants transverse --degree 2", ["invariants", "transverse", "--degree", "2"],
     None, 4.9),
    ("sleigh invariants transverse --degree 3", ["invariants", "transverse", "--degree", "3"],
     3.0, 6.7),
    ("sleigh invariants rotor --degree 1", ["invariants", "rotor", "--degree", "1"], None, 66.7),
    ("sleigh invariants rotor --degree 2", ["invariants", "rotor", "--degree", "2"], 60.0, None),
    ("sleigh invariants swinging_rotor --degree 2",
     ["invariants", "swinging_rotor", "--degree", "2"], None, None),
    ("sleigh invariants three_points --degree 1",
     ["invariants", "three_points", "--degree", "1"], 60.0, None),
    ("sleigh invariants three_points --degree 2",
     ["invariants", "three_points", "--degree", "2"], 300.0, None),
]


def timed(args: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "sleigh.cli", *args], check=True,
                   stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--only", default="", help="run only the rows whose label holds this")
    args = ap.parse_args(argv)
    print(f"{'command':<46} {'median':>8} {'min':>8} {'max':>8} {'target':>8} {'before':>8} "
          f"{'x faster':>8}  (seconds, {args.repeat} runs)")
    for label, cmd, target, before in CASES:
        if args.only not in label:
            continue
        times = [timed(cmd) for _ in range(args.repeat)]
        med = statistics.median(times)
        ratio = f"{before / med:8.1f}" if before else f"{'-':>8}"
        print(f"{label:<46} {med:8.1f} {min(times):8.1f} {max(times):8.1f} "
              f"{(f'< {target:g}' if target else '-'):>8} {(f'{before:g}' if before else '-'):>8} "
              f"{ratio}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
