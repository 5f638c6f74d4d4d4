"""Fixed-step, high-order integration of many trajectories and parameter sets at once.

The default method is the 12-stage, 8th-order explicit Runge–Kutta method of Dormand and
Prince (the propagating formula of DOP853; coefficients from scipy's
``scipy.integrate._ivp.dop853_coefficients``), advanced with numpy over the whole batch::

    s = sleigh.load("transverse", alpha=0.5, delta=0.3, mu=np.linspace(0.2, 0.6, 5)[:, None],
                    J=0.25)
    y0 = np.random.default_rng(0).normal(size=(5, 100, 2))      # 5 parameter sets x 100
    sol = solve_ensemble(s, y0, (0, 50 * 2 * np.pi), steps_per_period=64, save_every=64)
    sol.y.shape, sol.status.shape                                 # (5, 100, 51, 2), (5, 100)

Each trajectory has a status (``OK``, ``BLOWUP``, ``NAN`` as in :mod:`sleigh.integrate`); a
trajectory that fails is frozen at its last good state, reported with the time it failed,
and its later samples are NaN, so one bad trajectory never spoils the others.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sleigh.core.errors import SleighError
from sleigh.core.limits import check_memory
from sleigh.integrate.base import BLOWUP, DEFAULT_BLOWUP, NAN, OK, Solution, batch_of, module_of, period_of


@dataclass(frozen=True)
class Tableau:
    """An explicit Runge–Kutta method: ``A`` (strictly lower triangular), ``b``, ``c``."""

    name: str
    A: np.ndarray
    b: np.ndarray
    c: np.ndarray
    order: int

    @property
    def stages(self) -> int:
        return len(self.b)


def _dop853() -> Tableau:
    from scipy.integrate._ivp import dop853_coefficients as d

    s = d.N_STAGES
    return Tableau("DOP853 (Dormand-Prince 8)", np.array(d.A[:s, :s]), np.array(d.B),
                   np.array(d.C[:s]), 8)


RK8 = _dop853()
RK4 = Tableau("classical RK4", np.array([[0, 0, 0, 0], [0.5, 0, 0, 0], [0, 0.5, 0, 0],
                                         [0, 0, 1, 0]], dtype=float),
              np.array([1, 2, 2, 1]) / 6, np.array([0, 0.5, 0.5, 1.0]), 4)
METHODS = {"rk8": RK8, "rk4": RK4}


def rk_step(fun, t, y, h, tableau: Tableau = RK8):
    """One explicit Runge–Kutta step of ``dy/dt = fun(t, y)`` for a whole batch.

    ``y``: shape ``(..., d)``; ``t`` and ``h``: scalars or arrays broadcasting with
    ``y[..., 0]``; ``fun`` must broadcast the same way.
    """
    A, b, c = tableau.A, tableau.b, tableau.c
    t = np.asarray(t, dtype=float)
    h = np.asarray(h, dtype=float)
    hh = h[..., None]
    ks = []
    for i in range(tableau.stages):
        yi = y
        for j in range(i):
            if A[i, j] != 0.0:
                yi = yi + (hh * A[i, j]) * ks[j]
        ks.append(np.asarray(fun(t + c[i] * h, yi)))
    incr = sum(b[i] * ks[i] for i in range(tableau.stages) if b[i] != 0.0)
    return y + hh * incr


def integrate(fun, y0, t_span, steps: int, *, tableau: Tableau | str = RK8,
              save_every: int | None = None, blowup: float = DEFAULT_BLOWUP,
              monitor: int | None = None, callback=None) -> Solution:
    """Integrate ``dy/dt = fun(t, y)`` with ``steps`` equal steps from ``t_span[0]`` to
    ``t_span[1]`` for a batch ``y0`` of shape ``(..., d)``.

    ``t_span`` entries may be arrays broadcasting with the batch (different step sizes per
    trajectory, e.g. periods that depend on batched parameters); ``fun`` then gets times of
    the batch shape (else a scalar time), the output grid ``t`` is the grid of the first
    trajectory and ``extra["t"]`` holds all of them.
    ``save_every``: store the state every that many steps (default: only the two ends).
    ``monitor``: how many leading components the blow-up test looks at (default all; NaN is
    detected in every component). ``callback(k, t, y)`` is called after each step.
    """
    if isinstance(tableau, str):
        tableau = METHODS[tableau]
    steps = int(steps)
    if steps < 1:
        raise SleighError("steps: expected a positive number of steps")
    y = np.array(y0, dtype=float)
    batch = y.shape[:-1]
    t0 = np.broadcast_to(np.asarray(t_span[0], dtype=float), batch)
    t1 = np.broadcast_to(np.asarray(t_span[1], dtype=float), batch)
    h = (t1 - t0) / steps
    t0s, hs = t0, h
    if t0.size and np.all(t0 == t0.flat[0]) and np.all(h == h.flat[0]):
        t0s, hs = float(t0.flat[0]), float(h.flat[0])  # one time for the whole batch
    every = steps if save_every is None else int(save_every)
    if every < 1:
        raise SleighError("save_every: expected a positive number of steps")
    saves = steps // every + 2
    # per saved step: its index in a list, its time, the snapshot (an array of the batch)
    # and its copy in the stacked output
    check_memory(saves * (36.0 + 112 + 8 * max(t0.size, 1) + 16.0 * y.size),
                 f"ensemble: {steps} steps saved every {every} ({saves - 1} samples) of "
                 f"{max(int(np.prod(batch, dtype=int)), 1)} trajector"
                 f"{'y' if int(np.prod(batch, dtype=int)) <= 1 else 'ies'}",
                 "the periods or the samples (save_every larger)")
    marks = list(range(0, steps + 1, every))
    if marks[-1] != steps:
        marks.append(steps)
    saved = [y.copy()]
    status = np.where(np.all(np.isfinite(y), axis=-1), OK, NAN)
    t_fail = np.where(status == OK, np.nan, t0)
    alive = status == OK
    for k in range(1, steps + 1):
        tk = t0s + (k - 1) * hs
        with np.errstate(all="ignore"):
            y_new = rk_step(fun, tk, y, hs, tableau)
            nan = ~np.all(np.isfinite(y_new), axis=-1)
            big = np.any(np.abs(y_new[..., :monitor]) > blowup, axis=-1) & ~nan
        newly = alive & (nan | big)
        if np.any(newly):
            status = np.where(newly, np.where(nan, NAN, BLOWUP), status)
            t_fail = np.where(newly, tk, t_fail)
            alive = alive & ~newly
        y = np.where(alive[..., None], y_new, y)
        if k in marks[1:]:
            snap = y.copy()
            snap[~alive] = np.nan
            saved.append(snap)
        if callback is not None:
            callback(k, tk + hs, y)
    t_grid = t0[..., None] + np.asarray(marks, dtype=float) * h[..., None]
    first = t_grid.reshape(-1, len(marks))[0] if t_grid.size else np.asarray(marks, float)
    out = np.stack(saved, axis=-2)
    t_final = np.where(alive, t1, t_fail)
    messages = np.empty(batch, dtype=object)
    for idx in np.ndindex(batch):
        s = status[idx]
        messages[idx] = ("ok" if s == OK else
                         f"blow-up: |y| > {blowup:g} in the step from t = {t_fail[idx]:.6g}"
                         if s == BLOWUP else
                         f"NaN or infinity in the step from t = {t_fail[idx]:.6g}")
    return Solution(t=first, y=out, status=status, message=messages, t_final=t_final,
                    method=f"ensemble/{tableau.name}", extra={"t": t_grid, "h": h})


def solve_ensemble(system, y0, t_span, *, steps: int | None = None,
                   steps_per_period: int | None = None, method: str = "rk8",
                   save_every: int | None = None, blowup: float = DEFAULT_BLOWUP,
                   period=None, configuration: bool = False, q0=None,
                   callback=None) -> Solution:
    """Integrate a batch of trajectories of ``system`` with a fixed-step RK method.

    ``y0`` of shape ``(..., n)`` broadcasts with the parameters' batch shape. Give either
    ``steps`` (in all) or ``steps_per_period`` (the step is ``period / steps_per_period``;
    the interval is rounded to a whole number of steps). ``configuration=True`` integrates
    ``(phi, X, Y)`` alongside from ``q0`` (default zeros) into ``Solution.q``.
    """
    from sleigh.integrate.adaptive import _configuration_start

    mod = module_of(system)
    n = system.dimension
    y0b, p, shape = batch_of(system, y0)
    if (steps is None) == (steps_per_period is None):
        raise SleighError("give exactly one of steps= and steps_per_period=")
    if method not in METHODS:
        raise SleighError(f"method: expected one of {', '.join(METHODS)}, got {method!r}")
    t0, t1 = float(t_span[0]), float(t_span[1])
    if steps is None:
        per = np.asarray(period_of(system, period, batch=True, map_based=False), dtype=float)
        n_per = (t1 - t0) / per
        steps_f = np.max(n_per) * steps_per_period
        steps = max(1, int(round(float(steps_f))))
    if configuration:
        z0 = np.concatenate([y0b, _configuration_start(system, shape, q0)], axis=-1)

        def fun(t, z):
            y = z[..., :n]
            return np.concatenate([mod.rhs(t, y, p), mod.configuration(t, y, z[..., n:], p)],
                                  axis=-1)
    else:
        z0 = y0b

        def fun(t, y):
            return mod.rhs(t, y, p)

    sol = integrate(fun, z0, (t0, t1), steps, tableau=METHODS[method], save_every=save_every,
                    blowup=blowup, monitor=n, callback=callback)
    if configuration:
        sol.q = sol.y[..., n:]
        sol.y = sol.y[..., :n]
    return sol
