"""One group of lanes per call of the compiled period map against two interleaved
(``CompiledPeriodMap(..., groups=g)``), in pairs: the same ensemble, one thread pinned to a
core for each pair (the cores in turn), the order alternating from pair to pair, the CPU
time of a 20-period call; the median of the pairs' ratios (one group / two) with its
quartiles, and whether the two give the same bits. On ``transverse`` (the ensemble of
``bench_lyapunov``) and on the benchmark law ``five_points`` (benchmarks/laws/five_points.toml,
generated into a temporary folder), at the steps asked. docs/performance.md, "The kernel".

    python benchmarks/bench_groups.py [--pairs 16] [--transverse 32 64 96] [--five-points 16 32]
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from bench_analyses import five_points_ensemble  # noqa: E402
from bench_lyapunov import ensemble, full_params, map_inputs, peers, pinned  # noqa: E402

import sleigh  # noqa: E402
from sleigh.tangent import compiled  # noqa: E402


def paired(system, y0, steps: int, pairs: int, periods: int = 20) -> dict:
    """The pairs' ratios of CPU times, one group / two, and whether the outputs are equal."""
    y, Q, t0, p, h = map_inputs(system, y0, steps)
    maps = {g: compiled.CompiledPeriodMap(system, steps=steps, threads=1, groups=g)
            for g in (1, 2)}
    outs = {g: m.advance(y, Q, t0, p, h, periods, 1e8, block=2) for g, m in maps.items()}
    same = all(np.array_equal(a, b, equal_nan=True) for a, b in zip(outs[1], outs[2], strict=True))
    cpu = {1: [], 2: []}
    for i in range(pairs):
        with pinned(i):
            for g in (1, 2) if i % 2 == 0 else (2, 1):
                c = time.process_time()
                maps[g].advance(y, Q, t0, p, h, periods, 1e8, block=2)
                cpu[g].append(time.process_time() - c)
    r = np.array(cpu[1]) / np.array(cpu[2])
    return {"median": float(np.median(r)), "q1": float(np.percentile(r, 25)),
            "q3": float(np.percentile(r, 75)), "one": float(np.median(cpu[1])),
            "two": float(np.median(cpu[2])), "same_bits": same}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--pairs", type=int, default=16)
    ap.add_argument("--trajectories", type=int, default=10_000)
    ap.add_argument("--transverse", type=int, nargs="*", default=[32, 64, 96])
    ap.add_argument("--five-points", type=int, nargs="*", default=[16, 32])
    args = ap.parse_args(argv)
    rng = np.random.default_rng(2024)
    print(f"{args.trajectories} members, 20 periods a call, one thread pinned, {args.pairs} "
          f"pairs; load average at start {os.getloadavg()[0]:.2f}")
    print("| law, steps | one group s | two groups s | one / two (quartiles) | bits |")
    print("| --- | ---: | ---: | ---: | --- |")
    cases = []
    if args.transverse:
        P = full_params(ensemble(args.trajectories, rng)[1])
        tr = sleigh.load("transverse", alpha=P[:, 0], delta=peers.DELTA, mu=P[:, 2], J=peers.J,
                         allow_unphysical=True)
        cases += [("transverse", tr, (5.0, 0.0), s) for s in args.transverse]
    if args.five_points:
        fp = five_points_ensemble(args.trajectories, rng)
        cases += [("five_points", fp, (0.5, 0.1), s) for s in args.five_points]
    for name, system, y0, steps in cases:
        r = paired(system, y0, steps, args.pairs)
        print(f"| {name}, {steps} | {r['one']:.3f} | {r['two']:.3f} | {r['median']:.2f} "
              f"({r['q1']:.2f}-{r['q3']:.2f}) | {'the same' if r['same_bits'] else 'DIFFER'} |",
              flush=True)
    print(f"load average at end {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
