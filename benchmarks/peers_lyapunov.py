"""The peers of ``bench_lyapunov.py``: the transverse law's variational equations (3.2) written
by hand, with the parameters alpha and mu per trajectory (delta and J shared), integrated by
each peer the way a performance-minded user would write it, Gram-Schmidt every period.

Every ``run(points, params, periods, setting) -> (exponents, y_final)``; ``params`` is
(N, 2): alpha, mu. ``setting`` is the steps per period of a fixed-step method or the rtol of
an adaptive one. Each ``make_*`` returns ``(run, compile seconds)`` and compiles once.
"""

from __future__ import annotations

import math
import os
import tempfile
import time

import numpy as np

TWO_PI = 2 * math.pi
DELTA, J = 0.3, 0.25


def variational_rhs(t, z, al, mu, de=DELTA, J=J):
    """Equations (3.2) with their variational equations; z = (Z1, Z2, V11, V12, V21, V22),
    V the 2 x 2 fundamental matrix (row-major)."""
    c, s = math.cos(t), math.sin(t)
    D = J + mu * (1 - mu) * s * s
    A = z[1] - al * mu * c
    f1 = A * (de * A + mu * c * D) / (D * D)
    f2 = -de * A * z[0] / D
    j12 = (2 * de * A + mu * c * D) / (D * D)
    j21 = -de * A / D
    j22 = -de * z[0] / D
    return [f1, f2, j12 * z[4], j12 * z[5], j21 * z[2] + j22 * z[4], j21 * z[3] + j22 * z[5]]


def _gram_schmidt(V):
    q, r = np.linalg.qr(V)
    return q, np.log(np.abs(np.diag(r)))


# ------------------------------------------------------------------------------ scipy
def scipy_run(points, params, periods, rtol):
    """solve_ivp DOP853, one trajectory at a time, atol = rtol / 100."""
    from scipy.integrate import solve_ivp

    lam, yf = [], []
    for y, (al, mu) in zip(points, params, strict=True):
        z = np.array([y[0], y[1], 1.0, 0.0, 0.0, 1.0])
        acc = np.zeros(2)
        for k in range(periods):
            r = solve_ivp(variational_rhs, (k * TWO_PI, (k + 1) * TWO_PI), z, method="DOP853",
                          rtol=rtol, atol=rtol * 1e-2, args=(al, mu))
            zk = r.y[:, -1]
            q, lg = _gram_schmidt(zk[2:].reshape(2, 2))
            acc += lg
            z = np.concatenate([zk[:2], q.ravel()])
        lam.append(acc / (periods * TWO_PI))
        yf.append(z[:2])
    return np.array(lam), np.array(yf)


# ------------------------------------------------------------------------------ jitcode
def make_jitcode():
    """jitcode_lyap for (3.2) with alpha and mu as control parameters, compiled once."""
    import symengine
    from jitcode import jitcode, jitcode_lyap, t, y

    al, mu = symengine.symbols("al mu")
    D = J + mu * (1 - mu) * symengine.sin(t) ** 2
    A = y(1) - al * mu * symengine.cos(t)
    f = [A * (DELTA * A + mu * symengine.cos(t) * D) / D**2, -DELTA * A * y(0) / D]
    start = time.perf_counter()
    ode = jitcode_lyap(f, n_lyap=2, simplify=False, verbose=False, control_pars=[al, mu])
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

    def run(points, params, periods, rtol):
        lam, yf = [], []
        # jitcode 1.7 restores the old state on set_integrator with the wrong dimension for
        # jitcode_lyap; forget the old integrator first (it is replaced anyway)
        ode.integrator = None
        ode.set_integrator("dop853", rtol=rtol, atol=rtol * 1e-2)
        for y0, (a, m) in zip(points, params, strict=True):
            ode.set_parameters(a, m)
            # start from y0 with the identity as the tangent frame, as the other methods do
            jitcode.set_initial_value(ode, np.concatenate([np.asarray(y0, float),
                                                           np.eye(2).ravel()]), 0.0)
            acc = np.zeros(2)
            state = y0
            for k in range(periods):
                state, lyaps, _ = ode.integrate((k + 1) * TWO_PI)
                acc += lyaps * TWO_PI
            lam.append(np.sort(acc / (periods * TWO_PI))[::-1])
            yf.append(np.array(state[:2]))
        return np.array(lam), np.array(yf)

    return run, time.perf_counter() - start


