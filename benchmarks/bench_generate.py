"""Time of the generate pipeline, each step in a fresh process.

Measured, for every shipped law at once:

generate
    ``sleigh generate --out TMP`` (derive, verify the claims, emit code and reports; the
    stored search results are not in TMP, so nothing is read from generated/).
check
    ``sleigh generate --check`` (the same in memory, compared with generated/).
check-search
    ``sleigh invariants --report --check`` (the digests of the stored search results).

With ``--baseline REV`` the same ``generate --out`` is timed on the tree of a git revision
(extracted with ``git archive`` into a temporary folder), in the same session, so that the
two numbers come from the same machine under the same load.

Reported: the median over ``--repeat`` runs (default 1: each run takes a minute or more on a
2-core machine) of the wall time and of the CPU time of the process and its children
(user + sys; on a machine shared with other work the CPU time is the steadier number).

    python benchmarks/bench_generate.py [--repeat N] [--baseline REV] [--jobs N]
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def _timed(argv, cwd: Path, env: dict) -> tuple[float, float]:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(argv, cwd=cwd, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(argv)} failed ({proc.returncode}):\n{proc.stderr[-2000:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def _measure(name, argv, cwd, env, repeat) -> tuple[str, float, float]:
    runs = [_timed(argv, cwd, env) for _ in range(repeat)]
    return (name, statistics.median(w for w, _ in runs), statistics.median(c for _, c in runs))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--baseline", help="a git revision to time `generate --out` on as well")
    ap.add_argument("--jobs", type=int, help="SLEIGH_JOBS for this tree (default: all cores)")
    args = ap.parse_args()
    env = dict(os.environ, PYTHONPATH=str(REPO))
    if args.jobs:
        env["SLEIGH_JOBS"] = str(args.jobs)
    py = [sys.executable, "-m", "sleigh.cli"]
    rows = []
    with tempfile.TemporaryDirectory(prefix="bench-generate-") as tmp:
        if args.baseline:
            old = Path(tmp) / "baseline"
            old.mkdir()
            archive = subprocess.run(["git", "archive", args.baseline], cwd=REPO, check=True,
                                     capture_output=True).stdout
            subprocess.run(["tar", "-x", "-C", str(old)], input=archive, check=True)
            old_env = dict(os.environ, PYTHONPATH=str(old))
            rows.append(_measure(f"generate --out (baseline {args.baseline})",
                                 py + ["generate", "--out", str(Path(tmp) / "out-old")], old,
                                 old_env, args.repeat))
        rows.append(_measure("generate --out", py + ["generate", "--out", str(Path(tmp) / "out")],
                             REPO, env, args.repeat))
        rows.append(_measure("generate --check", py + ["generate", "--check"], REPO, env,
                             args.repeat))
        rows.append(_measure("invariants --report --check",
                             py + ["invariants", "--report", "--check"], REPO, env, args.repeat))
    print(f"{'step':<42} {'wall s':>8} {'cpu s':>8}   (median of {args.repeat}, "
          f"{os.cpu_count()} cores, load {os.getloadavg()[0]:.1f})")
    for name, wall, cpu in rows:
        print(f"{name:<42} {wall:>8.1f} {cpu:>8.1f}")


if __name__ == "__main__":
    main()
