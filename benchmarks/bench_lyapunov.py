"""Throughput of Lyapunov spectra: trajectory-periods per second, every contender in one run,
interleaved, at equal accuracy, on the same ensemble.

Ensemble (issue 22): ``--trajectories`` (10**4) members of the transverse law with
mu ~ U[0.05, 0.95], alpha ~ U[0, 0.8], delta = 0.3, J = 0.25, all from (Z1, Z2) = (5, 0);
``--periods`` (20) periods, Gram-Schmidt every period, no transient.

Accuracy is fixed first. The per-period map must be within 1e-9 in sleigh's norm
(max |error| / max(1, |y|)) of a tight DOP853 reference (scipy, rtol 1e-13) at 400 states of
the ensemble: 20 members followed for 20 periods by the reference itself, each state with
its own parameters. Every peer runs at the cheapest setting that meets this (steps per period
for the fixed-step methods, rtol for the adaptive ones); sleigh runs at its defaults, which
choose the steps themselves on the ensemble passed (with their safety factor of 8, the pilot
included in the time), and its error on the same 400 states is shown.

Contenders (the peers are the optional extra ``peers``; a missing one is named):
  sleigh (defaults)       sleigh.lyapunov_spectrum(y0, periods, transient=0), all cores
  sleigh, 1 thread        the same on one thread
  sleigh kernel only      the compiled period map alone at the steps sleigh chose
                          (CompiledPeriodMap.advance, all cores): what the API's overhead is
                          measured against, in the table and in --pairs runs back to back
                          (the median of their ratios, with quartiles and range)
  numba                   the same RK8 tableau on the hand-written system, @njit(parallel)
  numba, tabulated        the same with the time/parameter part tabulated once per call
  JAX                     vmap + lax.scan + fori_loop, RK8, float64, jit
  diffrax                 Dopri8 at a constant step, vmap + lax.scan, one diffeqsolve a period
  jitcode                 jitcode_lyap, dop853, compiled C (on a subset)
  scipy                   solve_ivp DOP853 (on a subset)
(benchmarks/peers_lyapunov.py). Compile times are printed, not counted.

Floating-point work is counted from the compiled step: the adds, subtracts and multiplies of
the emitted RK8 step (a fused multiply-add is two; sign changes are not counted), times the
steps, plus the Gram-Schmidt step, plus the table of the time/parameter part (its operations,
a vector sin or cos taken as 30 flops, for every step of a period) once per call, amortised
over the call's periods; the fraction without the table is printed too. The peak is a fused
multiply-add loop sized from the CPU's
flags (width and accumulators, see ``cpu_vector``), compiled with the same flags; the
kernel's fraction of it is per second of CPU time of one core, from the best of the one-thread
runs (the peak is the best of its runs too), and from ``--pairs`` pairs of a one-thread
kernel run and a one-thread run of the loop back to back on the same core (the process
pinned to it for the pair; the median of their ratios, with quartiles and range: the
kernel's speed moves between the table's runs on a shared host where the loop's does not).

    python benchmarks/bench_lyapunov.py [--trajectories 10000] [--periods 20] [--repeats 5]
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import peers_lyapunov as peers  # noqa: E402

import sleigh  # noqa: E402
from sleigh.analysis.lyapunov import lyapunov_spectrum  # noqa: E402
from sleigh.tangent import compiled  # noqa: E402

TWO_PI = 2 * math.pi
TARGET_ERROR = 1e-9
STEP_LADDER = (32, 40, 48, 56, 64, 72, 80, 96, 112, 128)
RTOL_LADDER = (1e-9, 3e-10, 1e-10, 3e-11, 1e-11, 3e-12, 1e-12)


def ensemble(n, rng):
    """The issue's ensemble: points (n, 2) at (5, 0), params (n, 2) = (alpha, mu)."""
    params = np.column_stack([rng.uniform(0.0, 0.8, n), rng.uniform(0.05, 0.95, n)])
    return np.tile([5.0, 0.0], (n, 1)), params


