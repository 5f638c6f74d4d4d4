"""Throughput of Lyapunov spectra: trajectory-periods per second, side by side in one run.

System: the transverse law at alpha = 0.5, delta = 0.3, mu = 0.64, J = 0.25 (the strange
attractor of the paper's section 4), an ensemble of 10**4 trajectories whose initial points
are spread over a box around the attractor and then relaxed onto it.

Accuracy is fixed first: the per-period map (the state after one excitation period) must be
within 1e-9 of a tight DOP853 reference (scipy, rtol 1e-13) at sample points of the
attractor; every method is run at the cheapest setting that meets this (steps per period
for the fixed-step RK8, tolerances for the adaptive peers), and the error of the tangent
map (the log-norms of the QR step) is shown beside it.

Methods:
  sleigh compiled   sleigh.lyapunov_spectrum(backend="compiled"): the RK8 variational period
                    map generated from the law as C over SIMD lanes, casadi.external,
                    Function.map(..., "thread", cores); end to end, QR every period
  sleigh numpy      the same scheme vectorised with numpy (on a subset)
  scipy DOP853      solve_ivp on a hand-written right-hand side with the variational
                    equations, one trajectory at a time, QR every period (on a subset)
  jitcode_lyap      jitcode's Lyapunov-exponent integrator, compiled C, dop853, its own QR
                    every period (on a subset; compile time reported separately)

Peers are timed on a small subset and extrapolated per trajectory-period (their cost is
linear in the number of trajectories). Times are medians of several runs. The machine is
shared with other work: the load average is printed, and the numbers are what this run saw.

Floating-point work is counted from the compiled step: the instructions of CasADi's SX
graph of one RK8 step (after hoisting what depends on time and parameters only), every add,
subtract, multiply counted as one flop (a fused multiply-add is two), times the steps per
period, plus the Gram-Schmidt step. The peak is measured with a fused multiply-add loop over
the same vector width, compiled with the same flags, on every core at once, and also given
from the nominal clock.

    python benchmarks/bench_lyapunov.py [--trajectories 10000] [--periods 20] [--repeats 5]
"""

from __future__ import annotations

import argparse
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

import sleigh
from sleigh.analysis.lyapunov import lyapunov_spectrum
from sleigh.tangent import compiled

PARAMS = dict(alpha=0.5, delta=0.3, mu=0.64, J=0.25)
TWO_PI = 2 * math.pi
TARGET_ERROR = 1e-9


# ---------------------------------------------------------------- hand-written peers' rhs
def variational_rhs(t, z, al=0.5, de=0.3, mu=0.64, J=0.25):
    """Equations (3.2) of the paper with their variational equations, written by hand.

    z = (Z1, Z2, V11, V12, V21, V22), V the 2 x 2 fundamental matrix (row-major)."""
    Z1, Z2 = z[0], z[1]
    c, s = math.cos(t), math.sin(t)
    D = J + mu * (1 - mu) * s * s
    A = Z2 - al * mu * c
    f1 = A * (de * A + mu * c * D) / (D * D)
    f2 = -de * A * Z1 / D
    j12 = (2 * de * A + mu * c * D) / (D * D)
    j21 = -de * A / D
    j22 = -de * Z1 / D
    v11, v12, v21, v22 = z[2], z[3], z[4], z[5]
    return [f1, f2, j12 * v21, j12 * v22, j21 * v11 + j22 * v21, j21 * v12 + j22 * v22]


def reference_map(points, rtol=1e-13, atol=1e-15):
    """(y(T), V(T)) for each point from a tight DOP853 integration over one period."""
    from scipy.integrate import solve_ivp

    ys, vs = [], []
    for y in points:
        r = solve_ivp(variational_rhs, (0.0, TWO_PI), [y[0], y[1], 1.0, 0.0, 0.0, 1.0],
                      method="DOP853", rtol=rtol, atol=atol)
        ys.append(r.y[:2, -1])
        vs.append(r.y[2:, -1].reshape(2, 2))
    return np.array(ys), np.array(vs)


