"""The integration core of the analyses: an ensemble of trajectories sampled at a fixed
number of points per excitation period, optionally with the configuration ``(phi, X, Y)``.

:func:`sample_flow` is what the stroboscopic map, growth, diffusion, the contact point and
scattering call. ``method="rk8"`` (the default) takes fixed RK8 steps, compiled to C over
SIMD lanes where a C compiler is present (:class:`sleigh.tangent.compiled.CompiledFlow`),
else with numpy (:func:`sleigh.integrate.ensemble.integrate`; ``SLEIGH_NO_COMPILE=1``
forces it). The adaptive methods stay available: the scipy ones (``"DOP853"``, ``"Radau"``,
...) through :mod:`sleigh.integrate.flow`, and ``"cvodes"`` through
:func:`sleigh.integrate.solve_casadi`.

Accuracy of the fixed steps. :data:`STEPS_PER_PERIOD` is chosen the way
``benchmarks/bench_lyapunov.py`` chooses it for the spectra: the cheapest number of steps
whose one-period map of ``(y, phi, X, Y)`` is within 1e-9 of a tight DOP853 reference
(rtol 1e-13) at points on the orbits of the paper's parameter sets (fig22, fig50, fig55,
fig07, fig20 and the scattering set), with a margin; ``benchmarks/bench_analyses.py``
prints that table. When samples are asked inside a period, the steps are rounded up to a
multiple of the samples per period, so every sample is a step end.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from sleigh.core.errors import SleighError
from sleigh.core.limits import check_memory
from sleigh.integrate.base import (
    ATOL,
    BLOWUP,
    DEFAULT_BLOWUP,
    EXPLICIT,
    FAILED,
    IMPLICIT,
    NAN,
    OK,
    RTOL,
    whole_number,
)

#: RK8 steps per period of the fixed-step default: the per-period map error of the state and
#: the configuration is below 1e-9 at the paper's parameter sets from 48 steps on (the
#: largest need, fig55's orbit near its weakly stable point and the fig22 attractor; see
#: ``benchmarks/bench_analyses.py``); 64 leaves a margin of about a factor 10 (error ~ h^8)
STEPS_PER_PERIOD = 96
#: the methods an analysis takes: the fixed-step default and the adaptive ones
METHODS = ("rk8",) + EXPLICIT + IMPLICIT + ("cvodes",)


@dataclass
class Samples:
    """Trajectories sampled ``samples_per_period`` times a period.

    ``tau`` (K + 1,) the sample times; ``y`` (K + 1, m, n) and ``q`` (K + 1, m, nq) or None;
    samples after a failure are NaN. ``status`` (m,) ``OK``, ``BLOWUP``, ``NAN`` or
    ``FAILED``; ``fail_sample`` (m,) the first bad sample or -1; ``messages`` per failed row;
    ``backend`` "compiled", "numpy", "scipy/<method>" or "cvodes"; ``steps_per_period`` the
    fixed steps (0 for adaptive methods).
    """

    tau: np.ndarray
    y: np.ndarray
    q: np.ndarray | None
    status: np.ndarray
    fail_sample: np.ndarray
    backend: str
    steps_per_period: int
    messages: dict = field(default_factory=dict)

    @property
    def failed(self) -> np.ndarray:
        return self.status != OK


def check_method(method: str) -> str:
    """``method`` if an analysis can take it (:data:`METHODS`), else an error naming it."""
    if method not in METHODS:
        raise SleighError(f"method {method!r}: expected one of {', '.join(METHODS)}")
    return method


def steps_for(samples_per_period: int, steps_per_period: int | None = None) -> int:
    """The fixed steps per period: ``steps_per_period`` (default :data:`STEPS_PER_PERIOD`)
    rounded up to a multiple of ``samples_per_period``."""
    steps = STEPS_PER_PERIOD if steps_per_period is None else whole_number(
        steps_per_period, "steps_per_period")
    return samples_per_period * math.ceil(steps / samples_per_period)


_NOTED: set = set()


def _compiled_flow(system, configuration, backend, threads):
    """The compiled flow kernel, or None where numpy is to be used (with one warning)."""
    if backend == "numpy":
        return None
    from sleigh.tangent import compiled

    reason = compiled.unavailable_reason()
    if reason is None:
        try:
            return compiled.CompiledFlow(system, configuration=configuration, threads=threads)
        except (SleighError, RuntimeError, OSError) as exc:
            reason = str(exc)
            if backend == "compiled":
                raise SleighError(f"backend='compiled' failed: {exc}") from None
            if reason not in _NOTED:
                _NOTED.add(reason)
                warnings.warn(f"compiled flow unavailable ({exc}); using numpy",
                              RuntimeWarning, stacklevel=4)
    elif backend == "compiled":
        raise SleighError(f"backend='compiled' is not available: {reason}")
    return None


def sample_flow(system, y0, *, periods: int, T: float, p=None, samples_per_period: int = 1,
                t0: float = 0.0, q0=None, method: str = "rk8",
                steps_per_period: int | None = None, backend: str = "auto",
                rtol: float = RTOL, atol: float = ATOL, blowup: float = DEFAULT_BLOWUP,
                threads: int | None = None, progress=None) -> Samples:
    """Rows ``y0`` (m, n) with parameter rows ``p`` (m, n_params; default the system's)
    sampled at ``t0 + j T / samples_per_period``, ``j = 0 .. periods * samples_per_period``.

    ``q0`` (m, nq) integrates the configuration alongside. ``method``: ``"rk8"`` (fixed steps,
    ``backend`` ``"auto"``, ``"compiled"`` or ``"numpy"``) or an adaptive one (see the
    module doc); ``rtol``/``atol`` apply to the adaptive ones only. A row whose state leaves
    ``|y| <= blowup`` or turns non-finite is marked and NaN from there on.
    """
    check_method(method)
    if backend not in ("auto", "compiled", "numpy"):
        raise SleighError(f"backend: expected auto, compiled or numpy, got {backend!r}")
    periods = whole_number(periods, "periods", zero=True)
    spp = whole_number(samples_per_period, "samples_per_period")
    y0 = np.array(y0, dtype=float).reshape(-1, system.dimension)
    m, n = y0.shape
    if p is None:
        p = np.broadcast_to(system.p, (m,) + system.p.shape[-1:])
    p = np.ascontiguousarray(np.broadcast_to(np.asarray(p, dtype=float),
                                             (m,) + system.p.shape[-1:]))
    configuration = q0 is not None
    if configuration:
        if not system.configuration_names:
            raise SleighError(f"{system.law} ({system.form}) has no configuration equations")
        q0 = np.array(np.broadcast_to(np.asarray(q0, dtype=float),
                                      (m, len(system.configuration_names))))
    K = periods * spp
    width = n + (q0.shape[1] if configuration else 0)
    # the sample times, the samples and one more copy of them (the numpy path stacks its
    # saved steps, the adaptive ones fill a full array from the solver's output)
    check_memory(8.0 * (K + 1) * (2 + 2 * m * width),
                 f"{periods} periods x {spp} samples a period of {m} trajector"
                 f"{'y' if m == 1 else 'ies'}", "periods (or the samples a period)")
    tau = t0 + T * np.arange(K + 1) / spp
    if method == "rk8":
        steps = steps_for(spp, steps_per_period)
        out = _fixed_step(system, y0, q0, p, t0, T, periods, steps, steps // spp, blowup,
                          backend, threads, progress)
    elif method == "cvodes":
        out = _cvodes(system, y0, q0, p, tau, rtol, atol, blowup)
    else:
        out = _scipy(system, y0, q0, p, tau, method, rtol, atol, blowup, progress)
    Y, Q, status, fail, backend_name, msgs = out
    return Samples(tau=tau, y=Y, q=Q, status=status, fail_sample=fail, backend=backend_name,
                   steps_per_period=steps if method == "rk8" else 0, messages=msgs)


def _finish(Z, n, fail, blowup):
    """Samples (K + 1, m, d) with failures at ``fail``: status, NaN after the failure."""
    m = Z.shape[1]
    status = np.full(m, OK)
    for i in np.flatnonzero(fail >= 0):
        k = int(fail[i])
        status[i] = NAN if not np.all(np.isfinite(Z[k, i])) else BLOWUP
        Z[k:, i] = np.nan
    msgs = {int(i): (f"{'blow-up' if status[i] == BLOWUP else 'NaN or infinity'} by sample "
                     f"{int(fail[i])} (|y| > {blowup:g} or not finite)")
            for i in np.flatnonzero(fail >= 0)}
    return status, msgs


def _fixed_step(system, y0, q0, p, t0, T, periods, steps, every, blowup, backend, threads,
                progress):
    m, n = y0.shape
    nq = 0 if q0 is None else q0.shape[1]
    h = T / steps
    kern = _compiled_flow(system, nq > 0, backend, threads)
    if kern is not None:
        # calls of a bounded size keep the sample buffer small and let progress be shown
        per_call = max(1, min(periods, 2_000_000 // max(1, m * (n + nq) * steps // every)))
        Z = np.empty((periods * steps // every + 1, m, n + nq))
        Z[0, :, :n] = y0
        if nq:
            Z[0, :, n:] = q0
        fail = np.full(m, -1)
        y, q, done, s = y0, q0, 0, 0
        while done < periods:
            k = min(per_call, periods - done)
            smp, fl = kern.run(y, q, t0 + done * T, p, h, k, steps, every, blowup)
            ns = smp.shape[0] - 1
            Z[s + 1:s + 1 + ns] = smp[1:]
            newly = (fl >= 0) & (fail < 0)
            fail[newly] = s + fl[newly]
            y, q = smp[-1, :, :n], (smp[-1, :, n:] if nq else None)
            done += k
            s += ns
            if progress is not None:
                progress(done, periods)
        status, msgs = _finish(Z, n, fail, blowup)
        return Z[..., :n], (Z[..., n:] if nq else None), status, fail, "compiled", msgs
    from sleigh.integrate.ensemble import integrate

    mod = system.functions
    if nq:
        z0 = np.concatenate([y0, q0], axis=-1)

        def fun(t, z):
            yy = z[..., :n]
            return np.concatenate([mod.rhs(t, yy, p), mod.configuration(t, yy, z[..., n:], p)],
                                  axis=-1)
    else:
        z0 = y0

        def fun(t, z):
            return mod.rhs(t, z, p)

    total = periods * steps
    cb = None
    if progress is not None:
        def cb(k, t, z):
            if k % steps == 0:
                progress(k // steps, periods)
    sol = integrate(fun, z0, (t0, t0 + periods * T), max(total, 1), save_every=every,
                    blowup=blowup, monitor=n, callback=cb)
    Z = np.moveaxis(sol.y, -2, 0) if total else z0[None]
    fail = np.where(sol.status == OK, -1,
                    np.ceil((sol.t_final - t0) / (h * every) - 1e-9).astype(int) + 1)
    fail = np.minimum(fail, Z.shape[0] - 1)
    status, msgs = _finish(Z, n, fail, blowup)
    return Z[..., :n], (Z[..., n:] if nq else None), status, fail, "numpy", msgs


def _scipy(system, y0, q0, p, tau, method, rtol, atol, blowup, progress):
    from sleigh.integrate import flow

    Y, Q, st = flow.trajectory(system, y0, tau[0], tau[1:], q0=q0, p=p, rtol=rtol, atol=atol,
                               method=method, progress=progress)
    m = y0.shape[0]
    fail = np.full(m, -1)
    big = ~(np.abs(Y) <= blowup).all(axis=-1)
    for i in range(m):
        bad = np.flatnonzero(big[:, i])
        if bad.size:
            fail[i] = bad[0]
    status = np.where(fail >= 0, BLOWUP, OK)
    status[st.failed] = FAILED
    msgs = {int(i): st.messages.get(int(i), "integration failed") for i in np.flatnonzero(st.failed)}
    for i in np.flatnonzero((fail >= 0) & ~st.failed):
        Y[fail[i]:, i] = np.nan
        if Q is not None:
            Q[fail[i]:, i] = np.nan
        msgs[int(i)] = f"blow-up or failure by sample {int(fail[i])}"
    return Y, Q, status, fail, f"scipy/{method}", msgs


def _cvodes(system, y0, q0, p, tau, rtol, atol, blowup):
    from sleigh.integrate.adaptive import solve_casadi

    sub = system.with_parameters(**{name: p[:, j] for j, name in enumerate(system.parameters)})
    sol = solve_casadi(sub, y0, tau, rtol=rtol, atol=atol, blowup=blowup,
                       configuration=q0 is not None, q0=q0)
    Y = np.moveaxis(sol.y, -2, 0)
    Q = None if q0 is None else np.moveaxis(sol.q, -2, 0)
    fail = np.full(y0.shape[0], -1)
    for i in np.flatnonzero(sol.status != OK):
        bad = np.flatnonzero(~np.all(np.isfinite(Y[:, i]), axis=-1))
        fail[i] = bad[0] if bad.size else Y.shape[0] - 1
    msgs = {int(i): str(sol.message[i]) for i in np.flatnonzero(sol.status != OK)}
    return Y, Q, np.asarray(sol.status), fail, "cvodes", msgs