def reference_states(points, params, periods, rtol=1e-13):
    """The states along each member after 0 .. periods periods (tight DOP853), each with its
    parameters: returns (states, params, next states)."""
    from scipy.integrate import solve_ivp

    xs, ps, nxt = [], [], []
    for y, p in zip(points, params, strict=True):
        z = np.array([y[0], y[1], 1.0, 0.0, 0.0, 1.0])
        for _k in range(periods):
            r = solve_ivp(peers.variational_rhs, (0.0, TWO_PI), z, method="DOP853",
                          rtol=rtol, atol=rtol * 1e-2, args=tuple(p))
            xs.append(z[:2].copy())
            ps.append(p)
            z = np.concatenate([r.y[:2, -1], [1.0, 0.0, 0.0, 1.0]])
            nxt.append(z[:2].copy())
    return np.array(xs), np.array(ps), np.array(nxt)


def map_error(y, ref):
    """sleigh's norm of the promise: max |y - ref| / max(1, |ref|) over the states."""
    scale = np.maximum(1.0, np.abs(ref).max(axis=1))
    return float((np.abs(y - ref).max(axis=1) / scale).max())


def full_params(params):
    """(alpha, mu) -> the law's parameter vector (alpha, delta, mu, J)."""
    n = len(params)
    return np.column_stack([params[:, 0], np.full(n, peers.DELTA), params[:, 1],
                            np.full(n, peers.J)])


# ---------------------------------------------------------------- peak flops
PEAK_C = r"""
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#define W @WIDTH@
#define A @ACC@
typedef double vd __attribute__((vector_size(W * 8)));
static long iters;
static double sink[64];
static void* work(void* arg) {
  long id = (long)arg;
  vd a[A], b, c;
  for (int i = 0; i < A; ++i) for (int l = 0; l < W; ++l) a[i][l] = 1.0 + 1e-3 * (i + l);
  for (int l = 0; l < W; ++l) { b[l] = 0.999999; c[l] = 1e-7; }
  for (long k = 0; k < iters; ++k) {
    __asm__ volatile("" : "+x"(b));  /* keep b in a register, opaque to the optimiser */
#pragma GCC unroll 64
    for (int i = 0; i < A; ++i) a[i] = a[i] * b + c;
  }
  double s = 0; for (int i = 0; i < A; ++i) for (int l = 0; l < W; ++l) s += a[i][l];
  sink[id] = s; return 0;
}
int main(int argc, char** argv) {
  int nt = atoi(argv[1]); iters = atol(argv[2]);
  pthread_t th[64]; struct timespec t0, t1, c0, c1;
  clock_gettime(CLOCK_MONOTONIC, &t0);
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c0);
  for (long i = 0; i < nt; ++i) pthread_create(&th[i], 0, work, (void*)i);
  for (int i = 0; i < nt; ++i) pthread_join(th[i], 0);
  clock_gettime(CLOCK_MONOTONIC, &t1);
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c1);
  double dt = (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec);
  double dc = (c1.tv_sec - c0.tv_sec) + 1e-9 * (c1.tv_nsec - c0.tv_nsec);
  printf("%.6f %.6f %g\n", dt, dc, sink[0]);
  return 0;
}
"""


def cpu_vector() -> dict:
    """The FMA vector of this CPU from /proc/cpuinfo's flags: AVX-512F: 8 doubles wide, 32
    vector registers; AVX2 and FMA: 4 wide, 16 registers; else SSE2: 2 wide, 16 registers
    (no FMA: the loop's multiply and add are two instructions). ``accumulators``: independent
    chains of the peak loop, enough to cover the FMA latency of two units (4 cycles x 2) and
    few enough to stay in the registers with the two operands (a loop with more spills and
    measures the stores, not the FMA units): 12 of 16 registers, 24 of 32."""
    flags: set[str] = set()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("flags"):
                flags = set(line.split(":", 1)[1].split())
                break
    except OSError:
        pass
    if "avx512f" in flags:
        return {"isa": "AVX-512F", "width": 8, "registers": 32, "accumulators": 24, "fma": True}
    if "avx2" in flags and "fma" in flags:
        return {"isa": "AVX2+FMA", "width": 4, "registers": 16, "accumulators": 12, "fma": True}
    return {"isa": "SSE2", "width": 2, "registers": 16, "accumulators": 12, "fma": False}


