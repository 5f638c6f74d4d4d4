"""Time to the optimal gait of the reaction-wheel sleigh (docs/optimize.md), side by side in
one run: IPOPT on the multiple-shooting NLP (sleigh.optimize_gait) against scipy.optimize
on a simulate-based objective.

Problem: reaction_wheel (dimensional; m_s = 1.5, I_z = 0.00975, J_r = 0.001, c_s = 0.85,
c_w = 0.5, the values of docs/rotors.md), the mean forward speed <v1> over the limit cycle,
maximised over the torque frequency Omega in [10, 40] and the distance b of the centre of
mass in [0.005, 0.05] under the torque bound A <= 45 (the torque on the platform is
-A sin(Omega t); the law has one harmonic, so the second varied parameter is b). A is
varied in [5, 45] as well: the bound must come out active.

  IPOPT          sleigh.optimize_gait: 16 shooting intervals x 4 RK8 steps a period, exact
                 derivatives by CasADi; timed from the call (NLP built, initial guess, solve,
                 adaptive re-simulation)
  Nelder-Mead    scipy.optimize.minimize(method="Nelder-Mead", bounds=...) on
                 sleigh.optimize.simulate_objective (solve_ivp DOP853 at rtol 1e-9 from the
                 last evaluation's cycle state, in runs of 10 periods until two period
                 samples agree to 1e-10, then the mean of v1 over one period sampled 64
                 times); start: the middle of the box
  differential   scipy.optimize.differential_evolution on the same objective (seed 0,
  evolution      ``--popsize``, ``--maxiter``, no polish)

Every optimum is evaluated again by the same simulator from rest, so the speeds compare.
The machine is shared: the load average is printed with the numbers.

    python benchmarks/bench_optimize.py [--maxfev 150] [--popsize 5] [--maxiter 8] [--json]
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

LAW = "reaction_wheel"
FIXED = {"m_s": 1.5, "I_z": 0.00975, "J_r": 0.001, "c_s": 0.85, "c_w": 0.5}
VARY = {"Omega": (10.0, 40.0), "b": (0.005, 0.05), "A": (5.0, 45.0)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--maxfev", type=int, default=150, help="Nelder-Mead evaluations")
    ap.add_argument("--popsize", type=int, default=5, help="differential evolution popsize")
    ap.add_argument("--maxiter", type=int, default=8, help="differential evolution generations")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()

    from scipy.optimize import differential_evolution, minimize

    from sleigh.optimize import optimize_gait, simulate_objective

    names = list(VARY)
    lo = np.array([v[0] for v in VARY.values()])
    hi = np.array([v[1] for v in VARY.values()])
    rows = []
    load0 = os.getloadavg()[0]
    if not args.json:
        print(f"{LAW}: max <v1> over Omega in {VARY['Omega']}, b in {VARY['b']}, A in "
              f"{VARY['A']} (torque bound 45); load average {load0:.2f} at the start")
        print(f"{'method':<30} {'seconds':>8} {'evals':>6} {'Omega':>10} {'b':>10} {'A':>8} "
              f"{'<v1>':>14}  note", flush=True)

    def report(row):
        # the same simulator, from rest, at every optimum, so the speeds compare
        row["speed"] = simulate_objective(LAW, dict(FIXED, **row["optimum"]), rtol=1e-11,
                                          atol=1e-12)[0]
        rows.append(row)
        if not args.json:
            o = row["optimum"]
            print(f"{row['method']:<30} {row['seconds']:8.2f} {row['evaluations']:6d} "
                  f"{o['Omega']:10.6f} {o['b']:10.7f} {o['A']:8.4f} {row['speed']:14.10f}  "
                  f"{row['note']}", flush=True)

    t0 = time.perf_counter()
    r = optimize_gait(LAW, vary=VARY, fixed=FIXED, objective="mean-speed", starts=1)
    report({"method": "IPOPT (sleigh.optimize_gait)", "seconds": time.perf_counter() - t0,
            "evaluations": r.iterations, "optimum": r.optimum, "reported": r.value,
            "note": f"{r.status}; re-simulated {r.resimulated:.10g}"})

    state = {"y": None, "n": 0}

    def speed(x):
        state["n"] += 1
        params = dict(FIXED, **dict(zip(names, np.clip(x, lo, hi), strict=True)))
        v, y, _ = simulate_objective(LAW, params, y0=state["y"], samples=64, chunk=10,
                                     rtol=1e-9, atol=1e-10)
        if np.all(np.isfinite(y)):
            state["y"] = y
        return -v

    t0 = time.perf_counter()
    nm = minimize(speed, 0.5 * (lo + hi), method="Nelder-Mead", bounds=list(zip(lo, hi, strict=True)),
                  options={"maxfev": args.maxfev, "xatol": 1e-6, "fatol": 1e-9})
    report({"method": "scipy Nelder-Mead", "seconds": time.perf_counter() - t0,
            "evaluations": state["n"], "optimum": dict(zip(names, nm.x.tolist(), strict=True)),
            "reported": -nm.fun, "note": nm.message})

    state.update(y=None, n=0)
    t0 = time.perf_counter()
    de = differential_evolution(speed, list(zip(lo, hi, strict=True)), seed=0,
                                popsize=args.popsize, maxiter=args.maxiter, polish=False,
                                tol=1e-8)
    report({"method": "scipy differential_evolution", "seconds": time.perf_counter() - t0,
            "evaluations": state["n"], "optimum": dict(zip(names, de.x.tolist(), strict=True)),
            "reported": -de.fun, "note": de.message})

    if args.json:
        print(json.dumps({"rows": rows, "load": os.getloadavg()}, indent=2, default=str))
    else:
        print(f"load average {os.getloadavg()[0]:.2f} at the end")
    return 0


if __name__ == "__main__":
    sys.exit(main())
