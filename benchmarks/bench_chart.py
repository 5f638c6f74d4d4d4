"""The chart of the paper's panel (e), side by side in one run: serial compiled, a dask
LocalCluster, and the peer way (a loop of jitcode_lyap, one cell after another).

Chart: the transverse law over (mu, alpha) in [0.01, 0.99] x [0, 2], delta = 0.3, J = 0.25,
from Z = (5, 0), ``--periods`` (1000) measured after ``--transient`` (200) periods, RK8 with
48 steps a period (sleigh.chart's defaults).

  serial compiled   sleigh.chart(scheduler="serial"): this process, the compiled kernel on
                    every core (threads)
  LocalCluster      sleigh.chart(scheduler="local", workers=2): 2 worker processes, one
                    thread each; the cluster's start-up is timed apart
  jitcode_lyap      jitcode's Lyapunov integrator (compiled C, dop853 at rtol 1e-9, QR every
                    period, as the peer studies do it), compiled once with the parameters as
                    control parameters, run cell by cell on a sample of cells and
                    extrapolated per cell (its cost does not depend on the other cells)

The cost per cell is also measured as the grid grows (50^2, 100^2, 200^2, serial): it should
stay flat. The machine is shared: the load average is printed with the numbers.

    python benchmarks/bench_chart.py [--cells 200] [--periods 1000] [--transient 200]
        [--sample 6] [--png docs/chart.png]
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

FIXED = {"delta": 0.3, "J": 0.25}
TWO_PI = 2 * np.pi


def chart(n, periods, transient, **kw):
    import sleigh

    t = time.perf_counter()
    ds = sleigh.chart("transverse", x=("mu", 0.01, 0.99, n), y=("alpha", 0.0, 2.0, n),
                      fixed=FIXED, y0=(5.0, 0.0), periods=periods, transient=transient, **kw)
    return ds, time.perf_counter() - t


def local_cluster_startup(workers=2) -> float:
    from dask.distributed import Client, LocalCluster

    t = time.perf_counter()
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cl, Client(cl):
        pass
    return time.perf_counter() - t


def jitcode_cells(cells, periods, transient):
    """lambda1 of each (mu, alpha) by jitcode_lyap; returns (lambda1s, seconds per cell,
    compile seconds)."""
    import symengine
    from jitcode import jitcode_lyap, t, y

    mu, al = symengine.symbols("mu alpha")
    de, J = FIXED["delta"], FIXED["J"]
    D = J + mu * (1 - mu) * symengine.sin(t) ** 2
    A = y(1) - al * mu * symengine.cos(t)
    f = [A * (de * A + mu * symengine.cos(t) * D) / D**2, -de * A * y(0) / D]
    t0 = time.perf_counter()
    ode = jitcode_lyap(f, n_lyap=2, control_pars=[mu, al], simplify=False, verbose=False)
    ode.compile_C(extra_compile_args=["-O3", "-march=native"], verbose=False,
                  modulename="bench_chart_jitcode")
    compile_s = time.perf_counter() - t0
    out = []
    t0 = time.perf_counter()
    for m, a in cells:
        ode.integrator = None
        ode.set_parameters(m, a)
        ode.set_integrator("dop853", rtol=1e-9, atol=1e-11)
        ode.set_initial_value(np.array([5.0, 0.0]), 0.0)
        for k in range(transient):
            ode.integrate((k + 1) * TWO_PI)
        acc = np.zeros(2)
        for k in range(transient, transient + periods):
            _, lyaps, _ = ode.integrate((k + 1) * TWO_PI)
            acc += lyaps * TWO_PI
        out.append(np.max(acc) / (periods * TWO_PI))
    return np.array(out), (time.perf_counter() - t0) / len(cells), compile_s


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", type=int, default=200, help="cells per axis of the big chart")
    ap.add_argument("--periods", type=int, default=1000)
    ap.add_argument("--transient", type=int, default=200)
    ap.add_argument("--sample", type=int, default=6, help="cells timed with jitcode_lyap")
    ap.add_argument("--png", help="draw the big chart (with the eq33 curves and panels) here")
    ap.add_argument("--json", help="write the figures as JSON here")
    args = ap.parse_args(argv)
    n, P, T = args.cells, args.periods, args.transient
    print(f"chart of panel (e): {n} x {n} cells, {P} periods after {T}; "
          f"{os.cpu_count()} cores, load {os.getloadavg()[0]:.2f}", flush=True)
    chart(8, 20, 5, scheduler="serial")  # build or find the compiled kernel first
    rows = {}
    ds, t_serial = chart(n, P, T, scheduler="serial")
    rows["serial compiled"] = t_serial
    print(f"serial compiled: {t_serial:.1f} s", flush=True)
    startup = local_cluster_startup(2)
    ds2, t_local = chart(n, P, T, scheduler="local", workers=2)
    rows["LocalCluster (2 workers)"] = t_local
    print(f"LocalCluster: {t_local:.1f} s (start-up of a cluster alone {startup:.1f} s)",
          flush=True)
    identical = all(np.array_equal(np.asarray(ds[k].values), np.asarray(ds2[k].values))
                    if np.asarray(ds[k].values).dtype.kind != "f" else
                    np.array_equal(ds[k].values, ds2[k].values, equal_nan=True)
                    for k in ds.data_vars)
    rng = np.random.default_rng(1)
    ii = rng.integers(0, n, size=(args.sample, 2))
    cells = [(float(ds.mu[i]), float(ds.alpha[j])) for i, j in ii]
    jl, per_cell, compile_s = jitcode_cells(cells, P, T)
    t_jit = per_cell * n * n
    ours = np.array([float(ds.lambda1[i, j]) for i, j in ii])
    rows["jitcode_lyap loop (extrapolated)"] = t_jit
    print(f"jitcode_lyap: {per_cell:.3f} s a cell on {args.sample} cells -> {t_jit:.0f} s "
          f"(compile {compile_s:.1f} s)", flush=True)
    grow = {}
    for m in (50, 100):
        _, t = chart(m, P, T, scheduler="serial")
        grow[m] = t / (m * m)
    grow[n] = t_serial / (n * n)
    print()
    print(f"| way | wall for {n}x{n} x {P + T} periods | vs serial compiled |")
    print("|---|---|---|")
    for k, v in rows.items():
        print(f"| {k} | {v:.1f} s | {v / t_serial:.2f}x |")
    print()
    print(f"dask overhead: {100 * (t_local / t_serial - 1):+.1f}% of serial compiled "
          f"(target within 15%); results bitwise identical: {identical}")
    print("cost per cell as the grid grows (serial): "
          + ", ".join(f"{m}^2: {1e3 * c:.2f} ms" for m, c in sorted(grow.items())))
    print("lambda1 on the sampled cells, sleigh vs jitcode_lyap: "
          + ", ".join(f"({a:.3f}, {b:.3f})" for a, b in zip(ours, jl, strict=True)))
    if args.png:
        from sleigh.charts.panels import panel_orbits
        from sleigh.plotting.chart import chart_figure

        panels = panel_orbits(ds, [{"mu": 0.25, "alpha": 0.5}, {"mu": 0.64, "alpha": 0.5},
                                   {"mu": 0.1, "alpha": 0.95}], letters="abd")
        chart_figure(ds, curves=("(J + mu*(1 - mu))/delta", "J/delta"), panels=panels,
                     path=args.png)
        print(f"picture: {args.png}")
    if args.json:
        Path(args.json).write_text(json.dumps({
            "cells": n, "periods": P, "transient": T, "walls": rows,
            "local_cluster_startup": startup, "identical": identical,
            "per_cell": {str(k): v for k, v in grow.items()},
            "jitcode_per_cell": per_cell, "load": os.getloadavg()[0]}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