class PeakLoop:
    """The FMA loop of :data:`PEAK_C`, ``vec['accumulators']`` chains of ``vec['width']``
    doubles (:func:`cpu_vector`), compiled once with the kernel's flags (a context manager;
    ``None`` where it does not build): ``run(threads, iters) -> (wall s, CPU s, flops)``."""

    def __init__(self, vec: dict):
        self.vec = vec
        self._tmp = tempfile.TemporaryDirectory()
        self.exe = None
        if compiled.unavailable_reason() is not None:
            return
        src = Path(self._tmp.name) / "peak.c"
        exe = Path(self._tmp.name) / "peak"
        src.write_text(PEAK_C.replace("@WIDTH@", str(vec["width"]))
                       .replace("@ACC@", str(vec["accumulators"])))
        r = subprocess.run([compiled.compiler(), "-O3", "-march=native", "-pthread", "-o",
                            str(exe), str(src)], capture_output=True, text=True)
        if not r.returncode:
            self.exe = exe

    def run(self, threads: int, iters: int = 20_000_000) -> tuple[float, float, float]:
        out = subprocess.run([str(self.exe), str(threads), str(iters)], capture_output=True,
                             text=True).stdout.split()
        flops = threads * iters * self.vec["accumulators"] * self.vec["width"] * 2
        return float(out[0]), float(out[1]), float(flops)

    def __enter__(self):
        return self if self.exe is not None else None

    def __exit__(self, *exc):
        self._tmp.cleanup()


#: the table's sines and cosines in the kernel's counts (a pair of one angle, ``sincos``, is
#: one reduction and the two polynomials that a lone sine or cosine makes too)
TRIG = ("sin", "cos", "sincos")


def flops_of(system, steps: int, per: int):
    """The kernel's floating-point work from its own operation counts
    (:func:`sleigh.tangent.compiled.kernel_stats`): ``(main_ops, gs, per_tp, pre_ops, trig,
    table_tp)``, the adds, subtracts and multiplies of a step (an FMA two, sign changes
    not counted), the Gram-Schmidt step, their sum per trajectory-period at ``steps``, the
    table's operations and sines and cosines a step, and the table's flops per
    trajectory-period (a vector sin or cos about 30 flops, for every step of a period, and
    the per-call part once, once per call of ``per`` periods)."""
    st = compiled.kernel_stats(system)
    main_ops = sum(v for k, v in st["main"].items() if k != "neg")
    m = system.dimension
    gs = m * (m - 1) // 2 * 4 * m + m * (2 * m + 1)  # projections, norms, scalings
    per_tp = steps * main_ops + gs

    def ops_and_trig(part: dict) -> tuple[int, int]:
        return (sum(v for k, v in part.items() if k not in (*TRIG, "neg")),
                sum(part.get(k, 0) for k in TRIG))

    pre_ops, trig = ops_and_trig(st["pre"])  # per step
    call_ops, call_trig = ops_and_trig(st["pre0"])  # per call
    table = steps * (pre_ops + 30 * trig) + call_ops + 30 * call_trig
    return main_ops, gs, per_tp, pre_ops, trig, table / per


