"""Continuation of fig55's fixed point in alpha with bifurcation detection, side by side in
one run (docs/continuation.md):

  sleigh       sleigh.analysis.continuation.continuation: pseudo-arclength on the RK8 period
               map (96 steps a period) with its exact derivatives in the state and in alpha
               (the generated Jacobian and parameter_jacobian), fold, branch, flip and
               Neimark-Sacker tests located, escape detection; the map compiled to C
               (sleigh.tangent.parametric, backend "compiled"), and again on CasADi's
               virtual machine (backend "casadi") as a row of its own
  pycont-lite  pycont.arclengthContinuation (matrix-free Newton-Krylov, finite-difference
               Jacobian-vector products, fold and branch-point detection) on G(y, alpha) =
               P(y; alpha) - y with the same RK8 period map (values only, compiled); per
               branch it returns, its points, range and residual are listed
  fsolve       natural-parameter stepping in alpha with scipy.optimize.fsolve (a
               finite-difference Jacobian) on the same map, det(M - I) and det(M + I) of a
               finite-difference monodromy watched for sign changes

Law: transverse, delta = 0.3, mu = 0.1, J = 0.25, from the stable point (0.768, 0.0377) at
alpha = 0.95 (fig55), 200 steps: sleigh both ways from the start (up, it stops where the
branch escapes to infinity, after about 40 steps; down, it passes the fold and follows the
unstable branch for the rest of its 200 steps); pycont-lite both ways too (its default),
with the branches it switches to at the branch point; fsolve upwards. The sleigh rows are
timed ``--repeat`` times (the median is shown), pycont-lite and fsolve once, in one process,
with the building of the map (about 0.2 s for the CasADi step function, and the compiled
library loaded from the cache; the import of casadi is not counted). The residual is
the largest |P(y) - y| over the points returned. pycont-lite runs under ``--budget`` seconds
(default 120) and is reported as not finished beyond it.

    python benchmarks/bench_continue.py [--steps 200] [--budget 120] [--repeat 3] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

import sleigh  # noqa: E402
from sleigh.analysis import continuation as cont  # noqa: E402
from sleigh.tangent.parametric import ParametricMap  # noqa: E402

FIG55 = dict(alpha=0.95, delta=0.3, mu=0.1, J=0.25)
START = np.array([0.768, 0.0377])


class Budget(Exception):
    pass


def _alarm(_sig, _frame):
    raise Budget


def run_sleigh(steps, backend="auto"):
    s = sleigh.load("transverse", **FIG55)
    t = time.perf_counter()
    if backend == "casadi":
        os.environ["SLEIGH_NO_COMPILE"] = "1"
    try:
        r = cont.continuation(s, "alpha", (0.5, 2.0), point=START, direction="both",
                              max_steps=steps)
    finally:
        os.environ.pop("SLEIGH_NO_COMPILE", None)
    dt = time.perf_counter() - t
    b = r.branches[0]
    name = "sleigh" if backend == "auto" else f"sleigh ({backend} VM)"
    return {"name": name, "seconds": dt, "points": len(b.values),
            "alpha": [float(b.values.min()), float(b.values.max())],
            "residual": float(b.residuals.max()), "map_calls": r.map_calls,
            "special": [f"{p.label} {p.value:.6g}" for p in b.special], "stop": b.stop}


def _map():
    s = sleigh.load("transverse", **FIG55)
    pm = ParametricMap(s, ())
    base = s.p.copy()

    def P(y, alpha):
        p = base.copy()
        p[0] = alpha
        return pm.map(y, p, 1)[0]

    return P, pm


def run_pycont(steps, budget):
    try:
        import pycont
    except ImportError:
        return {"name": "pycont-lite", "missing": "pip install pycont-lite"}
    P, pm = _map()

    def G(u, p):
        return P(u, float(p)) - u

    signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(int(budget))
    t = time.perf_counter()
    try:
        res = pycont.arclengthContinuation(G, START.copy(), 0.95, 1e-6, 0.05, 1e-3, steps,
                                           solver_parameters={"tolerance": 1e-10},
                                           verbosity="OFF")
    except Budget:
        return {"name": "pycont-lite", "seconds": time.perf_counter() - t,
                "not_finished": f"stopped at the budget of {budget} s",
                "map_calls": pm.calls}
    finally:
        signal.alarm(0)
    dt = time.perf_counter() - t
    pts, vals, events = [], [], []
    for br in res.branches:
        pts.append(np.asarray(br.u_path))
        vals.append(np.asarray(br.p_path))
    for ev in res.events:
        events.append(f"{ev.kind} {float(ev.p):.6g}")
    U = np.concatenate(pts) if pts else np.zeros((0, 2))
    A = np.concatenate(vals) if vals else np.zeros(0)
    calls = pm.calls
    resid = max((float(np.linalg.norm(G(u, a))) for u, a in zip(U, A, strict=True)),
                default=float("nan"))
    branches = []
    for Ub, Ab in zip(pts, vals, strict=True):
        rb = [float(np.linalg.norm(G(u, a))) for u, a in zip(Ub, Ab, strict=True)]
        branches.append(f"{len(Ab)} points, alpha {Ab.min():.6g}..{Ab.max():.6g}, residual "
                        f"{max(rb):.1e}")
    return {"name": "pycont-lite", "seconds": dt, "points": len(A),
            "alpha": [float(A.min()), float(A.max())] if len(A) else [],
            "residual": resid, "map_calls": calls, "special": events, "branches": branches}


def run_fsolve(steps):
    from scipy.optimize import fsolve

    P, pm = _map()
    t = time.perf_counter()
    y = START.copy()
    alphas = 0.95 + 0.0005 * np.arange(steps)
    events, resid, done = [], 0.0, 0
    prev = None
    for a in alphas:
        y, info, ier, _msg = fsolve(lambda z, a=a: P(z, a) - z, y, xtol=1e-12,
                                    full_output=True)
        if ier != 1:
            events.append(f"fsolve failed at {a:.6g}")
            break
        e = 1e-7
        M = np.column_stack([(P(y + e * d, a) - P(y - e * d, a)) / (2 * e) for d in np.eye(2)])
        tests = np.array([np.linalg.det(M - np.eye(2)), np.linalg.det(M + np.eye(2))])
        if prev is not None:
            for name, g0, g1 in zip(("LP", "PD"), prev, tests, strict=True):
                if g0 * g1 < 0:
                    events.append(f"{name} near {a:.6g}")
        prev = tests
        resid = max(resid, float(np.linalg.norm(P(y, a) - y)))
        done += 1
    dt = time.perf_counter() - t
    return {"name": "fsolve", "seconds": dt, "points": done,
            "alpha": [0.95, float(alphas[done - 1])] if done else [], "residual": resid,
            "map_calls": pm.calls, "special": events}


def _median(run, repeat: int) -> dict:
    """``run()`` ``repeat`` times: its last result with the median time and the spread."""
    rows = [run() for _ in range(max(1, repeat))]
    times = sorted(r["seconds"] for r in rows)
    out = dict(rows[-1], seconds=float(np.median(times)))
    if len(times) > 1:
        out["spread"] = f"median of {len(times)}: {times[0]:.2f}..{times[-1]:.2f} s"
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--budget", type=float, default=120.0)
    ap.add_argument("--repeat", type=int, default=3,
                    help="runs of each sleigh row; the median time is reported (default 3)")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    rows = [_median(lambda: run_sleigh(a.steps), a.repeat),
            _median(lambda: run_sleigh(a.steps, "casadi"), a.repeat),
            run_pycont(a.steps, a.budget), run_fsolve(a.steps)]
    load = os.getloadavg()
    if a.json:
        print(json.dumps({"rows": rows, "load": load}, indent=1))
        return 0
    print(f"continuation of fig55's fixed point in alpha, {a.steps} steps, detection on; "
          f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    base = rows[0].get("seconds")
    for r in rows:
        if "missing" in r:
            print(f"  {r['name']:12s} missing: {r['missing']}")
            continue
        if "not_finished" in r:
            print(f"  {r['name']:12s} {r['seconds']:8.2f} s  not finished: {r['not_finished']} "
                  f"({r['map_calls']} map calls; > {r['seconds'] / base:.0f}x sleigh)")
            continue
        ratio = r["seconds"] / base
        print(f"  {r['name']:12s} {r['seconds']:8.2f} s  ({ratio:6.1f}x sleigh)  "
              f"{r['points']} points, alpha {r['alpha'][0]:.6g}..{r['alpha'][1]:.6g}, "
              f"residual {r['residual']:.1e}, {r['map_calls']} map calls; "
              f"special: {', '.join(r['special']) or 'none'}"
              + (f"; stop: {r['stop']}" if r.get("stop") else "")
              + (f"; {r['spread']}" if r.get("spread") else ""))
        for i, text in enumerate(r.get("branches", [])):
            print(f"  {'':12s}   branch {i + 1}: {text}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
