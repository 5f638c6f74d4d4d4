"""Manoeuvres between gaits: piecewise gaits, one parameter set per excitation period, that
bring the sleigh from a given state to a target pose ``(x, y, phi)`` in ``K`` periods with
the least actuator effort, by IPOPT (``casadi.Opti``) on the generated CasADi model
(docs/optimize.md).

Period ``k`` runs the law with the parameters ``w_k`` from its own phase 0, in the local
time ``s T(w_k)``, ``s`` in [0, 1], so that a varied frequency changes the period's length
and not the phase. The reduced state (the momenta P, M) and the configuration are
continuous across a switch; so are the positions and angles of the moving parts (the
generated ``actuators`` at t = 0 must not jump: a parameter that moves them is held
continuous by a constraint). Their relative velocities may jump at a switch, an impulse of
the drive that the knife edge's reaction absorbs without changing P or M; the result
reports the largest jump.

The effort is ``integral of sum (m |rho''|^2 + J angle''^2) dt`` over the K periods
(:mod:`sleigh.optimize.actuators`), carried through the RK8 step as an extra state. The
final pose is a hard constraint, and so, optionally, are the final platform velocities:
``end={"omega": 0}`` ends on a straight line of a law whose unexcited motion keeps it,
``end={"curvature": 1/R}`` (``omega - v1/R = 0``) on a circle of radius R. The result is
re-simulated period by period by the adaptive integrator and the pose it reaches compared
with the target.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from sleigh.core.errors import ParameterError
from sleigh.core.system import load
from sleigh.optimize import actuators
from sleigh.optimize.gait import (
    STRICT_MARGIN,
    OptimizationFailed,
    _form_for,
    _words,
    check_request,
    multistart,
)

#: shooting intervals per period and RK8 steps per interval
INTERVALS = 8
STEPS = 4
#: samples of the effort rate per period (periodic trapezoidal rule)
EFFORT_SAMPLES = 64
END_KEYS = ("v1", "omega", "curvature")


@dataclass
class SteerResult:
    """The manoeuvre of :func:`optimize_steer`."""

    law: str
    form: str
    vary: dict                   # varied parameter -> (lo, hi)
    fixed: dict
    schedule: list               # per period: {parameter: value}
    effort: float                # IPOPT's model
    target: tuple                # (x, y, phi)
    reached: tuple               # the re-simulated (x, y, phi) after K periods
    miss: float                  # |reached - target| (position and angle, max)
    end: dict                    # the final velocity conditions asked for
    end_velocities: dict         # v1, omega at the end of the re-simulation
    start_velocities: dict       # v1, omega at the start
    status: str
    iterations: int
    seconds: float
    periods: int
    y0: np.ndarray
    resimulated_effort: float
    largest_jump: float          # the largest jump of a relative velocity at a switch
    efforts: list = field(default_factory=list)   # each start's optimum (None: failed)
    total_iterations: int = 0                     # over every start
    active: list = field(default_factory=list)
    history: dict = field(default_factory=dict)   # IPOPT's objective and infeasibility
    trajectory: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"law": self.law, "form": self.form, "vary": self.vary, "fixed": self.fixed,
                "schedule": self.schedule, "effort": self.effort, "target": self.target,
                "reached": self.reached, "miss": self.miss, "end": self.end,
                "end_velocities": self.end_velocities,
                "start_velocities": self.start_velocities, "status": self.status,
                "iterations": self.iterations, "seconds": self.seconds,
                "periods": self.periods, "y0": self.y0,
                "resimulated_effort": self.resimulated_effort,
                "largest_jump": self.largest_jump, "efforts": self.efforts,
                "total_iterations": self.total_iterations, "active": self.active,
                "history": self.history}


def _check_target(to):
    """(x, y, phi) with None for a component left free."""
    try:
        vals = tuple(None if v is None else float(v) for v in to)
    except (TypeError, ValueError):
        raise ParameterError(f"to: expected the pose (x, y, phi), got {to!r}") from None
    if len(vals) != 3 or not all(v is None or math.isfinite(v) for v in vals):
        raise ParameterError(f"to: expected three finite numbers x, y, phi (None: free), "
                             f"got {to!r}")
    if all(v is None for v in vals):
        raise ParameterError("to: expected at least one of x, y, phi")
    return vals


def _check_end(end):
    out = {}
    for k, v in (end or {}).items():
        if k not in END_KEYS:
            raise ParameterError(f"end {k}: expected one of {', '.join(END_KEYS)}")
        v = float(v)
        if not math.isfinite(v):
            raise ParameterError(f"end {k}: expected a finite number, got {v!r}")
        out[k] = v
    if "curvature" in out and ("v1" in out or "omega" in out):
        raise ParameterError("end: give curvature, or v1 and omega, not both")
    return out


def state_from_velocities(system, velocities: dict) -> np.ndarray:
    """The reduced state at t = 0 with the platform velocities ``{"v1": .., "omega": ..}``
    (missing ones 0): the generated velocities are affine in the state, so three
    evaluations give the map to invert."""
    for k in velocities:
        if k not in ("v1", "omega"):
            raise ParameterError(f"from {k}: expected v1 and omega (or the state)")
    n = system.dimension
    base = np.asarray(system.velocities(0.0, np.zeros(n)), dtype=float)
    A = np.stack([np.asarray(system.velocities(0.0, e), dtype=float) - base
                  for e in np.eye(n)], axis=-1)
    want = np.array([float(velocities.get("v1", 0.0)), float(velocities.get("omega", 0.0))])
    if n != 2:  # one momentum: v1 and omega are tied by the constraints; one is given
        given = [i for i, k in enumerate(("v1", "omega")) if k in velocities]
        if len(given) != 1:
            raise ParameterError(f"from: {system.law} has one momentum ({system.state[0]}); "
                                 "give one of v1 and omega, or the state")
        i = given[0]
        if A[i, 0] == 0:
            raise ParameterError(f"from {('v1', 'omega')[i]}: it does not depend on "
                                 f"{system.state[0]} at t = 0; give the state")
        return np.array([(want[i] - base[i]) / A[i, 0]])
    return np.linalg.solve(A, want - base)


class SteerProblem:
    """The NLP of :func:`optimize_steer`, built once."""

    def __init__(self, law, *, vary, to, periods, fixed=None, y0=None, start=None, end=None,
                 limits=None, form=None, path=None, intervals=INTERVALS, steps=STEPS,
                 allow_unphysical=False):
        import casadi as ca

        from sleigh.tangent.casadi_step import flow_step_function

        self.vary, self.fixed = check_request(vary, fixed, periods)
        self.K = int(periods)
        self.target = _check_target(to)
        self.end = _check_end(end)
        self.form = _form_for(law, list(self.vary) + list(self.fixed),
                              form or "dimensional", path)
        mid = {k: 0.5 * (lo + hi) for k, (lo, hi) in self.vary.items()}
        s = load(law, form=self.form, path=path, allow_unphysical=True, **self.fixed, **mid)
        self.system = s
        self.law = s.law
        mod = s.casadi
        if mod.PERIOD is None:
            raise ParameterError(f"{self.law} ({self.form}) has no excitation period: "
                                 "piecewise gaits need a periodic law")
        if len(s.configuration_names) != 3:
            raise ParameterError(f"{self.law} ({self.form}) has no configuration equations")
        self.effort_fn = actuators.effort_function(s)
        self.limits = actuators.check_limits(s, limits)
        self.n = n = s.dimension
        if y0 is not None and start is not None:
            raise ParameterError("give the start as a state y0 or as velocities, not both")
        if start is not None:
            y0 = state_from_velocities(s, start)
        y0 = np.zeros(n) if y0 is None else np.asarray(y0, dtype=float).reshape(-1)
        if y0.shape != (n,) or not np.all(np.isfinite(y0)):
            raise ParameterError(f"y0: expected {n} finite numbers ({', '.join(s.state)})")
        self.y0 = y0
        self.intervals, self.steps = int(intervals), int(steps)
        self.step = flow_step_function(s, configuration=True)
        probe = ca.SX.sym("y", n)
        if ca.depends_on(self.effort_fn(ca.SX.sym("t"), probe, ca.SX.sym("p", len(s.parameters))),
                         probe):
            raise ParameterError(f"{self.law}: the actuator effort depends on the state")
        self.limit_fn, lim_lo, lim_hi = actuators.limit_function(s, self.limits)
        names = s.parameters
        vi = {k: i for i, k in enumerate(self.vary)}

        opti = ca.Opti()
        self.opti = opti
        self.W = opti.variable(len(self.vary), self.K)
        N = self.K * self.intervals
        self.Y = opti.variable(n, N + 1)
        self.Q = opti.variable(3, N + 1)            # phi, x, y
        self.efforts = []
        self.ps, self.Ts = [], []
        place = actuators.placement(s)
        rows = []
        for k in range(self.K):
            p = ca.vertcat(*[self.W[vi[nm], k] if nm in vi else self.fixed[nm] for nm in names])
            T = mod.period()(p)             # the generated period, of the parameters
            self.ps.append(p)
            self.Ts.append(T)
            h = T / (self.intervals * self.steps)
            # the effort of the period: a function of its parameters alone (the drive's
            # kinematics), by the periodic trapezoidal rule (spectrally accurate)
            nodes = [T * i / EFFORT_SAMPLES for i in range(EFFORT_SAMPLES)]
            rate = ca.vertcat(*[self.effort_fn(tt, ca.DM.zeros(n), p) for tt in nodes])
            self.efforts.append(T * ca.sum1(rate) / EFFORT_SAMPLES)
            for j in range(self.intervals):
                col = k * self.intervals + j
                yk, qk = self.Y[:, col], self.Q[:, col]
                for i in range(self.steps):
                    tt = (j * self.steps + i) * h
                    yk, qk = self.step(tt, h, yk, qk, p)
                    if self.limits:
                        rows.append(self.limit_fn(tt + h, yk, p))
                opti.subject_to(self.Y[:, col + 1] == yk)
                opti.subject_to(self.Q[:, col + 1] == qk)
            if not allow_unphysical:
                region = mod.region()(p)
                for i, (_text, strict, _origin) in enumerate(mod.REGION):
                    e = region[i]
                    if ca.depends_on(e, self.W):
                        opti.subject_to(e >= (STRICT_MARGIN if strict else 0.0))
            if k:                               # the parts do not jump at a switch
                gap = place(p) - place(self.ps[k - 1])
                if gap.numel() and ca.depends_on(gap, self.W):
                    opti.subject_to(gap == 0)
        for i, (lo, hi) in enumerate(self.vary.values()):
            opti.subject_to(opti.bounded(lo, self.W[i, :], hi))
        if rows:
            V = ca.horzcat(*rows)
            for i in range(V.shape[0]):
                if np.isfinite(lim_lo[i]):
                    opti.subject_to(opti.bounded(lim_lo[i], V[i, :], lim_hi[i]))
                else:
                    opti.subject_to(V[i, :] <= lim_hi[i])
        opti.subject_to(self.Y[:, 0] == y0)
        opti.subject_to(self.Q[:, 0] == 0)
        pose = (self.Q[1, N], self.Q[2, N], self.Q[0, N])         # x, y, phi
        terminal = [e - v for e, v in zip(pose, self.target, strict=True) if v is not None]
        vel = mod.velocities()(self.Ts[-1], self.Y[:, N], self.ps[-1])
        for key, val in self.end.items():
            if key == "curvature":
                terminal.append(vel[1] - val * vel[0])
            else:
                terminal.append(vel[("v1", "omega").index(key)] - val)
        self.G_end = ca.vertcat(*terminal)
        opti.subject_to(self.G_end == 0)
        self.J = sum(self.efforts)
        opti.minimize(self.J)

    def start(self, w0=None):
        """The initial guess: every period at ``w0`` (default the middle of the bounds) and
        the orbit of that gait from ``y0`` by the same RK8 step."""
        w0 = np.array([0.5 * (lo + hi) for lo, hi in self.vary.values()]) if w0 is None \
            else np.asarray(w0, dtype=float)
        s = self.system
        names = s.parameters
        p = np.array([w0[list(self.vary).index(nm)] if nm in self.vary else self.fixed[nm]
                      for nm in names])
        T = float(s.with_parameters(**dict(zip(self.vary, w0, strict=True))).period)
        h = T / (self.intervals * self.steps)
        y, q = self.y0.copy(), np.zeros(3)
        ys, qs = [y.copy()], [q.copy()]
        for _k in range(self.K):
            for j in range(self.intervals):
                for i in range(self.steps):
                    y, q = (np.asarray(v).ravel()
                            for v in self.step((j * self.steps + i) * h, h, y, q, p))
                ys.append(y.copy())
                qs.append(q.copy())
        ys, qs = np.array(ys), np.array(qs)
        if not (np.all(np.isfinite(ys)) and np.all(np.isfinite(qs))):
            ys, qs = np.zeros_like(ys), np.zeros_like(qs)
        self.opti.set_initial(self.W, np.tile(w0[:, None], (1, self.K)))
        self.opti.set_initial(self.Y, ys.T)
        self.opti.set_initial(self.Q, qs.T)

    def nlp_functions(self):
        """``(f, g, x)`` as CasADi functions of IPOPT's decision vector (the derivative
        tests)."""
        import casadi as ca

        x = self.opti.x
        return ca.Function("f", [x], [self.opti.f]), ca.Function("g", [x], [self.opti.g]), x

    def solve(self, *, max_iter=500, tol=1e-8):
        """IPOPT on the manoeuvre: ``(sol, stats, seconds, history)``, the history being
        IPOPT's objective and constraint violation per iteration."""
        opti = self.opti
        opti.solver("ipopt", {"print_time": False, "ipopt.sb": "yes"},
                    {"print_level": 0, "max_iter": int(max_iter), "tol": tol,
                     "constr_viol_tol": 1e-9, "mu_strategy": "adaptive"})
        t0 = time.perf_counter()
        try:
            sol = opti.solve()
            stats = sol.stats()
            ok = bool(stats.get("success", False))
        except RuntimeError:
            stats, ok = opti.stats(), False
        if not ok:
            raise OptimizationFailed(
                f"manoeuvre of {self.law} failed: IPOPT {_words(stats.get('return_status'))} "
                f"after {stats.get('iter_count', '?')} iterations; no schedule reported (try "
                "more periods, wider bounds or a nearer target)")
        seconds = time.perf_counter() - t0
        it = stats.get("iterations", {})
        history = {"objective": [float(v) for v in it.get("obj", [])],
                   "infeasibility": [float(v) for v in it.get("inf_pr", [])]}
        return sol, stats, seconds, history