# ------------------------------------------------------------------------------ numba
def make_numba(tabulated: bool):
    """Fixed-step RK8 (sleigh's DOP853 tableau) on the hand-written system, compiled by numba,
    trajectories in parallel (``prange``). ``tabulated``: the parts that depend on time and
    parameters only (alpha mu cos, mu cos D, 1/D, 1/D^2) are computed once per trajectory for
    the stage times of a period and read from a table every period (sleigh's own trick)."""
    import logging

    import numba

    logging.getLogger("numba").setLevel(logging.WARNING)  # its compiler passes log at DEBUG

    from sleigh.integrate.ensemble import RK8

    A, B, C = np.array(RK8.A), np.array(RK8.b), np.array(RK8.c)
    S = len(B)
    de, JJ = DELTA, J

    @numba.njit(cache=False, fastmath=False, inline="always")
    def rhs_tab(z, amc, mcd, iD, iD2, out):
        Aq = z[1] - amc
        out[0] = Aq * (de * Aq + mcd) * iD2
        out[1] = -de * Aq * z[0] * iD
        j12 = (2 * de * Aq + mcd) * iD2
        j21 = -de * Aq * iD
        j22 = -de * z[0] * iD
        out[2] = j12 * z[4]
        out[3] = j12 * z[5]
        out[4] = j21 * z[2] + j22 * z[4]
        out[5] = j21 * z[3] + j22 * z[5]

    @numba.njit(cache=False, fastmath=False, inline="always")
    def coefficients(t, al, mu):
        c, s = math.cos(t), math.sin(t)
        D = JJ + mu * (1 - mu) * s * s
        return al * mu * c, mu * c * D, 1.0 / D, 1.0 / (D * D)

    @numba.njit(cache=False, fastmath=False, inline="always")
    def gram_schmidt(z, acc):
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

    @numba.njit(parallel=True, cache=False, fastmath=False)
    def run(points, params, periods, steps):
        n = points.shape[0]
        lam = np.zeros((n, 2))
        yf = np.zeros((n, 2))
        h = TWO_PI / steps
        for i in numba.prange(n):
            al, mu = params[i, 0], params[i, 1]
            z = np.array([points[i, 0], points[i, 1], 1.0, 0.0, 0.0, 1.0])
            K = np.zeros((S, 6))
            tmp = np.zeros(6)
            acc = np.zeros(2)
            tab = np.zeros((steps, S, 4))
            if tabulated:
                for j in range(steps):
                    for st in range(S):
                        a0, a1, a2, a3 = coefficients(j * h + C[st] * h, al, mu)
                        tab[j, st, 0] = a0
                        tab[j, st, 1] = a1
                        tab[j, st, 2] = a2
                        tab[j, st, 3] = a3
            for _k in range(periods):
                for j in range(steps):
                    for st in range(S):
                        for q in range(6):
                            v = z[q]
                            for r in range(st):
                                v += h * A[st, r] * K[r, q]
                            tmp[q] = v
                        if tabulated:
                            rhs_tab(tmp, tab[j, st, 0], tab[j, st, 1], tab[j, st, 2],
                                    tab[j, st, 3], K[st])
                        else:
                            a0, a1, a2, a3 = coefficients(j * h + C[st] * h, al, mu)
                            rhs_tab(tmp, a0, a1, a2, a3, K[st])
                    for q in range(6):
                        v = 0.0
                        for st in range(S):
                            v += B[st] * K[st, q]
                        z[q] += h * v
                gram_schmidt(z, acc)
            lam[i, 0] = acc[0] / (periods * TWO_PI)
            lam[i, 1] = acc[1] / (periods * TWO_PI)
            yf[i, 0] = z[0]
            yf[i, 1] = z[1]
        return lam, yf

    start = time.perf_counter()
    run(np.zeros((2, 2)) + 0.1, np.full((2, 2), 0.5), 1, 8)
    return run, time.perf_counter() - start


# ------------------------------------------------------------------------------ JAX
def _jax_rhs(jnp):
    def rhs(t, z, al, mu):
        c, s = jnp.cos(t), jnp.sin(t)
        D = J + mu * (1 - mu) * s * s
        A = z[1] - al * mu * c
        j12 = (2 * DELTA * A + mu * c * D) / (D * D)
        j21 = -DELTA * A / D
        j22 = -DELTA * z[0] / D
        return jnp.stack([A * (DELTA * A + mu * c * D) / (D * D), -DELTA * A * z[0] / D,
                          j12 * z[4], j12 * z[5], j21 * z[2] + j22 * z[4],
                          j21 * z[3] + j22 * z[5]])
    return rhs