def law_against_peak(vec: dict, pairs: int, N: int, per: int, rng) -> dict | None:
    """The same pinned pairs (the one-thread kernel against the FMA loop) on the benchmark
    law ``five_points`` (benchmarks/laws/five_points.toml, not shipped; generated into a
    temporary folder by ``bench_analyses.five_points_ensemble``), ``N`` members at the
    steps its defaults choose, ``per`` periods a call; with the table alone (a call of no
    period) as a share of a call."""
    from bench_analyses import five_points_ensemble

    fp = five_points_ensemble(N, rng)
    y0 = np.array([0.5, 0.1])
    steps = lyapunov_spectrum(fp, y0, periods=per, transient=0).steps_per_period
    main_ops, _gs, per_tp, pre_ops, trig, table_tp = flops_of(fp, steps, per)
    pm = compiled.CompiledPeriodMap(fp, steps=steps, threads=1)
    y, Q, t0, p, h = map_inputs(fp, y0, steps)
    pm.advance(y, Q, t0, p, h, 1, 1e8, block=1)
    out, tables, calls, loops = [], [], [], []
    flops = N * per * (per_tp + table_tp)
    with PeakLoop(vec) as loop:
        for i in range(pairs):
            with pinned(i):
                c0 = _cpu()
                pm.advance(y, Q, t0, p, h, 0, 1e8, block=1)  # the table alone
                tables.append(_cpu() - c0)
            pair = pinned_pair(i, lambda: pm.advance(y, Q, t0, p, h, per, 1e8,
                                                     block=max(1, per // 10)), loop)
            calls.append(pair[0])
            loops.append(pair[1][2] / pair[1][1])
            out.append(of_loop(flops, pair))
    res = spread(out)
    # as for transverse's best run: the least CPU time of the kernel over the best loop rate
    res.update(steps=steps, step_ops=main_ops, table_ops=pre_ops, table_trig=trig,
               flops_per_trajectory_period=per_tp + table_tp,
               best=float(flops / min(calls) / max(loops)),
               table_share=float(np.median(tables) / np.median(calls)))
    pp = {k: 100 * v for k, v in res.items() if k in ("median", "q1", "q3", "min", "max")}
    print(f"the benchmark law five_points ({N} members, {steps} steps chosen, {per} periods a "
          f"call): {main_ops} operations a step, the table {pre_ops} and {trig} sin/cos a "
          f"step, {per_tp + table_tp:.0f} flops per trajectory-period; paired, {pairs} pairs "
          f"on one core: the kernel at {pp['median']:.0f}% of the FMA loop (quartiles "
          f"{pp['q1']:.0f}-{pp['q3']:.0f}%, range {pp['min']:.0f}-{pp['max']:.0f}%); its "
          f"best run over the loop's best {100 * res['best']:.0f}%; the table alone "
          f"{100 * res['table_share']:.0f}% of a call")
    return res


def map_inputs(system, y0, steps: int):
    """``(y, Q, t0, p, h)`` for a period map's ``advance`` on the members of ``system``'s
    parameter batch: all from ``y0`` at phase 0 with ``Q = I``, ``steps`` steps a period."""
    N = system.p.reshape(-1, len(system.parameters)).shape[0]
    n = system.dimension
    y = np.broadcast_to(np.asarray(y0, dtype=float), (N, n)).copy()
    Q = np.broadcast_to(np.eye(n), (N, n, n)).copy()
    h = np.broadcast_to(np.asarray(system.period, dtype=float), (N,)) / steps
    return y, Q, np.zeros(N), np.ascontiguousarray(system.p.reshape(N, -1)), h


def pinned_pair(i: int, kernel, loop: PeakLoop, kernel_first: bool = True):
    """``kernel()`` and the FMA loop on one thread (100 million iterations) back to back on
    the same core (:func:`pinned`; the loop's process inherits it), in the order asked:
    ``(CPU s of the kernel, (wall s, CPU s, flops) of the loop)``."""
    got = {}
    with pinned(i):
        for which in ("kernel", "loop") if kernel_first else ("loop", "kernel"):
            if which == "kernel":
                c0 = _cpu()
                kernel()
                got[which] = _cpu() - c0
            else:
                got[which] = loop.run(1, 100_000_000)
    return got["kernel"], got["loop"]


def of_loop(flops: float, pair) -> float:
    """The kernel's flops per CPU second over the loop's, for a :func:`pinned_pair`."""
    kc, (_lw, lc, fl) = pair
    return (flops / kc) / (fl / lc)


def spread(values) -> dict:
    """The median, quartiles and range of paired ratios, with their count."""
    v = np.sort(np.asarray(values, dtype=float))
    q1, q3 = np.quantile(v, [0.25, 0.75])
    return {"pairs": len(v), "median": float(np.median(v)), "q1": float(q1), "q3": float(q3),
            "min": float(v[0]), "max": float(v[-1])}


@contextlib.contextmanager
def pinned(i: int):
    """The process on the ``i``-th of its allowed cores (modulo their number) for the block,
    where the platform can pin (Linux), else unchanged."""
    get = getattr(os, "sched_getaffinity", None)
    if get is None:
        yield
        return
    allowed = sorted(get(0))
    os.sched_setaffinity(0, {allowed[i % len(allowed)]})
    try:
        yield
    finally:
        os.sched_setaffinity(0, allowed)


def measured_peak(threads: int, vec: dict, repeats: int = 5) -> tuple[float, float] | None:
    """GFLOP/s of independent fused multiply-adds on ``threads`` threads (best of a few)
    (:class:`PeakLoop`): per second of wall time, and per second of CPU time of one core."""
    with PeakLoop(vec) as loop:
        if loop is None:
            return None
        runs = [loop.run(threads) for _ in range(repeats)]
    flops = runs[0][2]
    return (flops / min(r[0] for r in runs) / 1e9,
            flops / min(r[1] for r in runs) / 1e9 / threads)


def nominal_ghz() -> float | None:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name") and "GHz" in line:
                return float(line.split("@")[-1].strip().rstrip("GHz"))
            if line.startswith("bogomips"):
                return float(line.split(":")[1]) / 2000.0
    except (OSError, ValueError):
        pass
    return None



def _cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


PEERS = {"numba": "numba", "jax": "jax", "diffrax": "diffrax", "jitcode": "jitcode"}


def missing_peers() -> list[str]:
    """The peers of the optional extra ``peers`` that are not installed."""
    import importlib.util

    return [name for name, mod in PEERS.items() if importlib.util.find_spec(mod) is None]


def cheapest(error_of, ladder, label):
    """The first setting of the ladder whose per-period error is <= 1e-9 (and the errors
    tried); None when none is."""
    tried = []
    for setting in ladder:
        e = error_of(setting)
        tried.append((setting, e))
        if e <= TARGET_ERROR:
            print(f"  {label}: {setting:g} -> {e:.2e}"
                  + (f" ({', '.join(f'{s:g}: {v:.1e}' for s, v in tried[:-1])} miss)"
                     if len(tried) > 1 else ""))
            return setting, e
    print(f"  {label}: no setting of {ladder} meets 1e-9 (last {tried[-1][1]:.2e})")
    return None, tried[-1][1]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--trajectories", type=int, default=10_000)
    ap.add_argument("--periods", type=int, default=20)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--subset", type=int, default=20, help="trajectories for scipy, jitcode")
    ap.add_argument("--peer-periods", type=int, default=4, help="periods for scipy, jitcode")
    ap.add_argument("--sample-members", type=int, default=20,
                    help="members followed by the reference (x --sample-periods states)")
    ap.add_argument("--sample-periods", type=int, default=20)
    ap.add_argument("--seed", type=int, default=2024)
    ap.add_argument("--pairs", type=int, default=20,
                    help="back-to-back pairs of the defaults and the kernel alone (and of "
                         "the one-thread kernel and the FMA loop)")
    ap.add_argument("--json", help="also write the results to this file")
    args = ap.parse_args(argv)
    for name, least in (("trajectories", 1), ("periods", 2), ("repeats", 1), ("pairs", 1)):
        if getattr(args, name) < least:  # 2 periods: the spectrum's 2 blocks
            ap.error(f"--{name}: expected a whole number >= {least}, got {getattr(args, name)}")

    reason = compiled.unavailable_reason()
    if reason is not None:
        print(f"compiled backend unavailable ({reason}); nothing to benchmark", file=sys.stderr)
        return 1
    cores = os.cpu_count() or 1
    rng = np.random.default_rng(args.seed)
    load0 = os.getloadavg()
    N, per = args.trajectories, args.periods
    points, params = ensemble(N, rng)
    P = full_params(params)
    # the box reaches outside the physical region (J > alpha^2 mu) for some members:
    # the equations are the same, and so is the work
    system = sleigh.load("transverse", alpha=P[:, 0], delta=peers.DELTA, mu=P[:, 2], J=peers.J,
                         allow_unphysical=True)
    print(f"transverse, {N} members: alpha ~ U[0, 0.8], mu ~ U[0.05, 0.95], delta = "
          f"{peers.DELTA}, J = {peers.J}, from (5, 0); {per} periods; {cores} cores; load "
          f"average at start {', '.join(f'{v:.2f}' for v in load0)}")
    missing = missing_peers()
    print("peers missing (pip install -e '.[peers]'): " + (", ".join(missing) or "none"))

    # ---- accuracy on the same ensemble
    t0 = time.perf_counter()
    xs, ps, ref = reference_states(points[:args.sample_members], params[:args.sample_members],
                                   args.sample_periods)
    _, _, chk = reference_states(points[:1], params[:1], 4, rtol=1e-12)
    print(f"reference: DOP853 rtol 1e-13 on {len(xs)} states ({args.sample_members} members x "
          f"{args.sample_periods} periods; {time.perf_counter() - t0:.0f} s); it differs from "
          f"rtol 1e-12 by {map_error(chk, ref[:4]):.1e} (on the first 4 states)")
    nS = len(xs)
    Ps = full_params(ps)
    print("cheapest setting meeting 1e-9 per period on those states (steps per period, or "
          "rtol):")

    def sleigh_error(steps):
        pm = compiled.CompiledPeriodMap(system, steps=steps)
        yo = pm.advance(xs, np.broadcast_to(np.eye(2), (nS, 2, 2)).copy(), np.zeros(nS), Ps,
                        np.full(nS, TWO_PI / steps), 1, 1e8)[0]
        return map_error(yo, ref)

    probe = lyapunov_spectrum(system, points, periods=per, transient=0, blocks=min(10, per))
    auto = probe.steps
    err_auto = sleigh_error(auto.steps)
    print(f"  sleigh's defaults on the {N} members: {auto.line()}; on the {nS} states "
          f"{err_auto:.2e}")
    cheapest_sleigh, _ = cheapest(sleigh_error, STEP_LADDER, "sleigh RK8 (for comparison)")
    settings, errors, makers, compile_s = {}, {}, {}, {}
    fixed = [("numba", lambda: peers.make_numba(False), "numba"),
             ("numba, tabulated", lambda: peers.make_numba(True), "numba"),
             ("JAX", peers.make_jax, "jax"), ("diffrax", peers.make_diffrax, "diffrax")]
    for name, make, mod in fixed:
        if mod in missing:
            continue
        try:
            start = time.perf_counter()
            run, _ = make()
            settings[name], errors[name] = cheapest(
                lambda s, run=run: map_error(run(xs, ps, 1, s)[1], ref), STEP_LADDER, name)
            compile_s[name] = time.perf_counter() - start
            makers[name] = run
        except Exception as exc:  # noqa: BLE001 - a failing peer is reported, not fatal
            print(f"  {name} failed: {type(exc).__name__}: {exc}")
    sub = slice(0, min(nS, 40))
    adaptive = [("scipy", lambda: (peers.scipy_run, 0.0), None),
                ("jitcode", peers.make_jitcode, "jitcode")]
    for name, make, mod in adaptive:
        if mod in missing:
            continue
        try:
            run, compile_s[name] = make()
            settings[name], errors[name] = cheapest(
                lambda r, run=run: map_error(run(xs[sub], ps[sub], 1, r)[1], ref[sub]),
                RTOL_LADDER, f"{name} (first {sub.stop} states)")
            makers[name] = run
        except Exception as exc:  # noqa: BLE001
            print(f"  {name} failed: {type(exc).__name__}: {exc}")

    # ---- timings, interleaved: each repeat runs every contender once, in turn
    kernel = compiled.CompiledPeriodMap(system, steps=auto.steps)
    kernel1 = compiled.CompiledPeriodMap(system, steps=auto.steps, threads=1)
    Q0 = np.broadcast_to(np.eye(2), (N, 2, 2)).copy()
    hN = np.full(N, TWO_PI / auto.steps)

    def kernel_only(pm):
        block = per // min(10, per)
        return pm.advance(points, Q0, np.zeros(N), P, hN, per, 1e8, block=block)

    contenders = [
        ("sleigh (defaults)", N, per, lambda: lyapunov_spectrum(
            system, points, periods=per, transient=0, blocks=min(10, per)), err_auto),
        ("sleigh, 1 thread", N, per, lambda: lyapunov_spectrum(
            system, points, periods=per, transient=0, blocks=min(10, per), threads=1),
         err_auto),
        (f"sleigh kernel only ({auto.steps} steps)", N, per, lambda: kernel_only(kernel),
         err_auto),
        ("sleigh kernel only, 1 thread", N, per, lambda: kernel_only(kernel1), err_auto)]
    for name, run in makers.items():
        s_ = settings.get(name)
        if s_ is None:
            continue
        slow = name in ("scipy", "jitcode")
        n_, p_ = (args.subset, args.peer_periods) if slow else (N, per)
        label = f"{name} ({'rtol ' if slow else ''}{s_:g}{'' if slow else ' steps'})"
        contenders.append((label, n_, p_, lambda run=run, n_=n_, p_=p_, s_=s_:
                           run(points[:n_], params[:n_], p_, s_), errors[name]))
    for name, run in makers.items():  # the jit peers compile per (periods, steps): not timed
        if name in ("JAX", "diffrax") and settings.get(name):
            start = time.perf_counter()
            run(points, params, per, settings[name])
            compile_s[name] += time.perf_counter() - start
    walls = {c[0]: [] for c in contenders}
    cpus = {c[0]: [] for c in contenders}
    for rep in range(args.repeats):
        for name, _, _, fn, _ in contenders:
            if rep >= 3 and name.startswith(("scipy", "jitcode")):
                continue  # the slow peers: three runs
            c0, t0 = _cpu(), time.perf_counter()
            fn()
            walls[name].append(time.perf_counter() - t0)
            cpus[name].append(_cpu() - c0)
    load1 = os.getloadavg()
    ref_name = contenders[0][0]
    rate_ref = N * per / float(np.median(walls[ref_name]))
    crate_ref = N * per / float(np.median(cpus[ref_name]))
    print()
    print("rate: trajectory-periods per second of wall time; per CPU s: per second of CPU time")
    print("of the process (all threads); medians of runs interleaved with the others; "
          "sleigh/it: how many times faster sleigh's defaults are")
    print(f"{'contender':<36}{'traj x periods':>15}{'wall s':>8}{'rate':>10}{'per CPU s':>11}"
          f"{'sleigh/it':>10}{'(CPU)':>10}{'map err':>9}")
    table = []
    for name, ntraj, nper, _, err in contenders:
        t, c = float(np.median(walls[name])), float(np.median(cpus[name]))
        rate, crate = ntraj * nper / t, ntraj * nper / c
        table.append({"contender": name, "trajectories": ntraj, "periods": nper,
                      "seconds": t, "cpu_seconds": c, "rate": rate,
                      "rate_per_cpu_second": crate, "ratio": rate_ref / rate,
                      "ratio_cpu": crate_ref / crate, "map_error": err})
        print(f"{name:<36}{f'{ntraj} x {nper}':>15}{t:>8.3f}{rate:>10.3g}{crate:>11.3g}"
              f"{rate_ref / rate:>10.3g}{crate_ref / crate:>10.3g}{err:>9.1e}")
    print("compile, not counted: " + ", ".join(f"{k} {v:.1f} s" for k, v in compile_s.items()))
    rows = {r["contender"]: r for r in table}
    k_all = rows[f"sleigh kernel only ({auto.steps} steps)"]
    share = k_all["rate"] and rate_ref / k_all["rate"]
    print(f"sleigh's defaults run at {100 * share:.0f}% of the kernel-only rate in the table "
          f"(ratio of the medians); {auto.steps} steps, estimated error {auto.error:.1e}, "
          f"{err_auto:.1e} on the {nS} states")
    # the same share from pairs run back to back (the host's speed moves between the
    # table's repeats): defaults then kernel, kernel then defaults, alternately; and the
    # kernel on one thread beside the FMA loop on one thread (CPU seconds), for its share
    # of the peak
    defaults = contenders[0][3]
    pair_ratios = []
    peak_pairs = []  # (CPU s of the one-thread kernel, the FMA loop's (wall, CPU, flops))
    vec = cpu_vector()
    with PeakLoop(vec) as loop:
        for i in range(args.pairs):
            t = {}
            for name, fn in ((("d", defaults), ("k", lambda: kernel_only(kernel)))
                             if i % 2 == 0 else
                             (("k", lambda: kernel_only(kernel)), ("d", defaults))):
                t0 = time.perf_counter()
                fn()
                t[name] = time.perf_counter() - t0
            pair_ratios.append(t["k"] / t["d"])
            if loop is not None:
                peak_pairs.append(pinned_pair(i, lambda: kernel_only(kernel1), loop,
                                              kernel_first=i % 2 == 0))
    paired = spread(pair_ratios)
    print(f"paired, {paired['pairs']} pairs back to back: the defaults' rate is "
          f"{100 * paired['median']:.1f}% of the kernel-only rate (median; quartiles "
          f"{100 * paired['q1']:.1f}-{100 * paired['q3']:.1f}%, range "
          f"{100 * paired['min']:.1f}-{100 * paired['max']:.1f}%); "
          f"the rest is the pilot that chooses the steps, the statistics and the messages")

    # ---- floating-point work against the FMA peak of this CPU
    main_ops, gs, per_tp, pre_ops, trig, table_tp = flops_of(system, auto.steps, per)
    # the best of the one-thread kernel runs, as the peak is the best of its runs: the least
    # disturbed run of each, on a machine that other work may share
    best_one = N * per / min(cpus["sleigh kernel only, 1 thread"])
    gflops_core = best_one * (per_tp + table_tp) / 1e9
    gflops_step = best_one * per_tp / 1e9
    peak_one = measured_peak(1, vec)
    peak_all = measured_peak(cores, vec)
    print()
    print(f"flops per trajectory-period: {auto.steps} steps x {main_ops} (adds, subtracts, "
          f"multiplies of the step) + {gs} (Gram-Schmidt) = {per_tp}, plus the table "
          f"({pre_ops} operations and {trig} sin/cos a step, once per call of {per} periods) "
          f"{table_tp:.0f}: {per_tp + table_tp:.0f}")
    print(f"CPU: {vec['isa']} ({vec['width']} doubles a vector, {vec['registers']} vector "
          f"registers); FMA loop of {vec['accumulators']} independent accumulators, same flags")
    fraction = None
    if peak_one and peak_all:
        fraction = gflops_core / peak_one[1]
        print(f"FMA peak measured: {peak_one[1]:.1f} GFLOP/s per CPU second of one core, "
              f"{peak_all[0]:.1f} of wall time on {cores} cores")
        print(f"the kernel, one thread (its best run of {len(cpus['sleigh kernel only, 1 thread'])}"
              f"): {gflops_core:.1f} GFLOP/s per CPU second = "
              f"{100 * fraction:.0f}% of the measured peak of one core ({gflops_step:.1f}, "
              f"{100 * gflops_step / peak_one[1]:.0f}%, counting the steps' flops only)")
    paired_peak = None
    if peak_pairs:
        # each pair: the kernel's GFLOP/s per CPU second over the loop's, run back to back
        paired_peak = spread([of_loop(N * per * (per_tp + table_tp), pair)
                              for pair in peak_pairs])
        pp = {k: 100 * v for k, v in paired_peak.items() if k != "pairs"}
        print(f"paired, {paired_peak['pairs']} pairs back to back: the one-thread kernel at "
              f"{pp['median']:.0f}% of the FMA loop on one thread, both on the same core "
              f"(median; quartiles {pp['q1']:.0f}-{pp['q3']:.0f}%, range "
              f"{pp['min']:.0f}-{pp['max']:.0f}%; per CPU second)")
    ghz = nominal_ghz()
    if ghz:
        units = 2 if vec["fma"] else 1
        print(f"nominal: {ghz:.2f} GHz x {units} FMA units x {vec['width']} doubles x 2 = "
              f"{ghz * units * vec['width'] * 2:.0f} GFLOP/s per core")
    law = None
    if peak_pairs:
        law = law_against_peak(vec, args.pairs, N, per, rng)
    print(f"load average at end {', '.join(f'{v:.2f}' for v in load1)}")
    if args.json:
        Path(args.json).write_text(json.dumps({
            "steps_choice": auto.to_dict(), "map_error_defaults": err_auto,
            "cheapest_sleigh": cheapest_sleigh, "settings": settings, "errors": errors,
            "table": table, "peers_missing": missing, "compile_seconds": compile_s,
            "defaults_share_of_kernel": share, "defaults_share_paired": paired,
            "flops_per_trajectory_period": per_tp + table_tp,
            "flops_of_the_steps": per_tp,
            "gflops_per_core_second": gflops_core, "cpu": vec, "peak_one_core": peak_one,
            "peak_all_cores": peak_all, "fraction_of_peak": fraction,
            "fraction_of_peak_paired": paired_peak, "benchmark_law": law,
            "load_start": load0, "load_end": load1}, indent=2, default=float))
    return 0


if __name__ == "__main__":
    sys.exit(main())