def resimulate(law, schedule, fixed, y0, *, form, path=None, samples=256, rtol=1e-11,
               atol=1e-12):
    """The piecewise gait run by the adaptive integrator, period by period, each from its
    own phase 0: ``(t, y, q, effort, jump, system)``: the effort by the trapezoidal rule on
    ``samples`` points a period, the largest jump of a relative velocity at a switch, and
    the system of the last period."""
    from sleigh.integrate.adaptive import solve

    y, q = np.asarray(y0, dtype=float), np.zeros(3)
    ts, ys, qs = [], [], []
    t0, effort, jump, last = 0.0, 0.0, 0.0, None
    for k, w in enumerate(schedule):
        s = load(law, form=form, path=path, allow_unphysical=True, **fixed, **w)
        T = float(s.period)
        grid = np.linspace(0.0, T, samples + 1)
        sol = solve(s, y, (0.0, T), rtol=rtol, atol=atol, t_eval=grid, configuration=True,
                    q0=q)
        act = np.asarray(s.functions.actuators(sol.t, sol.y, s.p))
        col = actuators.columns(s)
        rate = np.asarray(actuators.effort_function(s).map(sol.t.size)(
            sol.t[None, :], sol.y.T, np.tile(s.p[:, None], sol.t.size))).ravel()
        effort += float(np.trapezoid(rate, sol.t))
        vel_cols = [i for n, i in col.items() if n.split(".")[1] in ("drho1", "drho2", "rate")]
        if last is not None and vel_cols:
            jump = max(jump, float(np.max(np.abs(act[0, vel_cols] - last))))
        last = act[-1, vel_cols] if vel_cols else None
        ts.append(t0 + sol.t if k == 0 else (t0 + sol.t)[1:])
        ys.append(sol.y if k == 0 else sol.y[1:])
        qs.append(sol.q if k == 0 else sol.q[1:])
        y, q, t0 = sol.y[-1], sol.q[-1], t0 + T
    return (np.concatenate(ts), np.concatenate(ys), np.concatenate(qs), effort, jump, s)


