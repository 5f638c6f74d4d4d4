"""Wall time of the analyses: the default path (fixed RK8 steps, compiled) and the scipy path
(DOP853 through ``sleigh.integrate.flow``, the analyses' integrator before the integration
core), side by side in one run at the same accuracy, with the ratio; and the Lyapunov
ensemble at its defaults in trajectory-periods per second.

Accuracy. First the steps of the default path are checked: the one-period map of the state
and the configuration ``(phi, X, Y)`` against a tight DOP853 reference (rtol 1e-13) at
points on orbits of the paper's parameter sets, for several steps per period (the table
behind ``sleigh.tangent.sampled.STEPS_PER_PERIOD``). Then, as ``bench_lyapunov.py`` does for
its peers, scipy's tolerance is the loosest (cheapest) whose per-period map error is
<= 1e-9 on the same points; the scipy path runs at that tolerance.

Workloads (transverse law):
  growth        fit_growth, fig22 parameters, y0 = (0, 0.3), 2000 periods
  diffusion     diffusion() at its defaults (20 x 200 periods + 50), fig22 parameters
  classify      poincare.classify on a 10 x 10 grid (Z1 in [-1, 1], Z2 in [0, 0.8]),
                fig50 parameters, 500 periods after 100
  contact       contact_path of fig22, y0 = (0, 0.3), 2000 periods, 48 samples a period
  chart         sleigh.charts.chart over mu x alpha (8 x 8 and 32 x 32 cells, 200 periods
                after 50), fig22's other parameters, serial scheduler (no scipy path)
  lyapunov      lyapunov_spectrum(s, (5, 0), periods=20) at its defaults (transient 100, and
                again with transient 0) on 10**4 trajectories with mu ~ U[0.05, 0.95],
                alpha ~ U[0, 0.8], delta = 0.3, J = 0.25 (allow_unphysical: part of that box
                is outside the physical region); the rate counts the periods each trajectory
                is advanced; and at transient 0 on 10**4 members of the benchmark law
                benchmarks/laws/five_points.toml (not shipped: generated into a temporary
                folder; m_1, b_1 and r drawn at random)

Each workload's share of wall time in the compiled kernels is measured too (the period map's
advance and restarts and the flow kernel's run, timed around the calls: the ctypes call and
its array layout); the rest is Python and numpy around them. For the Lyapunov spectrum the
steps pilot (the error estimate that chooses the steps per period, all of it) is shown
apart, and the run is the kernel calls outside the pilot, timed on their own.

The scipy path is slow, so by default it runs a fraction of each workload's periods
(``--scipy-fraction``, default 0.1: its cost is linear in the periods) and its time is
scaled up; ``--scipy-fraction 1`` runs it whole. Times are medians of ``--repeats`` runs
(the scipy path: fewer). The machine may be shared: the load average is printed, and the
CPU time of the process (all threads) is given beside the wall time.

    python benchmarks/bench_analyses.py [--repeats 5] [--scipy-fraction 0.1] [--no-scipy]
                                        [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import sys
import time

import numpy as np

import sleigh
from sleigh.analysis import contact, diffusion, growth, poincare
from sleigh.analysis.lyapunov import lyapunov_spectrum
from sleigh.tangent import compiled, sampled

FIG22 = dict(alpha=0.5, delta=0.3, mu=0.64, J=0.25)
FIG50 = dict(alpha=0.5, delta=0.3, mu=0.25, J=0.25)
FIG55 = dict(alpha=0.95, delta=0.3, mu=0.1, J=0.25)
FIG07 = dict(alpha=1 / 3, delta=0.0, J=1 / 16, mu=1 / 4)
FIG20 = dict(alpha=0.0, delta=0.0, J=1 / 16, mu=1 / 4)
SCATT = dict(alpha=0.0, delta=0.3, mu=0.6, J=0.7)
ACCURACY_SETS = {"fig22": (FIG22, (0.0, 0.3)), "fig50": (FIG50, (0.0, 0.4)),
                 "fig55": (FIG55, (0.0, 1.0)), "fig07": (FIG07, (0.0, 0.5)),
                 "fig20": (FIG20, (0.0, 0.5)), "scatt": (SCATT, (-2.0, 0.1))}
TARGET = 1e-9
TWO_PI = 2 * math.pi


def _cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def timed(fn, repeats):
    """Median wall time, all wall times, median CPU time, the last result."""
    walls, cpus, out = [], [], None
    for _ in range(repeats):
        c0, t0 = _cpu(), time.perf_counter()
        out = fn()
        walls.append(time.perf_counter() - t0)
        cpus.append(_cpu() - c0)
    return float(np.median(walls)), walls, float(np.median(cpus)), out


class KernelClock:
    """Wall time spent inside the compiled kernels (the period map's ``advance`` and
    ``restarts``, the flow kernel's ``run``: the ctypes calls and their array layout), the
    Lyapunov steps pilot (``choose_steps``, itself mostly kernel calls) apart, and the
    kernel calls outside the pilot (``run``: for the spectrum, its measured run); installed
    around the classes' methods for the whole benchmark."""

    def __init__(self):
        from sleigh.analysis import lyapunov as ly

        self.kernel = self.pilot = self.run = 0.0
        self.depth = 0  # > 0 inside the pilot
        clock = self

        def wrap(owner, name, attr):
            fn = getattr(owner, name)

            def timed_call(*a, **k):
                t0 = time.perf_counter()
                clock.depth += attr == "pilot"
                try:
                    return fn(*a, **k)
                finally:
                    dt = time.perf_counter() - t0
                    clock.depth -= attr == "pilot"
                    setattr(clock, attr, getattr(clock, attr) + dt)
                    if attr == "kernel" and not clock.depth:
                        clock.run += dt

            setattr(owner, name, timed_call)

        wrap(compiled.CompiledPeriodMap, "advance", "kernel")
        wrap(compiled.CompiledPeriodMap, "restarts", "kernel")
        wrap(compiled.CompiledFlow, "run", "kernel")
        wrap(ly, "choose_steps", "pilot")

    def reset(self):
        self.kernel = self.pilot = self.run = 0.0


def shared(fn, clock, repeats):
    """``timed`` and the shares of the wall time spent in the kernels, in the pilot and in
    the kernels outside the pilot."""
    clock.reset()
    out = timed(fn, repeats)
    wall = sum(out[1])
    return out + (clock.kernel / wall, clock.pilot / wall, clock.run / wall)


FIVE_POINTS = dict(m_s=1.0, I_s=0.5, d1=0.2, m_2=0.1, m_3=0.1, m_4=0.1, m_5=0.1, a_1=0.1,
                   a_2=0.2, b_2=0.2, e1=0.1, e2=0.1, a_4=-0.1, b_4=0.2, a_5=0.0, b_5=0.2,
                   s_5=0.5, Omega=1.0)


def five_points_ensemble(n, rng):
    """benchmarks/laws/five_points.toml generated into a temporary folder (kept for the
    process), ``n`` members with m_1 ~ U[0.05, 0.3], b_1 ~ U[0.1, 0.5], r ~ U[0.1, 0.4]."""
    import tempfile
    from pathlib import Path

    from sleigh.cli import main as cli

    out = tempfile.mkdtemp(prefix="sleigh-bench-")
    law = Path(__file__).resolve().parent / "laws" / "five_points.toml"
    if cli(["generate", str(law), "--out", out]) not in (0, None):
        raise SystemExit(f"sleigh generate {law} failed")
    return sleigh.load("bench_five_points", path=out, allow_unphysical=True,
                       m_1=rng.uniform(0.05, 0.3, n), b_1=rng.uniform(0.1, 0.5, n),
                       r=rng.uniform(0.1, 0.4, n), **FIVE_POINTS)


def orbit_points(params, y0, count=10):
    """Points on the orbit from y0: the period samples 3 apart (DOP853, rtol 1e-12)."""
    s = sleigh.load("transverse", **params)
    smp = sampled.sample_flow(s, np.array([y0]), periods=3 * count, T=TWO_PI,
                              method="DOP853", rtol=1e-12, atol=1e-14)
    pts = smp.y[::3, 0]
    return s, pts[np.all(np.isfinite(pts), axis=1)]


def map_error(s, pts, **kw):
    """Largest error of the one-period map of (y, phi, X, Y) from pts against DOP853 1e-13."""
    q0 = np.zeros((len(pts), 3))
    ref = sampled.sample_flow(s, pts, periods=1, T=TWO_PI, q0=q0, method="DOP853",
                              rtol=1e-13, atol=1e-15)
    got = sampled.sample_flow(s, pts, periods=1, T=TWO_PI, q0=q0, **kw)
    return max(float(np.abs(got.y[-1] - ref.y[-1]).max()),
               float(np.abs(got.q[-1] - ref.q[-1]).max()))


def accuracy():
    print(f"per-period map error of (y, phi, X, Y), max over points on each orbit "
          f"(default {sampled.STEPS_PER_PERIOD} steps):")
    steps = (48, 64, 80, 96, 128)
    print(f"  {'set':<7}" + "".join(f"{s:>10}" for s in steps) + f"{'scipy rtol':>12}{'error':>10}")
    sets = {}
    rtols = []
    for name, (params, y0) in ACCURACY_SETS.items():
        s, pts = orbit_points(params, y0)
        sets[name] = (s, pts)
        errs = [map_error(s, pts, steps_per_period=k) for k in steps]
        for rtol in (1e-8, 3e-9, 1e-9, 3e-10, 1e-10, 3e-11, 1e-11, 3e-12, 1e-12):
            e = map_error(s, pts, method="DOP853", rtol=rtol, atol=rtol * 1e-2)
            if e <= TARGET:
                break
        rtols.append(rtol)
        print(f"  {name:<7}" + "".join(f"{e:>10.1e}" for e in errs) + f"{rtol:>12g}{e:>10.1e}")
    return sets, rtols


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--scipy-repeats", type=int, default=1)
    ap.add_argument("--scipy-fraction", type=float, default=0.1)
    ap.add_argument("--trajectories", type=int, default=10_000)
    ap.add_argument("--no-scipy", action="store_true",
                    help="the default path only (its times and kernel shares)")
    ap.add_argument("--json", help="also write the results to this file")
    args = ap.parse_args(argv)
    reason = compiled.unavailable_reason()
    if reason is not None:
        print(f"compiled backend unavailable ({reason}); nothing to benchmark", file=sys.stderr)
        return 1
    cores = os.cpu_count() or 1
    print(f"{cores} cores; load average at start "
          f"{', '.join(f'{v:.2f}' for v in os.getloadavg())}")
    _sets, rtols = accuracy() if not args.no_scipy else (None, [1e-9])
    rtol = min(rtols)
    if not args.no_scipy:
        print(f"scipy path at rtol {rtol:g}, atol {rtol * 1e-2:g} (the cheapest meeting "
              f"{TARGET:g} on every set)")
    fr = args.scipy_fraction

    s22 = sleigh.load("transverse", **FIG22)
    s50 = sleigh.load("transverse", **FIG50)
    z1, z2 = np.meshgrid(np.linspace(-1, 1, 10), np.linspace(0, 0.8, 10), indexing="ij")
    grid = np.stack([z1.ravel(), z2.ravel()], axis=-1)
    y22 = np.array([0.0, 0.3])

    def scaled(n):
        return max(1, int(round(n * fr)))

    work = {
        "growth 2000 periods": (
            lambda: growth.fit_growth(s22, y22, periods=2000),
            lambda: growth.fit_growth(s22, y22, periods=scaled(2000), method="DOP853",
                                      rtol=rtol, atol=rtol * 1e-2),
            2000 / scaled(2000)),
        "diffusion defaults": (
            lambda: diffusion.diffusion(s22, y22),
            lambda: diffusion.diffusion(s22, y22, segments=max(4, scaled(200)), groups=2,
                                        transient=scaled(50), method="DOP853", rtol=rtol,
                                        atol=rtol * 1e-2),
            (50 + 20 * 200) / (scaled(50) + 20 * max(4, scaled(200)))),
        "classify 10x10x500": (
            lambda: poincare.classify(s50, grid, periods=500, transient=100),
            lambda: poincare.classify(s50, grid, periods=max(40, scaled(500)),
                                      transient=scaled(100), method="DOP853", rtol=rtol,
                                      atol=rtol * 1e-2),
            600 / (max(40, scaled(500)) + scaled(100))),
        "contact fig22 2000 periods": (
            lambda: contact.contact_path(s22, y22, periods=2000, samples_per_period=48),
            lambda: contact.contact_path(s22, y22, periods=scaled(2000), samples_per_period=48,
                                         method="DOP853", rtol=rtol, atol=rtol * 1e-2),
            2000 / scaled(2000)),
    }
    def chart_cells(n):
        from sleigh.charts import chart

        return chart(s22, x=("mu", 0.1, 0.9, n), y=("alpha", 0.0, 0.8, n), y0=(0.0, 0.3),
                     periods=200, transient=50, scheduler="serial", steps=48)

    # a small chart (its fixed costs: the dataset, the scheduler) and one of the size a
    # parameter study starts at (a chunk of cells is 256; 8 x 8 pads one chunk)
    work["chart 8x8x(200+50), serial"] = (lambda: chart_cells(8), None, 1.0)
    work["chart 32x32x(200+50), serial"] = (lambda: chart_cells(32), None, 1.0)
    # warm the compiled kernels (built once per law and variant, then cached on disk)
    contact.contact_path(s22, y22, periods=1, samples_per_period=48)
    growth.fit_growth(s22, y22, periods=4)
    poincare.classify(s50, grid[:2], periods=40, transient=0)
    t_first = time.perf_counter()
    chart_cells(2)  # and the chart's first use in a process: its imports (xarray)
    print(f"first chart in this process: {time.perf_counter() - t_first:.2f} s (imports; "
          "not counted below)")
    rows = []
    print()
    clock = KernelClock()
    print("kernel: the share of the default path's wall time spent in the compiled kernels")
    print(f"{'workload':<28}{'default s':>10}{'(CPU s)':>9}{'kernel':>8}{'scipy s':>10}"
          f"{'(scaled from)':>14}{'ratio':>8}")
    for name, (ours, theirs, scale) in work.items():
        t_o, all_o, c_o, _, share, _, _ = shared(ours, clock, args.repeats)
        row = {"workload": name, "default_s": t_o, "default_runs": all_o,
               "default_cpu_s": c_o, "kernel_share": share}
        if theirs is None or args.no_scipy:
            rows.append(row)
            print(f"{name:<28}{t_o:>10.3f}{c_o:>9.2f}{100 * share:>7.0f}%{'-':>10}")
            continue
        t_s, _, c_s, _ = timed(theirs, args.scipy_repeats)
        t_full = t_s * scale
        rows.append(dict(row, scipy_s=t_full, scipy_measured_s=t_s, scipy_scale=scale,
                         ratio=t_full / t_o))
        print(f"{name:<28}{t_o:>10.3f}{c_o:>9.2f}{100 * share:>7.0f}%{t_full:>10.1f}"
              f"{t_s:>9.2f} x{scale:<4.3g}{t_full / t_o:>8.0f}")

    rng = np.random.default_rng(0)
    N = args.trajectories
    sl = sleigh.load("transverse", alpha=rng.uniform(0, 0.8, N), delta=0.3,
                     mu=rng.uniform(0.05, 0.95, N), J=0.25, allow_unphysical=True)
    y0 = np.array([5.0, 0.0])
    lyapunov_spectrum(sl, y0, periods=2)  # warm (and: periods=2 at the defaults works)
    print()
    lyap = {}
    for transient in (100, 0):
        t_l, all_l, c_l, res, share, pilot, run = shared(
            lambda tr=transient: lyapunov_spectrum(sl, y0, periods=20, transient=tr), clock,
            args.repeats)
        per = N * (res.transient + res.periods)
        lyap[transient] = {"seconds": t_l, "runs": all_l, "cpu_seconds": c_l,
                           "rate": per / t_l, "rate_cpu": per / c_l, "kernel_share": share,
                           "pilot_share": pilot, "run_share": run,
                           "steps": res.steps.to_dict()}
        print(f"lyapunov_spectrum(periods=20, transient={transient}), {N} random-parameter "
              f"trajectories ({res.backend}): median {t_l:.3f} s "
              f"(runs {', '.join(f'{v:.2f}' for v in all_l)}) -> {per / t_l:.3g} "
              f"trajectory-periods/s of wall time, {per / c_l:.3g} per CPU second; "
              f"{100 * share:.1f}% of the time in the compiled map ({100 * pilot:.1f}% the "
              f"steps pilot, {100 * run:.1f}% the run); {res.steps.line()}")
    # the same at transient 0 on a law written for the benchmark, not shipped: five points
    # (benchmarks/laws/five_points.toml, 21 parameters, a time/parameter table 4x the step's
    # work), generated into a temporary folder, m_1, b_1 and r drawn for N members
    fp = five_points_ensemble(N, rng)
    lyapunov_spectrum(fp, np.array([0.5, 0.1]), periods=2)
    t_f, all_f, c_f, res, share, pilot, run = shared(
        lambda: lyapunov_spectrum(fp, np.array([0.5, 0.1]), periods=20, transient=0), clock,
        args.repeats)
    lyap["five_points"] = {"seconds": t_f, "runs": all_f, "cpu_seconds": c_f,
                           "kernel_share": share, "pilot_share": pilot, "run_share": run,
                           "steps": res.steps.to_dict()}
    print(f"the same, transient=0, on the benchmark law five_points ({N} members): median "
          f"{t_f:.3f} s (runs {', '.join(f'{v:.2f}' for v in all_f)}); {100 * share:.1f}% in "
          f"the compiled map ({100 * pilot:.1f}% the steps pilot, {100 * run:.1f}% "
          f"the run); {res.steps.line()}")
    t_l, all_l, c_l = (lyap[100][k] for k in ("seconds", "runs", "cpu_seconds"))
    per = N * 120
    print(f"load average at the end {', '.join(f'{v:.2f}' for v in os.getloadavg())}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"rows": rows, "lyapunov": {"seconds": t_l, "runs": all_l,
                                                  "cpu_seconds": c_l,
                                                  "rate": per / t_l, "rate_cpu": per / c_l},
                       "lyapunov_by_transient": lyap,
                       "scipy_rtol": rtol, "load": os.getloadavg()}, fh, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