def _jax_gram_schmidt(jnp, z):
    n1 = jnp.sqrt(z[2] ** 2 + z[4] ** 2)
    v11, v21 = z[2] / n1, z[4] / n1
    d = v11 * z[3] + v21 * z[5]
    v12, v22 = z[3] - d * v11, z[5] - d * v21
    n2 = jnp.sqrt(v12 ** 2 + v22 ** 2)
    return (jnp.stack([z[0], z[1], v11, v12 / n2, v21, v22 / n2]),
            jnp.stack([jnp.log(n1), jnp.log(n2)]))


def _jitted(build, jnp):
    """``(run, cache)``: ``run(points, params, periods, steps)`` with the function that
    ``build(periods, steps)`` jit-compiles, built once per (periods, steps)."""
    cache: dict = {}

    def run(points, params, periods, steps):
        key = (periods, steps)
        if key not in cache:
            cache[key] = build(periods, steps)
        lam, yf = cache[key](jnp.asarray(points), jnp.asarray(params))
        return np.asarray(lam), np.asarray(yf)

    return run, cache


def make_jax():
    """Fixed-step RK8 (sleigh's tableau) in JAX, float64: ``vmap`` over the trajectories,
    ``lax.scan`` over the periods and ``fori_loop`` over the steps, jit-compiled once per
    step count (the compile is timed apart)."""
    import jax

    jax.config.update("jax_enable_x64", True)
    import jax.numpy as jnp

    from sleigh.integrate.ensemble import RK8

    A, B, C = np.array(RK8.A), np.array(RK8.b), np.array(RK8.c)
    S = len(B)
    rhs = _jax_rhs(jnp)

    def build(periods, steps):
        h = TWO_PI / steps

        def step(j, z, al, mu):
            t = j * h
            ks = []
            for st in range(S):
                zi = z
                for r in range(st):
                    if A[st, r] != 0.0:
                        zi = zi + (h * A[st, r]) * ks[r]
                ks.append(rhs(t + C[st] * h, zi, al, mu))
            return z + h * sum(B[st] * ks[st] for st in range(S) if B[st] != 0.0)

        def one(y0, p):
            z0 = jnp.concatenate([y0, jnp.array([1.0, 0.0, 0.0, 1.0])])

            def period(z, _):
                z = jax.lax.fori_loop(0, steps, lambda j, zz: step(j, zz, p[0], p[1]), z)
                return _jax_gram_schmidt(jnp, z)

            z, logs = jax.lax.scan(period, z0, None, length=periods)
            return logs.sum(axis=0) / (periods * TWO_PI), z[:2]

        return jax.jit(jax.vmap(one))

    return _jitted(build, jnp)


def make_diffrax():
    """diffrax's Dopri8 at a constant step, ``vmap`` over the trajectories, ``lax.scan`` over
    the periods, one ``diffeqsolve`` a period (jit-compiled once per step count)."""
    import diffrax
    import jax

    jax.config.update("jax_enable_x64", True)
    import jax.numpy as jnp

    rhs = _jax_rhs(jnp)
    term = diffrax.ODETerm(lambda t, z, args: rhs(t, z, args[0], args[1]))
    solver = diffrax.Dopri8()

    def build(periods, steps):
        def one(y0, p):
            z0 = jnp.concatenate([y0, jnp.array([1.0, 0.0, 0.0, 1.0])])

            def period(carry, k):
                t0 = k * TWO_PI
                sol = diffrax.diffeqsolve(term, solver, t0, t0 + TWO_PI, TWO_PI / steps, carry,
                                          args=(p[0], p[1]),
                                          stepsize_controller=diffrax.ConstantStepSize(),
                                          saveat=diffrax.SaveAt(t1=True), max_steps=steps + 1)
                return _jax_gram_schmidt(jnp, sol.ys[-1])

            z, logs = jax.lax.scan(period, z0, jnp.arange(periods, dtype=float))
            return logs.sum(axis=0) / (periods * TWO_PI), z[:2]

        return jax.jit(jax.vmap(one))

    return _jitted(build, jnp)
