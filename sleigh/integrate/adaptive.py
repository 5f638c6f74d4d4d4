"""Integrators on the generated code: scipy ``solve_ivp`` and CasADi's CVODES.

Both take a :class:`sleigh.System` (one law, one form, parameters bound, possibly batched)
and return a :class:`Solution` whose arrays put time before the state axis::

    s = sleigh.load("transverse", alpha=0.5, delta=0.3, mu=0.64, J=0.25)
    sol = solve(s, [0.0, 0.3], (0.0, 20 * s.period), t_eval=np.linspace(0, 20 * s.period, 201))
    sol.y.shape          # (201, 2); for y0 of shape (..., n): (..., 201, n)
    sol.status           # OK, BLOWUP, NAN or FAILED for each trajectory (never silent)

The extended autonomous form, time as a state, ``x = (y, t)`` with ``dx/ds = (f(t, y), 1)``,
is given by :func:`extended_rhs`, :func:`extended_jacobian` and :func:`extended_casadi`; CVODES
integrates that form, and the Lyapunov spectra use its variational equations.

Blow-up (a state component above ``blowup`` in absolute value) and NaN are detected for
each trajectory and reported in ``status`` and ``message``; later samples are NaN.
"""

from __future__ import annotations

import numpy as np

from sleigh.core.errors import SleighError
from sleigh.core.limits import check_memory
from sleigh.integrate.base import (
    ATOL,
    BLOWUP,
    DEFAULT_BLOWUP,
    FAILED,
    IMPLICIT,
    METHOD,
    NAN,
    OK,
    RTOL,
    Solution,
    _message,
    batch_of,
    check_finite,
    module_of,
)


def solve_raw(fun, t_span, y0, *, method: str = METHOD, rtol: float = RTOL, atol: float = ATOL,
              **options):
    """scipy's ``solve_ivp`` on a right-hand side ``fun(t, y)`` of the caller's own (a form
    of the equations that the generated code does not hold, e.g. the complex contact-point
    form or a whole cloud of points as one state); ``options`` go to ``solve_ivp``
    (``t_eval``, ``dense_output``, ``events``). Returns scipy's result unchanged."""
    from scipy.integrate import solve_ivp

    return solve_ivp(fun, t_span, y0, method=method, rtol=rtol, atol=atol, **options)


# ------------------------------------------------------------------ extended form
def extended_rhs(system):
    """``F(s, x)`` of the extended autonomous form, ``x = (y, t)``, ``dx/ds = (f(t, y), 1)``.

    Broadcasts over leading axes of ``x`` (shape ``(..., n + 1)``) and of the parameters.
    """
    mod = module_of(system)
    p = system.p

    def F(s, x):
        x = np.asarray(x, dtype=float)
        f = mod.rhs(x[..., -1], x[..., :-1], p)
        return np.concatenate([f, np.ones(f.shape[:-1] + (1,))], axis=-1)

    return F


def time_derivative(system, t, y, *, p=None, rel_step=None):
    """``df/dt`` by a central difference of the generated right-hand side.

    There is no generated time derivative. The step is ``h = eps**(1/3) * max(1, |t|)``,
    which balances truncation (``h**2 f'''/6``) and rounding (``eps |f| / h``): the error
    is about ``eps**(2/3) ~ 4e-11`` relative to the size of ``f`` and its derivatives.
    """
    mod = module_of(system)
    p = system.p if p is None else p
    t = np.asarray(t, dtype=float)
    rel = np.finfo(float).eps ** (1 / 3) if rel_step is None else rel_step
    h = rel * np.maximum(1.0, np.abs(t))
    # make t +- h exact in floating point so that the divisor is the true spacing
    tp, tm = t + h, t - h
    return ((mod.rhs(tp, y, p) - mod.rhs(tm, y, p)) / (tp - tm)[..., None])


def extended_jacobian(system):
    """``DF(s, x)`` of the extended form, shape ``(..., n + 1, n + 1)``.

    ``[[df/dy, df/dt], [0, 0]]``: the state block is the generated Jacobian, the time
    column a central difference (:func:`time_derivative`); the last row is zero because
    ``dt/ds = 1``.
    """
    mod = module_of(system)
    p = system.p

    def DF(s, x):
        x = np.asarray(x, dtype=float)
        t, y = x[..., -1], x[..., :-1]
        Jy = mod.jacobian(t, y, p)
        ft = time_derivative(system, t, y)
        top = np.concatenate([Jy, ft[..., None]], axis=-1)
        bottom = np.zeros(top.shape[:-2] + (1, top.shape[-1]))
        return np.concatenate([top, bottom], axis=-2)

    return DF