def log_norms(V):
    """log |R_ii| of the QR factorisation of each matrix (the per-period Lyapunov sums)."""
    return np.log(np.abs(np.diagonal(np.linalg.qr(V)[1], axis1=-2, axis2=-1)))


# ---------------------------------------------------------------- the peers
def scipy_lyapunov(points, periods, rtol, atol):
    """solve_ivp DOP853 on the hand-written variational system, QR every period."""
    from scipy.integrate import solve_ivp

    out = []
    for y in points:
        z = np.array([y[0], y[1], 1.0, 0.0, 0.0, 1.0])
        acc = np.zeros(2)
        for k in range(periods):
            r = solve_ivp(variational_rhs, (k * TWO_PI, (k + 1) * TWO_PI), z, method="DOP853",
                          rtol=rtol, atol=atol)
            zk = r.y[:, -1]
            q, rr = np.linalg.qr(zk[2:].reshape(2, 2))
            acc += np.log(np.abs(np.diag(rr)))
            z = np.concatenate([zk[:2], q.ravel()])
        out.append(acc / (periods * TWO_PI))
    return np.array(out)


def scipy_error(points, ref_y, rtol, atol):
    from scipy.integrate import solve_ivp

    ys = []
    for y in points:
        r = solve_ivp(variational_rhs, (0.0, TWO_PI), [y[0], y[1], 1.0, 0.0, 0.0, 1.0],
                      method="DOP853", rtol=rtol, atol=atol)
        ys.append(r.y[:2, -1])
    return float(np.abs(np.array(ys) - ref_y).max())


def jitcode_module():
    """jitcode_lyap for equations (3.2), compiled once (returns the object and the time)."""
    import symengine
    from jitcode import jitcode_lyap, t, y

    al, de, mu, J = (PARAMS[k] for k in ("alpha", "delta", "mu", "J"))
    D = J + mu * (1 - mu) * symengine.sin(t) ** 2
    A = y(1) - al * mu * symengine.cos(t)
    f = [A * (de * A + mu * symengine.cos(t) * D) / D**2, -de * A * y(0) / D]
    start = time.perf_counter()
    ode = jitcode_lyap(f, n_lyap=2, simplify=False, verbose=False)
    # jitcode builds its module with setuptools' setup(), which reads a pyproject.toml in the
    # working directory: this project's (a PEP 639 licence string) fails setuptools' older
    # schema, so the build runs in an empty directory
    here = os.getcwd()
    with tempfile.TemporaryDirectory() as tmp:
        os.chdir(tmp)
        try:
            ode.compile_C(extra_compile_args=["-O3", "-march=native"], verbose=False,
                          modulename="bench_sleigh_jitcode")
        finally:
            os.chdir(here)
    return ode, time.perf_counter() - start


def _jitcode_integrator(ode, rtol, atol):
    # jitcode 1.7 restores the old state on set_integrator with the wrong dimension for
    # jitcode_lyap; forget the old integrator first (it is replaced anyway)
    ode.integrator = None
    ode.set_integrator("dop853", rtol=rtol, atol=atol)


def _jitcode_start(ode, y0):
    """Start from y0 with the identity as tangent frame, as the other methods do (jitcode_lyap
    itself would draw random tangent vectors)."""
    from jitcode import jitcode, jitcode_lyap

    assert isinstance(ode, jitcode_lyap)
    jitcode.set_initial_value(ode, np.concatenate([np.asarray(y0, float), np.eye(2).ravel()]),
                              0.0)


def jitcode_lyapunov(ode, points, periods, rtol, atol):
    out = []
    _jitcode_integrator(ode, rtol, atol)
    for y0 in points:
        _jitcode_start(ode, y0)
        acc = np.zeros(2)
        for k in range(periods):
            _, lyaps, _ = ode.integrate((k + 1) * TWO_PI)
            acc += lyaps * TWO_PI
        out.append(np.sort(acc / (periods * TWO_PI))[::-1])
    return np.array(out)


