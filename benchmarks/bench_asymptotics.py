"""``sleigh asymptotics`` on every shipped law, each in a fresh process (part of ``make
bench-derive``). Target: each law in < 30 s, or one line "does not apply: ..." naming why
(docs/asymptotics.md). Reported: the median wall time of ``--repeat`` runs (imports and the
derivation included, as a user waits), the regime, exponent and region, or the reason.

    .venv/bin/python benchmarks/bench_asymptotics.py            # every shipped law, 3 runs
    .venv/bin/python benchmarks/bench_asymptotics.py --repeat 1 --only transverse
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
TARGET_S = 30.0
SLEIGH = [sys.executable, "-m", "sleigh.cli"]


def run_once(law: str, timeout: float) -> tuple[float, int, str]:
    t0 = time.perf_counter()
    try:
        p = subprocess.run([*SLEIGH, "asymptotics", law, "--json"], capture_output=True,
                           text=True, cwd=REPO, timeout=timeout)
    except subprocess.TimeoutExpired:
        return time.perf_counter() - t0, -1, ""
    return time.perf_counter() - t0, p.returncode, p.stdout


def describe(rc: int, out: str) -> str:
    if rc == -1:
        return "stopped at the cap"
    try:
        d = json.loads(out)
    except json.JSONDecodeError:
        return f"exit {rc}: {out.strip()[:100]}"
    if not d.get("applies"):
        return f"does not apply: {d['why']}"
    if d["regime"] == "linear":
        return f"linear growth, slope {d['c']}"
    if d["regime"] == "vanishing":
        return "every mean vanishes to the order used"
    region = d["region"]["text"] if d.get("region") else ""
    drag = f"; with drag, mean {d['balance']}" if d.get("balance") else ""
    return f"k = {d['exponent']}; {region}{drag}"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--only", action="append")
    ap.add_argument("--cap", type=float, default=120.0, help="seconds before a run is stopped")
    args = ap.parse_args()
    sys.path.insert(0, str(REPO))
    import derive

    laws = args.only or derive.shipped_laws()
    print(f"sleigh asymptotics LAW --json, fresh processes, median of {args.repeat}; load "
          f"average {os.getloadavg()[0]:.2f}; target < {TARGET_S:g} s each")
    print(f"{'law':18s} {'median s':>9s} {'runs s':>22s}  {'ok':3s} result")
    bad = 0
    for law in laws:
        runs = [run_once(law, args.cap) for _ in range(args.repeat)]
        times = [r[0] for r in runs]
        med = statistics.median(times)
        rc, out = runs[-1][1], runs[-1][2]
        ok = med < TARGET_S and rc in (0, 1)
        bad += not ok
        text = describe(rc, out)
        print(f"{law:18s} {med:9.2f} {', '.join(f'{x:.2f}' for x in times):>22s}  "
              f"{'yes' if ok else 'NO':3s} {text[:160]}", flush=True)
    print(f"{len(laws) - bad} of {len(laws)} laws within the target")
    return 0 if bad == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