def extended_casadi(system, *, configuration: bool = False):
    """The extended form as a CasADi SX function ``ode(x, p) -> dx/ds`` with ``x = (y, t)``
    (``x = (y, q, t)`` with the configuration ``q = (phi, X, Y)`` when asked).

    Built from the generated CasADi functions; CasADi differentiates it exactly (including
    ``df/dt``), so integrators that need Jacobians get them by AD.
    """
    import casadi

    n, npar = system.dimension, len(system.parameters)
    nq = len(system.configuration_names) if configuration else 0
    x = casadi.SX.sym("x", n + nq + 1)
    p = casadi.SX.sym("p", npar)
    t, y = x[n + nq], x[:n]
    parts = [system.casadi.rhs()(t, y, p)]
    if configuration:
        parts.append(system.casadi.configuration()(t, y, x[n:n + nq], p))
    return casadi.Function("ode_ext", [x, p], [casadi.vertcat(*parts, 1)], ["x", "p"], ["ode"])


# ------------------------------------------------------------------ scipy
def _configuration_start(system, shape, q0):
    ncfg = len(system.configuration_names)
    if not ncfg:
        raise SleighError(f"{system.law} ({system.form}) has no configuration equations")
    q0 = np.zeros(ncfg) if q0 is None else np.asarray(q0, dtype=float)
    if q0.shape[-1:] != (ncfg,):
        raise SleighError(f"q0: expected {ncfg} values ({', '.join(system.configuration_names)})")
    return np.broadcast_to(q0, shape + (ncfg,))


def solve(system, y0, t_span, *, method: str = METHOD, rtol: float = RTOL,
          atol: float = ATOL, t_eval=None, dense: bool = False,
          blowup: float = DEFAULT_BLOWUP, max_step: float = np.inf,
          configuration: bool = False, q0=None, progress=None) -> Solution:
    """Integrate with scipy's ``solve_ivp`` on the generated right-hand side.

    ``y0`` has shape ``(n,)`` or ``(..., n)``; batched parameters broadcast with it, and each
    trajectory is integrated on its own. Implicit methods (Radau, BDF, LSODA) get the
    generated Jacobian (with ``configuration=True`` scipy differences the augmented system).
    ``t_eval``: output times (default: the solver's steps for one trajectory, the two ends
    of ``t_span`` for a batch). A terminal event stops a trajectory whose state leaves
    ``|y_i| <= blowup``; a NaN or infinity from the right-hand side stops it too.
    ``configuration=True`` integrates ``(phi, x, y)`` (or ``(phi, X, Y)``) alongside from
    ``q0`` (default zeros) into ``Solution.q``; the blow-up test looks at the reduced state
    only. ``progress(t)`` is called with the time reached, now and then.
    """
    from scipy.integrate import solve_ivp

    mod = module_of(system)
    n = system.dimension
    y0b, pb, shape = batch_of(system, y0)
    q0b = _configuration_start(system, shape, q0) if configuration else None
    t0, t1 = float(t_span[0]), float(t_span[1])
    single = shape == ()
    if t_eval is None and not single:
        t_eval = np.array([t0, t1])
    grid = None if t_eval is None else np.asarray(t_eval, dtype=float)
    use_jac = method in IMPLICIT and not configuration
    width = n + (q0b.shape[-1] if configuration else 0)
    if grid is not None:  # solve_ivp's output, its full copy per trajectory, and the stack
        B = int(np.prod(shape, dtype=int))
        check_memory(8.0 * grid.size * width * (2 * B + 1),
                     f"solve: {grid.size} output times of {B} trajector"
                     f"{'y' if B == 1 else 'ies'}", "the output times (t_eval)")

    ys, status, messages, tfin, nfev = [], [], [], [], []
    sol_dense = None
    t_out = grid if grid is not None else np.array([t0])
    for idx in np.ndindex(shape):
        p = pb[idx]

        def raw(t, z, p=p):
            if not configuration:
                return mod.rhs(t, z, p)
            return np.concatenate([mod.rhs(t, z[:n], p), mod.configuration(t, z[:n], z[n:], p)])

        def fun(t, z, raw=raw):
            with np.errstate(all="ignore"):
                f = raw(t, z)
            if not np.all(np.isfinite(f)):
                raise _NonFinite(t)
            if progress is not None:
                progress(t)
            return f

        def jac(t, z, p=p):
            with np.errstate(all="ignore"):
                return mod.jacobian(t, z, p)

        def escape(t, z):
            with np.errstate(invalid="ignore"):
                return blowup - np.max(np.abs(z[:n]))

        escape.terminal = True
        kw = {"jac": jac} if use_jac else {}
        start = y0b[idx] if not configuration else np.concatenate([y0b[idx], q0b[idx]])
        n_t = 1 if grid is None else grid.size
        if not np.all(np.isfinite(start)):
            ys.append(np.full((n_t, width), np.nan))
            status.append(NAN)
            messages.append("initial state is not finite")
            tfin.append(t0)
            nfev.append(0)
            continue
        note, t_bad = "", None
        try:
            with np.errstate(all="ignore"):
                r = solve_ivp(fun, (t0, t1), start, method=method, rtol=rtol, atol=atol,
                              t_eval=grid, dense_output=dense, events=escape,
                              max_step=max_step, **kw)
        except _NonFinite as exc:
            # stopped at the first non-finite right-hand side; integrate again up to there
            # (without raising) to keep the good part of the trajectory
            t_bad = float(exc.args[0])
            sub = None if grid is None else grid[grid < t_bad]
            r = _partial(solve_ivp, raw, t0, t_bad, start, method, rtol, atol, sub,
                         max_step, kw)
            r.status = -2
            note = f"non-finite right-hand side at t = {t_bad:.6g}"
        zt = r.y.T
        reached = float(r.t[-1]) if r.t.size else t0
        if r.status == 1:
            st, reached = BLOWUP, float(r.t_events[0][0])
        elif r.status == -2 or not np.all(np.isfinite(zt)):
            st = NAN
            reached = t_bad if t_bad is not None else reached
        elif r.status == -1:
            st, note = FAILED, str(r.message)
        else:
            st = OK
        if grid is not None:
            full = np.full((grid.size, width), np.nan)
            full[: zt.shape[0]] = zt
            if st != OK:
                full[grid > reached] = np.nan
            zt = full
        ys.append(zt)
        status.append(st)
        messages.append(_message(st, reached, blowup) + (f": {note}" if note else ""))
        tfin.append(reached)
        nfev.append(r.nfev)
        if single:
            sol_dense = r.sol
            t_out = r.t if grid is None else grid

    z = np.stack(ys).reshape(shape + ys[0].shape)
    return Solution(t=np.asarray(t_out), y=z[..., :n], status=np.array(status).reshape(shape),
                    message=np.array(messages, dtype=object).reshape(shape),
                    t_final=np.array(tfin).reshape(shape), method=f"solve_ivp/{method}",
                    nfev=np.array(nfev).reshape(shape), sol=sol_dense,
                    q=z[..., n:] if configuration else None)