def jitcode_error(ode, points, ref_y, rtol, atol):
    ys = []
    _jitcode_integrator(ode, rtol, atol)
    for y0 in points:
        _jitcode_start(ode, y0)
        state, _, _ = ode.integrate(TWO_PI)
        ys.append(np.array(state))
    return float(np.abs(np.array(ys) - ref_y).max())


NUMBA = None


def numba_module():
    """The same fixed-step RK8 (sleigh's DOP853 tableau) on the hand-written variational
    system, compiled by numba, trajectories in parallel (prange), Gram-Schmidt every period.
    Returns ``run(points, periods, steps) -> (exponents, y_final)`` and the compile time."""
    global NUMBA
    if NUMBA is not None:
        return NUMBA
    import logging

    import numba

    logging.getLogger("numba").setLevel(logging.WARNING)  # its compiler passes log at DEBUG

    from sleigh.integrate.ensemble import RK8

    A, B, C = np.array(RK8.A), np.array(RK8.b), np.array(RK8.c)
    S = len(B)
    al, de, mu, J = (PARAMS[k] for k in ("alpha", "delta", "mu", "J"))

    @numba.njit(cache=False, fastmath=False)
    def rhs(t, z, out):
        c, s = math.cos(t), math.sin(t)
        D = J + mu * (1 - mu) * s * s
        Aq = z[1] - al * mu * c
        out[0] = Aq * (de * Aq + mu * c * D) / (D * D)
        out[1] = -de * Aq * z[0] / D
        j12 = (2 * de * Aq + mu * c * D) / (D * D)
        j21 = -de * Aq / D
        j22 = -de * z[0] / D
        out[2] = j12 * z[4]
        out[3] = j12 * z[5]
        out[4] = j21 * z[2] + j22 * z[4]
        out[5] = j21 * z[3] + j22 * z[5]

    @numba.njit(parallel=True, cache=False, fastmath=False)
    def run(points, periods, steps):
        n = points.shape[0]
        lam = np.zeros((n, 2))
        yf = np.zeros((n, 2))
        h = TWO_PI / steps
        for i in numba.prange(n):
            z = np.array([points[i, 0], points[i, 1], 1.0, 0.0, 0.0, 1.0])
            K = np.zeros((S, 6))
            tmp = np.zeros(6)
            acc = np.zeros(2)
            for _k in range(periods):
                for j in range(steps):
                    t = j * h
                    for st in range(S):
                        for q in range(6):
                            v = z[q]
                            for r in range(st):
                                v += h * A[st, r] * K[r, q]
                            tmp[q] = v
                        rhs(t + C[st] * h, tmp, K[st])
                    for q in range(6):
                        v = 0.0
                        for st in range(S):
                            v += B[st] * K[st, q]
                        z[q] += h * v
                # Gram-Schmidt of the columns (z[2], z[4]) and (z[3], z[5])
                n1 = math.sqrt(z[2] * z[2] + z[4] * z[4])
                z[2] /= n1
                z[4] /= n1
                d = z[2] * z[3] + z[4] * z[5]
                z[3] -= d * z[2]
                z[5] -= d * z[4]
                n2 = math.sqrt(z[3] * z[3] + z[5] * z[5])
                z[3] /= n2
                z[5] /= n2
                acc[0] += math.log(n1)
                acc[1] += math.log(n2)
            lam[i, 0] = acc[0] / (periods * TWO_PI)
            lam[i, 1] = acc[1] / (periods * TWO_PI)
            yf[i, 0] = z[0]
            yf[i, 1] = z[1]
        return lam, yf

    start = time.perf_counter()
    run(np.zeros((2, 2)) + 0.1, 1, 8)
    NUMBA = (run, time.perf_counter() - start)
    return NUMBA


def numba_error(points, ref_y, steps):
    run, _ = numba_module()
    _, yf = run(np.ascontiguousarray(points), 1, steps)
    return float(np.abs(yf - ref_y).max())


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


