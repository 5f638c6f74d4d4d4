"""Time to a least-effort manoeuvre (docs/optimize.md), side by side in one run: IPOPT on the
multiple-shooting NLP (sleigh.optimize_steer) against scipy's SLSQP on single shooting by
the adaptive simulator, the script one would write without the toolkit.

Problem: the example "circle -> straight line" of docs/optimize.md. The law is slider
(m_s = 1, I_s = 0.1, d1 = 0, m_p = 0.25, a = 0.3, Omega = 2 pi), with (h, b) in
[-0.3, 0.3]^2 in each of 6 periods. The start is v1 = 1, omega = 0.5 (the circle of
radius 2); the target is the pose (4, 2.7, 0.97) with omega = 0 at the end.

  IPOPT   sleigh.optimize_steer: 8 shooting intervals x 4 RK8 steps a period, exact
          derivatives by CasADi; timed from the call (NLP built, initial guess, solve,
          adaptive re-simulation)
  SLSQP   scipy.optimize.minimize(method="SLSQP") over the 12 gait parameters; the four
          terminal conditions are equality constraints, evaluated by
          sleigh.optimize.steer.resimulate (solve_ivp DOP853 at ``--rtol``, period by
          period); the effort is the same trapezoidal rule; gradients by scipy's finite
          differences; start: the middle of the box, as for IPOPT

Every schedule is re-simulated at rtol 1e-11, and its miss and effort are printed with it.

``--sweep N``: instead, how reliably IPOPT reaches reachable targets. N random schedules
(gaits uniform in the box, seed 3) of 4, 6 and 10 periods from the same circle; the target
is the pose each reaches (with its end omega as a condition for 6 and 10 periods), and
IPOPT starts from the default guess. Printed: iterations, seconds, the least effort over
the random schedule's, and the miss.

    python benchmarks/bench_steer.py [--rtol 1e-9] [--maxiter 200] [--sweep N] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

LAW = "slider"
FIXED = {"m_s": 1.0, "I_s": 0.1, "d1": 0.0, "m_p": 0.25, "a": 0.3, "Omega": 2 * np.pi}
VARY = {"h": (-0.3, 0.3), "b": (-0.3, 0.3)}
START = {"v1": 1.0, "omega": 0.5}
TARGET = (4.0, 2.7, 0.97)
END = {"omega": 0.0}
PERIODS = 6


def check(schedule, y0):
    """(effort, miss, end omega) of a schedule by the adaptive integrator at rtol 1e-11."""
    from sleigh.optimize.steer import resimulate

    _, y, q, effort, _, s = resimulate(LAW, schedule, FIXED, y0, form="dimensional")
    miss = max(abs(q[-1, 1] - TARGET[0]), abs(q[-1, 2] - TARGET[1]), abs(q[-1, 0] - TARGET[2]))
    return effort, float(miss), float(s.velocities(0.0, y[-1])[1])


def sweep(n: int, as_json: bool) -> int:
    import sleigh
    from sleigh.optimize import OptimizationFailed, optimize_steer
    from sleigh.optimize.steer import resimulate, state_from_velocities

    s = sleigh.load(LAW, **FIXED, h=0.0, b=0.0)
    y0 = state_from_velocities(s, START)
    rows = []
    for periods, with_end, lo in ((4, False, 0.25), (6, True, 0.3), (10, True, 0.3)):
        rng = np.random.default_rng(3)
        for trial in range(n):
            sched = [{k: float(rng.uniform(-lo, lo)) for k in ("h", "b")}
                     for _ in range(periods)]
            _, y, q, effort, _, s_end = resimulate(LAW, sched, FIXED, y0, form="dimensional",
                                                   samples=64)
            end = {"omega": float(s_end.velocities(0.0, y[-1])[1])} if with_end else None
            t0 = time.perf_counter()
            try:
                r = optimize_steer(LAW, vary=VARY, fixed=FIXED, y0=y0, periods=periods,
                                   to=(q[-1, 1], q[-1, 2], q[-1, 0]), end=end)
                row = {"periods": periods, "trial": trial, "ok": True,
                       "iterations": r.iterations, "ratio": r.effort / effort, "miss": r.miss}
            except OptimizationFailed as exc:
                row = {"periods": periods, "trial": trial, "ok": False, "reason": str(exc)}
            row["seconds"] = time.perf_counter() - t0
            rows.append(row)
            if not as_json:
                print(f"{periods:3d} periods, trial {trial}: " + (
                    f"{row['iterations']} iterations, {row['seconds']:.2f} s, effort "
                    f"{row['ratio']:.2f} of the random schedule's, miss {row['miss']:.1g}"
                    if row["ok"] else f"FAILED {row['reason']}"), flush=True)
    ok = [r for r in rows if r["ok"]]
    if as_json:
        print(json.dumps({"rows": rows, "load": os.getloadavg()[0]}, indent=2))
    elif ok:
        print(f"solved {len(ok)} of {len(rows)}; iterations {min(r['iterations'] for r in ok)}"
              f" to {max(r['iterations'] for r in ok)}; effort ratio "
              f"{min(r['ratio'] for r in ok):.2f} to {max(r['ratio'] for r in ok):.2f}; "
              f"largest miss {max(r['miss'] for r in ok):.1g} (load average "
              f"{os.getloadavg()[0]:.2f})")
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rtol", type=float, default=1e-9, help="SLSQP's simulator tolerance")
    ap.add_argument("--maxiter", type=int, default=200, help="SLSQP iterations")
    ap.add_argument("--sweep", type=int, default=0, help="random reachable targets per kind")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    if args.sweep:
        return sweep(args.sweep, args.json)

    from scipy.optimize import minimize

    import sleigh
    from sleigh.optimize import optimize_steer
    from sleigh.optimize.steer import resimulate, state_from_velocities

    names = list(VARY)
    s = sleigh.load(LAW, **FIXED, h=0.0, b=0.0)
    y0 = state_from_velocities(s, START)
    rows = []

    t0 = time.perf_counter()
    r = optimize_steer(LAW, vary=VARY, fixed=FIXED, start=START, to=TARGET, end=END,
                       periods=PERIODS)
    rows.append({"method": "IPOPT (sleigh.optimize_steer)", "seconds": time.perf_counter() - t0,
                 "evaluations": f"{r.iterations} iterations", "status": r.status,
                 "schedule": r.schedule})

    def schedule_of(w):
        return [{n: float(w[2 * k + i]) for i, n in enumerate(names)} for k in range(PERIODS)]

    cache = {}
    calls = [0]

    def simulate(w):
        key = tuple(np.round(w, 15))
        if key not in cache:
            calls[0] += 1
            _, y, q, effort, _, s_end = resimulate(LAW, schedule_of(w), FIXED, y0,
                                                   form="dimensional", samples=32,
                                                   rtol=args.rtol, atol=args.rtol * 1e-2)
            cache[key] = (effort, np.array([q[-1, 1] - TARGET[0], q[-1, 2] - TARGET[1],
                                            q[-1, 0] - TARGET[2],
                                            s_end.velocities(0.0, y[-1])[1] - END["omega"]]))
        return cache[key]

    w0 = np.zeros(2 * PERIODS)
    bounds = [VARY[n] for _ in range(PERIODS) for n in names]
    t0 = time.perf_counter()
    res = minimize(lambda w: simulate(w)[0], w0, method="SLSQP", bounds=bounds,
                   constraints=[{"type": "eq", "fun": lambda w: simulate(w)[1]}],
                   options={"maxiter": args.maxiter, "ftol": 1e-10})
    rows.append({"method": "scipy SLSQP (single shooting)", "seconds": time.perf_counter() - t0,
                 "evaluations": f"{calls[0]} simulations", "status": res.message,
                 "schedule": schedule_of(res.x)})

    for row in rows:
        row["effort"], row["miss"], row["end_omega"] = check(row["schedule"], y0)
    load = os.getloadavg()[0]
    if args.json:
        print(json.dumps({"rows": rows, "load": load}, indent=2, default=float))
        return 0
    print(f"circle -> straight line on {LAW}, {PERIODS} periods, (h, b) in [-0.3, 0.3]^2 "
          f"(load average {load:.2f})")
    print(f"{'method':32} {'seconds':>8} {'evaluations':>16} {'effort':>12} {'miss':>9} "
          f"{'end omega':>10}  status")
    for row in rows:
        print(f"{row['method']:32} {row['seconds']:8.2f} {row['evaluations']:>16} "
              f"{row['effort']:12.6f} {row['miss']:9.2g} {row['end_omega']:10.2g}  "
              f"{row['status']}")
    ipopt, peer = rows[0]["seconds"], rows[1]["seconds"]
    print(f"SLSQP / IPOPT time: {peer / ipopt:.1f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