class _NonFinite(Exception):
    """Raised inside solve_ivp's right-hand side to stop it at a NaN or infinity."""


def _partial(solve_ivp, fun, t0, t_bad, start, method, rtol, atol, grid, max_step, kw):
    """The trajectory from t0 to just before t_bad (where the right-hand side is not finite)."""
    from types import SimpleNamespace

    end = t0 + 0.999 * (t_bad - t0)
    if end <= t0 or (grid is not None and grid.size == 0):
        return SimpleNamespace(t=np.array([t0]), y=start[:, None], status=-1, message="",
                               nfev=0, sol=None, t_events=[np.array([])])
    try:
        with np.errstate(all="ignore"):
            r = solve_ivp(fun, (t0, end), start, method=method, rtol=rtol, atol=atol,
                          t_eval=None if grid is None else grid[grid <= end],
                          max_step=max_step, **kw)
    except Exception:  # noqa: BLE001 - best effort only, the failure is already reported
        return SimpleNamespace(t=np.array([t0]), y=start[:, None], status=-1, message="",
                               nfev=0, sol=None, t_events=[np.array([])])
    return r


# ------------------------------------------------------------------ CasADi / CVODES
_CVODES_CACHE: dict = {}


def _cvodes_options(rtol, atol, max_steps):
    return {"abstol": atol, "reltol": rtol, "max_num_steps": int(max_steps),
            "show_eval_warnings": False, "disable_internal_warnings": True,
            "error_on_fail": True}


def _cvodes(system, t0, t_out, rtol, atol, max_steps, configuration):
    import casadi

    key = (system.entry.folder, system.law, system.form, float(t0), tuple(t_out), rtol, atol,
           max_steps, configuration)
    if key not in _CVODES_CACHE:
        ode = extended_casadi(system, configuration=configuration)
        x = casadi.SX.sym("x", ode.size1_in(0))
        p = casadi.SX.sym("p", ode.size1_in(1))
        dae = {"x": x, "p": p, "ode": ode(x, p)}
        _CVODES_CACHE[key] = casadi.integrator("cvodes_ext", "cvodes", dae, float(t0),
                                               [float(v) for v in t_out],
                                               _cvodes_options(rtol, atol, max_steps))
        if len(_CVODES_CACHE) > 32:
            _CVODES_CACHE.pop(next(iter(_CVODES_CACHE)))
    return _CVODES_CACHE[key]