def measured_peak(threads: int, vec: dict, repeats: int = 5) -> tuple[float, float] | None:
    """GFLOP/s of independent fused multiply-adds on ``threads`` threads (best of a few),
    ``vec['accumulators']`` chains of ``vec['width']`` doubles (:func:`cpu_vector`): per
    second of wall time, and per second of CPU time of one core."""
    if compiled.unavailable_reason() is not None:
        return None
    with tempfile.TemporaryDirectory() as tmp:
        src = Path(tmp) / "peak.c"
        exe = Path(tmp) / "peak"
        src.write_text(PEAK_C.replace("@WIDTH@", str(vec["width"]))
                       .replace("@ACC@", str(vec["accumulators"])))
        r = subprocess.run([compiled.compiler(), "-O3", "-march=native", "-pthread", "-o",
                            str(exe), str(src)], capture_output=True, text=True)
        if r.returncode:
            return None
        iters = 20_000_000
        best, best_cpu = math.inf, math.inf
        for _ in range(repeats):
            out = subprocess.run([str(exe), str(threads), str(iters)], capture_output=True,
                                 text=True).stdout.split()
            best, best_cpu = min(best, float(out[0])), min(best_cpu, float(out[1]))
    flops = threads * iters * vec["accumulators"] * vec["width"] * 2
    return flops / best / 1e9, flops / best_cpu / 1e9 / threads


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


# ---------------------------------------------------------------- main
def attractor_points(system, n, rng):
    """n points spread over a box around the attractor, relaxed onto it for 100 periods (at
    the steps sleigh chooses for them)."""
    y = np.column_stack([rng.uniform(-1.0, 1.5, n), rng.uniform(-0.6, 0.6, n)])
    r = lyapunov_spectrum(system, y, periods=2, transient=100, blocks=2)
    ok = r.status == 0
    return r.y_final[ok]


def _cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def timed(fn, repeats):
    """Median wall time, all wall times, median CPU time (all threads), the last result."""
    times, cpus = [], []
    result = None
    for _ in range(repeats):
        c0, start = _cpu(), time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - start)
        cpus.append(_cpu() - c0)
    return float(np.median(times)), times, float(np.median(cpus)), result


PEERS = {"numba": "numba", "jax": "jax", "diffrax": "diffrax", "jitcode": "jitcode"}


