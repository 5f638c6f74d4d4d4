"""Two builds of the compiled period map against each other, in pairs: one group of lanes
per call against two interleaved (``--compare groups``: ``CompiledPeriodMap(...,
groups=g)``), or the equal values of the field computed once against as the generated
functions write them (``--compare merge``: ``merge=True`` / ``False``). The same ensemble,
one thread pinned to a core for each pair (the cores in turn), the order alternating from
pair to pair, the CPU time of a 20-period call; the median of the pairs' ratios (the first
build / the second) with its quartiles, and whether the two give the same bits (else their
largest difference relative to max(1, |y|) in the state and the largest exponent's
log-sums; the smaller ones' log-sums of a strongly contracting map are ill-conditioned). On
``transverse`` (the ensemble of ``bench_lyapunov``) and on the benchmark law
``five_points`` (benchmarks/laws/five_points.toml, generated into a temporary folder), at
the steps asked. docs/performance.md, "The kernel".

    python benchmarks/bench_variants.py [--compare groups|merge] [--pairs 16]
                                        [--transverse 32 64 96] [--five-points 16 32]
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

#: the two builds compared: (label, options) each, the first over the second
BUILDS = {"groups": (("one group", {"groups": 1}), ("two groups", {"groups": 2})),
          "merge": (("merged", {"merge": True}), ("apart", {"merge": False}))}


def paired(system, y0, steps: int, pairs: int, builds, periods: int = 20) -> dict:
    """The pairs' ratios of CPU times, the first build / the second, and how far apart
    their outputs are (0: the same bits)."""
    y, Q, t0, p, h = map_inputs(system, y0, steps)
    maps = [compiled.CompiledPeriodMap(system, steps=steps, threads=1, **opts)
            for _label, opts in builds]
    outs = [m.advance(y, Q, t0, p, h, periods, 1e8, block=2) for m in maps]
    same = all(np.array_equal(a, b, equal_nan=True) for a, b in zip(*outs, strict=True))
    apart = max(float(np.nanmax(np.abs(a - b) / np.maximum(1.0, np.abs(b))))
                for a, b in ((outs[0][0], outs[1][0]), (outs[0][2][..., 0], outs[1][2][..., 0])))
    cpu: list[list[float]] = [[], []]
    for i in range(pairs):
        with pinned(i):
            for k in (0, 1) if i % 2 == 0 else (1, 0):
                c = time.process_time()
                maps[k].advance(y, Q, t0, p, h, periods, 1e8, block=2)
                cpu[k].append(time.process_time() - c)
    r = np.array(cpu[0]) / np.array(cpu[1])
    return {"median": float(np.median(r)), "q1": float(np.percentile(r, 25)),
            "q3": float(np.percentile(r, 75)), "first": float(np.median(cpu[0])),
            "second": float(np.median(cpu[1])), "same_bits": same, "apart": apart}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--compare", choices=sorted(BUILDS), default="groups")
    ap.add_argument("--pairs", type=int, default=16)
    ap.add_argument("--trajectories", type=int, default=10_000)
    ap.add_argument("--transverse", type=int, nargs="*", default=[32, 64, 96])
    ap.add_argument("--five-points", type=int, nargs="*", default=[16, 32])
    args = ap.parse_args(argv)
    builds = BUILDS[args.compare]
    (a, _), (b, _) = builds
    rng = np.random.default_rng(2024)
    print(f"{args.trajectories} members, 20 periods a call, one thread pinned, {args.pairs} "
          f"pairs; load average at start {os.getloadavg()[0]:.2f}")
    print(f"| law, steps | {a} s | {b} s | {a} / {b} (quartiles) | bits |")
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
        r = paired(system, y0, steps, args.pairs, builds)
        bits = "the same" if r["same_bits"] else (
            f"differ, by {r['apart']:.1e} in the state and the largest exponent")
        print(f"| {name}, {steps} | {r['first']:.3f} | {r['second']:.3f} | {r['median']:.2f} "
              f"({r['q1']:.2f}-{r['q3']:.2f}) | {bits} |", flush=True)
    print(f"load average at end {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