def solve_casadi(system, y0, t_grid, *, rtol: float = RTOL, atol: float = ATOL,
                 blowup: float = DEFAULT_BLOWUP, max_steps: int = 1_000_000,
                 configuration: bool = False, q0=None) -> Solution:
    """Integrate with CasADi's CVODES (variable-order BDF, Newton iterations on the exact
    Jacobian by CasADi's AD) on the generated CasADi right-hand side, in the extended
    autonomous form ``x = (y, t)`` (``(y, q, t)`` with ``configuration=True``).

    ``t_grid``: increasing output times, the first being the initial time. Returns a
    :class:`Solution` with ``y`` of shape ``batch + (len(t_grid), n)``. A trajectory whose
    reduced state exceeds ``blowup`` or turns NaN at an output time, or on which CVODES
    fails, is reported in ``status``/``message`` and its samples from there on are NaN.
    """
    grid = np.asarray(t_grid, dtype=float)
    if grid.ndim != 1 or grid.size < 2 or np.any(np.diff(grid) <= 0):
        raise SleighError("t_grid: expected at least two increasing times")
    mod = module_of(system)
    y0b, pb, shape = batch_of(system, y0)
    n = system.dimension
    q0b = _configuration_start(system, shape, q0) if configuration else None
    width = n + (q0b.shape[-1] if configuration else 0)
    B = int(np.prod(shape, dtype=int))  # the output, and CVODES's samples of one trajectory
    check_memory(8.0 * grid.size * (width * B + 3 * (width + 1)),
                 f"solve_casadi: {grid.size} output times of {B} trajector"
                 f"{'y' if B == 1 else 'ies'}", "the output times (t_grid)")
    F = _cvodes(system, grid[0], grid[1:], rtol, atol, max_steps, configuration)
    out = np.full(shape + (grid.size, width), np.nan)
    status = np.zeros(shape, dtype=int)
    messages = np.empty(shape, dtype=object)
    tfin = np.full(shape, grid[0])
    for idx in np.ndindex(shape):
        start = y0b[idx] if not configuration else np.concatenate([y0b[idx], q0b[idx]])
        x0 = np.concatenate([start, [grid[0]]])
        if not np.all(np.isfinite(x0)):
            status[idx], messages[idx] = NAN, "initial state is not finite"
            continue
        err, fail_at = "", grid.size
        try:
            xf = np.array(F(x0=x0, p=pb[idx])["xf"]).T  # (n_t - 1, width + 1)
            traj = np.vstack([x0[None, :], xf])[:, :width]
        except RuntimeError as exc:
            lines = str(exc).strip().splitlines()
            err = lines[-1] if lines else "CVODES failed"
            traj, fail_at = _cvodes_stepwise(system, x0, grid, pb[idx], rtol, atol, max_steps,
                                             configuration)
        st = check_finite(traj[:fail_at, :n], blowup)
        st = np.where(np.all(np.isfinite(traj[:fail_at]), axis=-1), st, NAN)
        bad = np.flatnonzero(st != OK)
        k = int(bad[0]) if bad.size else fail_at
        if k < grid.size:
            traj = traj.copy()
            traj[k:] = np.nan
            status[idx] = st[k] if bad.size else FAILED
            if status[idx] == FAILED and k > 0:
                with np.errstate(all="ignore"):
                    f = mod.rhs(grid[k - 1], traj[k - 1, :n], pb[idx])
                if not np.all(np.isfinite(f)):
                    status[idx] = NAN
            tfin[idx] = grid[max(k - 1, 0)]
            messages[idx] = _message(int(status[idx]), grid[max(k - 1, 0)], blowup)
            if err:
                messages[idx] += f" (CVODES: {err})"
        else:
            tfin[idx] = grid[-1]
            messages[idx] = "ok"
        out[idx] = traj
    return Solution(t=grid, y=out[..., :n], status=status, message=messages, t_final=tfin,
                    method="casadi/cvodes", q=out[..., n:] if configuration else None)


def _cvodes_stepwise(system, x0, grid, p, rtol, atol, max_steps, configuration):
    """After a CVODES failure: integrate sample interval by sample interval to find where
    it failed. Returns the samples and the index of the first one not reached."""
    width = x0.size - 1
    traj = np.full((grid.size, width), np.nan)
    traj[0] = x0[:width]
    x = x0
    for k in range(1, grid.size):
        F = _cvodes(system, grid[k - 1], [grid[k]], rtol, atol, max_steps, configuration)
        try:
            x = np.array(F(x0=x, p=p)["xf"]).ravel()
        except RuntimeError:
            return traj, k
        traj[k] = x[:width]
        if not np.all(np.isfinite(x)):
            return traj, k + 1
    return traj, grid.size