def missing_peers() -> list[str]:
    """The peers of the optional extra ``peers`` that are not installed."""
    import importlib.util

    return [name for name, mod in PEERS.items() if importlib.util.find_spec(mod) is None]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--trajectories", type=int, default=10_000)
    ap.add_argument("--periods", type=int, default=100,
                    help="periods per timed run of ours (10 blocks)")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--subset", type=int, default=20, help="trajectories for the slow peers")
    ap.add_argument("--peer-periods", type=int, default=10)
    ap.add_argument("--samples", type=int, default=64, help="points for the accuracy check")
    ap.add_argument("--json", help="also write the results to this file")
    args = ap.parse_args(argv)

    reason = compiled.unavailable_reason()
    if reason is not None:
        print(f"compiled backend unavailable ({reason}); nothing to benchmark", file=sys.stderr)
        return 1
    system = sleigh.load("transverse", **PARAMS)
    cores = os.cpu_count() or 1
    rng = np.random.default_rng(2024)
    load0 = os.getloadavg()
    print(f"transverse {PARAMS}; {cores} cores; load average at start "
          f"{', '.join(f'{v:.2f}' for v in load0)}")
    missing = missing_peers()
    print("peers missing (pip install -e '.[peers]'): " + (", ".join(missing) or "none")
          + "; jax and diffrax have no contender here yet")

    # ---- accuracy: steps per period for the fixed-step RK8, tolerances for the peers
    points = attractor_points(system, args.trajectories, rng)
    sample = points[: args.samples]
    ref_y, ref_V = reference_map(sample)
    ref_check, _ = reference_map(sample[:8], rtol=1e-12, atol=1e-14)
    ref_err = float(np.abs(ref_check - ref_y[:8]).max())
    print(f"reference: DOP853 rtol 1e-13 (differs from rtol 1e-12 by {ref_err:.1e}); "
          f"{len(sample)} sample points on the attractor")
    ref_logs = log_norms(ref_V)
    probe = lyapunov_spectrum(system, points, periods=2, transient=0, blocks=2,
                              backend="compiled")
    auto = probe.steps
    print(f"sleigh's own choice on the {len(points)} points: {auto.line()}")
    rows_acc = []
    cheapest = None
    for steps in sorted({24, 32, 40, 48, 56, 64, 72, 80, auto.steps}):
        pm = compiled.CompiledPeriodMap(system, steps=steps)
        n = len(sample)
        yo, _, lg, _, _ = pm.advance(sample, np.broadcast_to(np.eye(2), (n, 2, 2)).copy(),
                                     np.zeros(n), np.broadcast_to(system.p, (n, 4)).copy(),
                                     np.full(n, TWO_PI / steps), 1, 1e8)
        e_state = float(np.abs(yo - ref_y).max())
        e_tan = float(np.abs(lg[:, 0] - ref_logs).max())
        rows_acc.append((steps, e_state, e_tan))
        if cheapest is None and e_state <= TARGET_ERROR:
            cheapest = steps
    print("RK8 steps per period -> per-period error against DOP853 (state, tangent log-norms):")
    for steps, es, et in rows_acc:
        mark = ("  <- sleigh's choice (estimate x safety <= 1e-9)" if steps == auto.steps else
                "  <- cheapest meeting 1e-9 on the sample" if steps == cheapest else "")
        print(f"  {steps:3d}: {es:.2e}  {et:.2e}{mark}")
    chosen = auto.steps
    err_ours = dict((s_, (es, et)) for s_, es, et in rows_acc)[chosen]

    def peer_tolerance(error_of, label):
        for rtol in (1e-9, 3e-10, 1e-10, 3e-11, 1e-11, 3e-12, 1e-12):
            e = error_of(rtol, rtol * 1e-2)
            if e <= TARGET_ERROR:
                print(f"{label}: rtol {rtol:g}, atol {rtol * 1e-2:g} -> per-period error "
                      f"{e:.2e}")
                return rtol, e
        return 1e-12, e

    sub = points[: args.subset]
    rtol_sp, err_sp = peer_tolerance(lambda r, a: scipy_error(sample[:16], ref_y[:16], r, a),
                                     "scipy DOP853")
    ode = jit_compile = None
    if "jitcode" not in missing:
        try:
            ode, jit_compile = jitcode_module()
            rtol_jc, err_jc = peer_tolerance(
                lambda r, a: jitcode_error(ode, sample[:16], ref_y[:16], r, a), "jitcode dop853")
        except Exception as exc:  # noqa: BLE001 - a failing peer is reported, not fatal
            ode = None
            print(f"jitcode failed: {type(exc).__name__}: {exc}")
    nb_steps = nb_compile = None
    if "numba" not in missing:
        _, nb_compile = numba_module()
        for steps in (24, 32, 40, 48, 56, 64, 72, 80, 96):
            e = numba_error(sample, ref_y, steps)
            if e <= TARGET_ERROR:
                nb_steps, err_nb = steps, e
                print(f"numba RK8: {steps} steps -> per-period error {e:.2e}")
                break

    # ---- timings, interleaved: each repeat runs every contender once, in turn
    N = len(points)
    lyapunov_spectrum(system, points[:64], periods=2, transient=0, blocks=2,
                      steps_per_period=chosen, backend="compiled")
    n_np = min(N, 1000)

    def ours(threads=None, y=points, periods=args.periods, backend="compiled"):
        return lyapunov_spectrum(system, y, periods=periods, transient=0,
                                 blocks=min(10, periods), backend=backend, threads=threads)

    contenders = [
        ("sleigh compiled", N, args.periods, lambda: ours(), err_ours[0]),
        ("sleigh compiled, 1 thread", N, args.periods, lambda: ours(threads=1), err_ours[0]),
        ("sleigh numpy", n_np, 2, lambda: ours(y=points[:n_np], periods=2, backend="numpy"),
         err_ours[0]),
        ("scipy solve_ivp DOP853", len(sub), args.peer_periods,
         lambda: scipy_lyapunov(sub, args.peer_periods, rtol_sp, rtol_sp * 1e-2), err_sp)]
    if nb_steps is not None:
        run_nb, _ = numba_module()
        contenders.append((f"numba RK8 ({nb_steps} steps, prange)", N, args.periods,
                           lambda: run_nb(np.ascontiguousarray(points), args.periods, nb_steps),
                           err_nb))
    if ode is not None:
        contenders.append(("jitcode_lyap (dop853)", len(sub), args.peer_periods,
                           lambda: jitcode_lyapunov(ode, sub, args.peer_periods, rtol_jc,
                                                    rtol_jc * 1e-2), err_jc))
    walls = {c[0]: [] for c in contenders}
    cpus = {c[0]: [] for c in contenders}
    results = {}
    for rep in range(args.repeats):
        for name, _, _, fn, _ in contenders:
            if rep >= 3 and name not in ("sleigh compiled", "sleigh compiled, 1 thread") \
                    and not name.startswith("numba"):
                continue  # the slow peers: three runs
            c0, t0 = _cpu(), time.perf_counter()
            results[name] = fn()
            walls[name].append(time.perf_counter() - t0)
            cpus[name].append(_cpu() - c0)
    t_ours = float(np.median(walls["sleigh compiled"]))
    c_ours = float(np.median(cpus["sleigh compiled"]))
    c_one = float(np.median(cpus["sleigh compiled, 1 thread"]))
    res_ours = results["sleigh compiled"]
    rate_ours = N * args.periods / t_ours
    cpu_rate_ours = N * args.periods / c_ours
    print()
    print("rate: trajectory-periods per second of wall time; per CPU s: per second of CPU time")
    print("of the process (all threads), which the other work on the machine does not inflate;")
    print("medians of runs interleaved with the other contenders")
    print(f"{'method':<33}{'traj x periods':>15}{'wall s':>8}{'rate':>10}{'per CPU s':>11}"
          f"{'ours/it':>10}{'(CPU)':>10}{'map err':>9}")
    table = []
    for name, ntraj, nper, _, err in contenders:
        t, c = float(np.median(walls[name])), float(np.median(cpus[name]))
        rate, crate = ntraj * nper / t, ntraj * nper / c
        table.append({"method": name, "trajectories": ntraj, "periods": nper, "seconds": t,
                      "cpu_seconds": c, "rate": rate, "rate_per_cpu_second": crate,
                      "ratio": rate_ours / rate, "ratio_cpu": cpu_rate_ours / crate,
                      "map_error": err})
        print(f"{name:<33}{f'{ntraj} x {nper}':>15}{t:>8.3f}{rate:>10.3g}{crate:>11.3g}"
              f"{rate_ours / rate:>10.3g}{cpu_rate_ours / crate:>10.3g}{err:>9.1e}")
    print(f"sleigh compiled runs: {', '.join(f'{v:.3f}' for v in walls['sleigh compiled'])} s"
          f"; {chosen} steps a period (chosen in each run, the pilot included in the time)"
          + (f"; jitcode compile {jit_compile:.1f} s" if jit_compile else "")
          + (f"; numba compile {nb_compile:.1f} s" if nb_compile else "") + ", not counted")
    print(f"with the {cores} cores to itself, ours would run at about {cores} x "
          f"{N * args.periods / c_one:.3g} = {cores * N * args.periods / c_one:.3g} "
          "trajectory-periods/s (single-thread rate per CPU second times the cores)")

    mine = ours(y=sub, periods=args.peer_periods).exponents[:, [0, 2]]
    agree = f"|ours - scipy| max {np.abs(mine - results['scipy solve_ivp DOP853']).max():.1e}"
    if ode is not None:
        agree += f", |ours - jitcode| max {np.abs(mine - results['jitcode_lyap (dop853)']).max():.1e}"
    print(f"agreement on the subset after {args.peer_periods} periods: {agree}")
    print(f"ensemble mean exponents (ours, {N} x {args.periods} periods): "
          f"{np.round(np.nanmean(res_ours.exponents, axis=0), 4)}")

    # ---- floating-point work against the FMA peak of this CPU
    from sleigh.analysis.lyapunov import MAX_GROUP, MIN_CALL

    st = compiled.kernel_stats(system)
    main_ops = sum(st["main"].values())
    pre_ops = sum(v for k, v in st["pre"].items() if k not in ("sin", "cos"))
    trig = st["pre"].get("sin", 0) + st["pre"].get("cos", 0)
    gs = 2 * 2 * 2 + 2 * 2 + 2 * 3  # one projection, two norms, scaling (m = 2)
    per_tp = chosen * main_ops + gs
    pre_per_call = chosen * (pre_ops + 30 * trig)  # a vector sin or cos is about 30 flops
    size = args.periods // min(10, args.periods)
    per_call = size * min(min(10, args.periods), MAX_GROUP, max(1, -(-MIN_CALL // size)))
    amortised = pre_per_call / per_call
    flops_tp = per_tp + amortised
    gflops = N * args.periods * flops_tp / t_ours / 1e9
    gflops_core = N * args.periods * flops_tp / c_ours / 1e9  # per core-second
    vec = cpu_vector()
    peak_all = measured_peak(cores, vec)
    peak_one = measured_peak(1, vec)
    ghz = nominal_ghz()
    print()
    print(f"flops per trajectory-period: {chosen} steps x {main_ops} of the compiled step "
          f"+ {gs} (Gram-Schmidt) = {per_tp}, plus the hoisted time/parameter part "
          f"({pre_ops} ops and {trig} sin/cos per step, once per call of {per_call} periods) "
          f"{amortised:.0f}: {flops_tp:.0f}")
    print(f"achieved: {gflops:.1f} GFLOP/s of wall time on {cores} cores; {gflops_core:.1f} "
          "GFLOP/s per second of CPU time of one core")
    print(f"CPU: {vec['isa']} ({vec['width']} doubles a vector, {vec['registers']} vector "
          f"registers); FMA loop of {vec['accumulators']} independent accumulators, same flags")
    if peak_all and peak_one:
        print(f"FMA peak measured: {peak_all[0]:.1f} GFLOP/s of wall time on {cores} cores, "
              f"{peak_one[1]:.1f} per CPU second of one core: ours is "
              f"{100 * gflops / peak_all[0]:.0f}% (wall) and {100 * gflops_core / peak_one[1]:.0f}%"
              " (per core) of it")
    if ghz:
        units = 2 if vec["fma"] else 1
        nominal = ghz * units * vec["width"] * 2
        print(f"nominal peak: {ghz:.2f} GHz x {units} FMA units x {vec['width']} doubles x 2 = "
              f"{nominal:.0f} GFLOP/s per core, {cores * nominal:.0f} on {cores}: ours is "
              f"{100 * gflops_core / nominal:.0f}% per core")
    load1 = os.getloadavg()
    print(f"target 1e6 trajectory-periods/s (wall): {'met' if rate_ours >= 1e6 else 'not met'}"
          f" ({rate_ours:.3g}); load average at end {', '.join(f'{v:.2f}' for v in load1)}")
    if args.json:
        Path(args.json).write_text(json.dumps({
            "steps_per_period": chosen, "steps_choice": auto.to_dict(), "cheapest": cheapest,
            "accuracy": rows_acc, "table": table, "peers_missing": missing,
            "gflops": gflops, "gflops_per_core_second": gflops_core, "cpu": vec,
            "peak_measured": peak_all, "peak_one_core": peak_one,
            "flops_per_trajectory_period": flops_tp,
            "load_start": load0, "load_end": load1}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