def optimize_steer(law, *, vary, to, periods, fixed=None, y0=None, start=None, end=None,
                   limits=None, form=None, path=None, intervals=INTERVALS, steps=STEPS,
                   max_iter=500, starts=1, seed=0, allow_unphysical=False) -> SteerResult:
    """The least-effort piecewise gait, one set of the ``vary`` parameters per period, from
    ``y0`` (a reduced state; or ``start={"v1": .., "omega": ..}``; default rest) with the
    pose (phi, x, y) = 0 to the pose ``to = (x, y, phi)`` after ``periods`` periods, with
    the final platform velocities ``end`` (``{"omega": 0}``, ``{"curvature": 1/R}``) if given
    and the actuator ``limits`` of :mod:`sleigh.optimize.actuators`. The NLP is not convex:
    ``starts`` > 1 solves it again from gaits drawn uniformly in the bounds (``seed``) and
    keeps the least effort. Raises :class:`OptimizationFailed` when IPOPT accepts no point
    from any start. See the module's docstring."""
    prob = SteerProblem(law, vary=vary, to=to, periods=periods, fixed=fixed, y0=y0,
                        start=start, end=end, limits=limits, form=form, path=path,
                        intervals=intervals, steps=steps, allow_unphysical=allow_unphysical)
    if int(starts) != starts or starts < 1:
        raise ParameterError(f"starts: expected a whole number >= 1, got {starts!r}")
    rng = np.random.default_rng(seed)
    guesses = [None] + [np.array([rng.uniform(lo, hi) for lo, hi in prob.vary.values()])
                        for _ in range(int(starts) - 1)]
    def keep(sol, stats, history):
        W = np.array(sol.value(prob.W)).reshape(len(prob.vary), prob.K)
        return W, _words(stats.get("return_status")), int(stats.get("iter_count", 0)), history

    best, efforts, iterations, seconds = multistart(prob, guesses, max_iter=max_iter,
                                                    keep=keep, better=lambda a, b: a < b,
                                                    what=f"manoeuvre of {prob.law}")
    J, (W, status, best_iterations, history) = best
    schedule = [{k: float(W[i, c]) for i, k in enumerate(prob.vary)} for c in range(prob.K)]
    t, y, q, effort, jump, s_end = resimulate(law, schedule, prob.fixed, prob.y0,
                                              form=prob.form, path=path)
    reached = (float(q[-1, 1]), float(q[-1, 2]), float(q[-1, 0]))
    miss = float(max(abs(a - b) for a, b in zip(reached, prob.target, strict=True)
                     if b is not None))
    v_end = np.asarray(s_end.velocities(0.0, y[-1]), dtype=float)
    v_start = np.asarray(prob.system.with_parameters(**schedule[0]).velocities(0.0, prob.y0))
    active = []
    for i, (k, (lo, hi)) in enumerate(prob.vary.items()):
        tol = 1e-7 * (1 + abs(hi - lo))
        for c in range(prob.K):
            if abs(W[i, c] - lo) < tol:
                active.append(f"{k} = {lo:g} in period {c + 1}")
            elif abs(W[i, c] - hi) < tol:
                active.append(f"{k} = {hi:g} in period {c + 1}")
    if prob.limits:
        top = {}
        start_t = 0.0
        for w in schedule:       # the limits period by period, each in its own local time
            s = load(law, form=prob.form, path=path, allow_unphysical=True, **prob.fixed, **w)
            T = float(s.period)
            sel = (t >= start_t - 1e-12) & (t <= start_t + T + 1e-12)
            for key, v in actuators.largest(s, prob.limits, t[sel] - start_t, y[sel]).items():
                top[key] = max(top.get(key, 0.0), v)
            start_t += T
        for key, v in top.items():
            if v > prob.limits[key] * (1 - 1e-4):   # held at the RK steps
                active.append(f"max |{key}| = {prob.limits[key]:g} (limit)")
    return SteerResult(
        law=prob.law, form=prob.form, vary=prob.vary, fixed=prob.fixed, schedule=schedule,
        effort=J, target=prob.target, reached=reached, miss=miss,
        end=prob.end, end_velocities={"v1": float(v_end[0]), "omega": float(v_end[-1])},
        start_velocities={"v1": float(v_start[0]), "omega": float(v_start[-1])},
        status=status, iterations=best_iterations, seconds=seconds, periods=prob.K,
        y0=prob.y0, resimulated_effort=effort, efforts=efforts, total_iterations=iterations,
        largest_jump=jump, active=active, history=history,
        trajectory={"t": t, "y": y, "q": q})


__all__ = ["SteerProblem", "SteerResult", "optimize_steer", "resimulate",
           "state_from_velocities"]
