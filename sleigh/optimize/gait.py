"""Optimal gaits: the excitation parameters that maximise the sleigh's forward motion, by
IPOPT (``casadi.Opti``) on the generated CasADi right-hand side (docs/optimize.md).

Two objectives:

* ``"mean-speed"`` (a law with resistance, the generated ``DISSIPATIVE``; or one whose
  orbit settles on a stable cycle, :func:`settle_on_cycle`): the periodic orbit of the
  period map (the limit cycle) is found by multiple shooting over one excitation period,
  with the periodicity constraint on the state, and the mean forward speed of the contact
  point over the cycle, ``<v1> = (1/T) integral of v1 dt``, is maximised;
* ``"displacement"`` (any periodic law): the distance ``|(x, y)(N T) - (x, y)(0)|`` that the
  contact point travels in ``N`` periods from a given state.

The shooting intervals are integrated by the RK8 step that
:func:`sleigh.tangent.casadi_step.flow_step_function` builds from the generated functions
(the configuration equations and the integral of v1 ride along), in the time ``t = s T(p)``
with ``T`` the generated period, so that the period may depend on a varied parameter.
Constraints: the bounds, the derived physical region (the generated ``REGION``) and optional
limits on the platform's velocities and on the actuators (:mod:`sleigh.optimize.actuators`,
at every RK step). IPOPT starts from the middle of the bounds and from random points
in them, and the best point is kept. That point is checked to second order (the reduced
Hessian of the Lagrangian, :meth:`GaitProblem.second_order`) and reported for what it is
(:func:`second_order_status`): optimal only where that was shown. It is re-simulated by the
adaptive integrator (:func:`sleigh.integrate.adaptive.solve`) and the objective recomputed
from that run.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from sleigh.core import registry
from sleigh.core.errors import ParameterError, SleighError
from sleigh.core.system import load
from sleigh.optimize import actuators

OBJECTIVES = ("mean-speed", "displacement")
#: shooting intervals per period and RK8 steps per interval (64 steps a period)
INTERVALS = 16
STEPS = 4
#: margin of a strict inequality of the physical region
STRICT_MARGIN = 1e-9


class OptimizationFailed(SleighError):
    """IPOPT did not reach an accepted point (the CLI exits with status 1)."""


@dataclass
class GaitResult:
    """The optimum of :func:`optimize_gait`."""

    law: str
    form: str
    objective: str
    optimum: dict                # varied parameter -> value
    fixed: dict                  # the other parameters
    value: float                 # the objective at the optimum (IPOPT's model)
    sensitivity: dict            # d(value)/d(parameter), the orbit following the parameter
    status: str                  # IPOPT's return status, in words
    iterations: int
    seconds: float
    resimulated: float           # the objective recomputed by the adaptive integrator
    periods: int
    y0: np.ndarray               # the start (mean-speed: the state on the cycle at t = 0)
    period: float
    active: list = field(default_factory=list)   # bounds and limits at the optimum
    history: list = field(default_factory=list)  # objective per IPOPT iteration
    trajectory: dict = field(default_factory=dict)  # the re-simulated run (t, y, q, v1)
    periodicity_defect: float | None = None
    optimality: str = ""         # what the point is, as shown (second_order_status)
    optimal: bool = False        # True only where optimality was shown
    second_order: dict = field(default_factory=dict)  # the reduced Hessian at the point
    multipliers: list | None = None  # mean-speed: |multipliers| of the cycle, descending
    values: list = field(default_factory=list)    # each start's objective (None: failed)
    starts: list = field(default_factory=list)    # each start's varied parameters
    total_iterations: int = 0                     # over every start

    def to_dict(self) -> dict:
        return {"law": self.law, "form": self.form, "objective": self.objective,
                "optimum": self.optimum, "fixed": self.fixed, "value": self.value,
                "sensitivity": self.sensitivity, "status": self.status,
                "optimality": self.optimality, "optimal": self.optimal,
                "second_order": self.second_order, "multipliers": self.multipliers,
                "iterations": self.iterations, "seconds": self.seconds,
                "resimulated": self.resimulated, "periods": self.periods,
                "y0": self.y0, "period": self.period, "active": self.active,
                "history": self.history, "periodicity_defect": self.periodicity_defect,
                "values": self.values, "starts": self.starts,
                "total_iterations": self.total_iterations}


# ------------------------------------------------------------------ the problem
def _form_for(law, names, form, path):
    entry = registry.entries(path).get(law)
    if entry is None:
        load(law, path=path)  # raises the registry's own error for an unknown law
    if form is not None:
        return form
    for f in ("dimensional", "dimensionless"):
        if f in entry.forms and set(names) <= set(entry.data["forms"][f]["parameters"]):
            return f
    return entry.forms[0]


def _check_vary(vary) -> dict:
    if not vary:
        raise ParameterError("vary: expected at least one parameter NAME: (LO, HI)")
    out = {}
    for name, bounds in vary.items():
        try:
            lo, hi = (float(v) for v in bounds)
        except (TypeError, ValueError):
            raise ParameterError(f"vary {name}: expected (LO, HI), got {bounds!r}") from None
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ParameterError(f"vary {name}: expected finite LO < HI, got {lo:g}, {hi:g}")
        out[name] = (lo, hi)
    return out


def check_request(vary, fixed, periods) -> tuple[dict, dict]:
    """The varied parameters with their bounds and the fixed ones, checked (none both), and
    the number of periods (a whole number >= 1)."""
    vary = _check_vary(vary)
    fixed = {k: float(v) for k, v in (fixed or {}).items()}
    both = sorted(set(vary) & set(fixed))
    if both:
        raise ParameterError(f"parameter(s) {', '.join(both)} both varied and fixed")
    if int(periods) != periods or periods < 1:
        raise ParameterError(f"periods: expected a whole number >= 1, got {periods!r}")
    return vary, fixed


def friction_parameters(system) -> list[str]:
    """The resistance parameters of a law, read from the generated code: parameters that
    the physical region lets vanish (they enter its ``>= 0`` entries and no strict one) and
    on which the divergence of the generated right-hand side depends (docs/rotors.md: the
    Rayleigh forces add ``-c_s dv1/dP - c_w domega/dM`` to it). Empty for a law without
    ``[dissipation]``."""
    import casadi as ca

    mod = system.casadi
    t, y = ca.SX.sym("t"), ca.SX.sym("y", system.dimension)
    p = ca.SX.sym("p", len(system.parameters))
    div = mod.divergence()(t, y, p)
    region = mod.region()(p)           # the generated margins of the physical region
    entries = [(region[i], strict) for i, (_, strict, _) in enumerate(mod.REGION)]

    def enters(i, strict):
        return any(st == strict and not isinstance(e, float) and ca.depends_on(e, p[i])
                   for e, st in entries)

    out = []
    for i, name in enumerate(system.parameters):
        if enters(i, False) and not enters(i, True) and ca.depends_on(div, p[i]):
            out.append(name)
    return out


def dissipation_of(system) -> tuple[bool, list[str]]:
    """``(dissipative, names)``: whether the law has a ``[dissipation]`` table with a nonzero
    coefficient, and this form's parameters that scale the resistance, as the generated
    module states them (``DISSIPATIVE``, ``DISSIPATION``). A module generated before those
    constants falls back on :func:`friction_parameters`' reading of the generated code."""
    mod = system.casadi
    if hasattr(mod, "DISSIPATIVE") and hasattr(mod, "DISSIPATION"):
        return bool(mod.DISSIPATIVE), list(mod.DISSIPATION)
    names = friction_parameters(system)
    return bool(names), names


#: the stable-cycle test of a law without resistance: periods in all, per block
CYCLE_PERIODS = 2000
CYCLE_BLOCK = 200


@dataclass
class CycleTest:
    """What :func:`settle_on_cycle` found: ``point`` (the stable fixed point of the period
    map, or None), ``multipliers`` (their moduli, descending), ``periods`` iterated, and
    ``reason`` in words."""

    point: np.ndarray | None
    multipliers: list
    periods: int
    reason: str


def settle_on_cycle(system, y0, *, periods=CYCLE_PERIODS, block=CYCLE_BLOCK) -> CycleTest:
    """Iterate the period map from ``y0`` in blocks of ``block`` periods (at most
    ``periods``); after each block, Newton's method from the last iterate
    (:func:`sleigh.analysis.poincare.find_periodic_point`) for a fixed point. The orbit
    settles on a limit cycle when that point is stable (every multiplier inside the unit
    circle) and the block's iterates approach it (the last is nearer than the first, or
    within 1e-8 of it)."""
    from sleigh.analysis.poincare import find_periodic_point, stroboscopic_map

    y = np.asarray(y0, dtype=float).copy()
    size0 = float(np.linalg.norm(y))
    sizes = [size0]
    last = None
    done = 0
    while done < periods:
        k = min(block, periods - done)
        orb = stroboscopic_map(system, y, periods=k, threshold=1e8)
        pts = np.asarray(orb.points).reshape(k + 1, -1)
        ok = np.all(np.isfinite(pts), axis=1)
        if not np.all(ok):
            good = int(np.argmin(ok))            # the first iterate lost
            sizes.extend(np.linalg.norm(pts[1:good], axis=1))
            grown = sizes[-1] > 1.1 * max(sizes[: max(len(sizes) // 2, 1)])
            return CycleTest(None, [], done + good - 1,
                             (f"it grows: |y| = {sizes[-1]:.3g} after {done + good - 1} "
                              "periods, where the period map fails") if grown else
                             f"the period map fails after {done + good - 1} periods")
        done += k
        sizes.extend(np.linalg.norm(pts[1:], axis=1))
        y = pts[-1].copy()
        fp = find_periodic_point(system, y, maxiter=20)
        if bool(fp.converged):
            point = np.asarray(fp.point, dtype=float).reshape(-1)
            mods = sorted((float(abs(m)) for m in np.ravel(fp.multipliers)), reverse=True)
            last = (str(fp.stability), mods)
            d = np.linalg.norm(pts - point, axis=1)
            near = d[-1] <= 1e-8 * (1 + np.linalg.norm(point))
            if fp.stability == "stable" and (near or d[-1] < d[0]):
                return CycleTest(point, mods, done,
                                 f"settles on a stable cycle (|multipliers| "
                                 f"{', '.join(f'{m:.4g}' for m in mods)})")
    sizes = np.asarray(sizes)
    half = sizes[: len(sizes) // 2]
    if sizes[-1] > 1.1 * max(np.max(half), 1e-12) and sizes[-1] >= np.max(sizes) * 0.9:
        why = f"it grows: |y| = {sizes[-1]:.3g} after {done} periods"
    elif last is not None:
        kind = {"saddle": "a saddle", "stable": "stable, but the orbit does not approach it"}
        why = (f"the fixed point of the period map nearest its iterates is "
               f"{kind.get(last[0], last[0])} (|multipliers| "
               f"{', '.join(f'{m:.4g}' for m in last[1])})")
    else:
        why = "its iterates approach no fixed point of the period map"
    return CycleTest(None, [], done, why)


class GaitProblem:
    """The NLP of :func:`optimize_gait`, built once: ``opti``, its decision variables and
    the functions the tests and the sensitivities use."""

    def __init__(self, law, *, vary, fixed=None, objective="mean-speed", periods=1, y0=None,
                 limits=None, form=None, path=None, intervals=INTERVALS, steps=STEPS,
                 allow_unphysical=False):
        import casadi as ca

        from sleigh.tangent.casadi_step import flow_step_function

        if objective not in OBJECTIVES:
            raise ParameterError(f"objective {objective!r}: expected one of {', '.join(OBJECTIVES)}")
        self.vary, self.fixed = check_request(vary, fixed, periods)
        if objective == "mean-speed" and periods != 1:
            raise ParameterError("periods: mean-speed is the mean over one period of the "
                                 f"limit cycle; got {periods!r} (periods is for displacement)")
        self.periods = int(periods)
        self.objective = objective
        self.form = _form_for(law, list(self.vary) + list(self.fixed), form, path)
        mid = {k: 0.5 * (lo + hi) for k, (lo, hi) in self.vary.items()}
        self.system = load(law, form=self.form, path=path, allow_unphysical=True,
                           **self.fixed, **mid)
        self.allow_unphysical = allow_unphysical
        s = self.system
        self.law = s.law
        mod = s.casadi
        if mod.PERIOD is None:
            raise ParameterError(f"{self.law} ({self.form}) has no excitation period: a gait "
                                 "needs a periodic law")
        self.cycle = None
        if objective == "mean-speed":
            self.cycle = self._check_mean_speed(y0)
        n, names = s.dimension, s.parameters
        self.n = n
        self.limits = actuators.check_limits(s, limits)
        self._hessian = None

        # the RK8 step with (phi, x, y) and the integral of (v1, omega) alongside
        t_, y_, p_ = ca.SX.sym("t"), ca.SX.sym("y", n), ca.SX.sym("p", len(names))
        vel = mod.velocities()(t_, y_, p_)
        self.limit_fn, limit_lo, limit_hi = actuators.limit_function(s, self.limits)
        quad = ca.Function("v1", [t_, y_, p_], [vel[0]])
        self.step = flow_step_function(s, configuration=True, quadrature=quad)
        self.nq = len(s.configuration_names) + 1
        self.K = int(intervals) * self.periods
        self.steps = int(steps)

        opti = ca.Opti()
        self.opti = opti
        self.w = opti.variable(len(self.vary))
        pv = []
        vi = {k: i for i, k in enumerate(self.vary)}
        for name in names:
            pv.append(self.w[vi[name]] if name in vi else self.fixed[name])
        self.p = ca.vertcat(*pv)
        self.T = mod.period()(self.p)      # the generated period, of the parameters
        h = self.T * self.periods / (self.K * self.steps)
        self.Y = opti.variable(n, self.K + 1)
        self.Q = opti.variable(self.nq, self.K + 1)
        g_eq = []
        limit_rows = []
        for k in range(self.K):
            yk, qk = self.Y[:, k], self.Q[:, k]
            for j in range(self.steps):
                tt = (k * self.steps + j) * h
                yk, qk = self.step(tt, h, yk, qk, self.p)
                if self.limits:
                    limit_rows.append(self.limit_fn(tt + h, yk, self.p))
            g_eq.append(self.Y[:, k + 1] - yk)
            g_eq.append(self.Q[:, k + 1] - qk)
        self.g_shoot = ca.vertcat(*g_eq)
        opti.subject_to(self.g_shoot == 0)
        if objective == "mean-speed":
            opti.subject_to(self.Y[:, self.K] - self.Y[:, 0] == 0)   # the limit cycle
            self.y_start = None
            self.y_guess = None
            if y0 is not None:  # where the settling of the initial guess starts
                self.y_guess = np.asarray(y0, dtype=float).reshape(-1)
                if self.y_guess.shape != (n,) or not np.all(np.isfinite(self.y_guess)):
                    raise ParameterError(f"y0: expected {n} finite numbers ({', '.join(s.state)})")
            if self.cycle is not None:   # the stable cycle found at the middle of the box
                self.y_guess = self.cycle.point.copy()
        else:
            y0 = np.zeros(n) if y0 is None else np.asarray(y0, dtype=float).reshape(-1)
            if y0.shape != (n,) or not np.all(np.isfinite(y0)):
                raise ParameterError(f"y0: expected {n} finite numbers ({', '.join(s.state)})")
            self.y_start = y0
            opti.subject_to(self.Y[:, 0] == y0)
        opti.subject_to(self.Q[:, 0] == 0)
        if objective == "mean-speed":
            self.J = self.Q[self.nq - 1, self.K] / self.T
        else:
            self.J2 = self.Q[1, self.K] ** 2 + self.Q[2, self.K] ** 2
            self.J = ca.sqrt(self.J2 + 1e-30)
        opti.minimize(-(self.J if objective == "mean-speed" else self.J2))
        # bounds, region, limits
        for i, (lo, hi) in enumerate(self.vary.values()):
            opti.subject_to(opti.bounded(lo, self.w[i], hi))
        self.region_rows = []
        if not allow_unphysical:
            region = mod.region()(self.p)
            for i, (text, strict, origin) in enumerate(mod.REGION):
                e = region[i]
                if not ca.depends_on(e, self.w):
                    continue
                opti.subject_to(e >= (STRICT_MARGIN if strict else 0.0))
                self.region_rows.append((text, origin))
        if self.limits:
            V = ca.horzcat(*limit_rows)
            for i in range(V.shape[0]):
                if np.isfinite(limit_lo[i]):
                    opti.subject_to(opti.bounded(limit_lo[i], V[i, :], limit_hi[i]))
                else:
                    opti.subject_to(V[i, :] <= limit_hi[i])

    def _check_mean_speed(self, y0):
        """mean-speed needs a limit cycle of the speed: a law with resistance (its
        ``[dissipation]``, some coefficient not fixed at 0), or else one whose orbit from
        ``y0`` (default rest), at the middle of the box, settles on a stable fixed point of
        the period map (:func:`settle_on_cycle`). Returns that test (None for a law with
        resistance); refuses otherwise."""
        s = self.system
        dissipative, names = dissipation_of(s)
        resisting = dissipative and (any(n in self.vary for n in names) or any(
            float(np.max(np.abs(np.asarray(s.values.get(n, 0.0), dtype=float)))) != 0.0
            for n in names))
        if resisting:
            return None
        if y0 is None:
            start, where = np.zeros(s.dimension), "from rest"
        else:
            start = np.asarray(y0, dtype=float).reshape(-1)
            if start.shape != (s.dimension,) or not np.all(np.isfinite(start)):
                raise ParameterError(f"y0: expected {s.dimension} finite numbers "
                                     f"({', '.join(s.state)})")
            where = f"from y0 = ({', '.join(f'{v:g}' for v in start)})"
        test = settle_on_cycle(s, start)
        if test.point is not None:
            return test
        if not dissipative:
            what = f"{self.law} has no [dissipation]"
        else:
            what = f"{self.law} with {' = '.join(names)} = 0 has no resistance"
        mid = ", ".join(f"{k} = {0.5 * (lo + hi):g}" for k, (lo, hi) in self.vary.items())
        raise ParameterError(f"mean-speed needs a stable limit cycle of the speed: {what}, "
                             f"and {where} at the middle of the box ({mid}) its speed does "
                             f"not settle within {test.periods} periods ({test.reason}); "
                             "use --objective displacement")

    # -------------------------------------------------------------- start and solve
    def start(self, w0=None):
        """The initial guess: the varied parameters ``w0`` (default the middle of the
        bounds) and the orbit from ``y0`` at those parameters (mean-speed: from ``y0``,
        default rest, or the stable cycle found for a law without resistance, run until the
        period samples settle, at most 400 periods). Returns ``w0``."""
        if w0 is None:
            w0 = np.array([0.5 * (lo + hi) for lo, hi in self.vary.values()])
        w0 = np.asarray(w0, dtype=float).reshape(-1)
        p0 = np.array(self.system.p, dtype=float).reshape(-1).copy()
        names = list(self.system.parameters)
        for k, v in zip(self.vary, w0, strict=True):
            p0[names.index(k)] = v
        T = float(np.ravel(self.system.with_parameters(
            **dict(zip(self.vary, (float(v) for v in w0), strict=True))).period)[0])
        h = T * self.periods / (self.K * self.steps)
        y = self.y_start if self.y_start is not None else self.y_guess
        y = np.zeros(self.n) if y is None else y.copy()
        step = self.step

        def one_period(y):
            ys, qs = [y.copy()], [np.zeros(self.nq)]
            q = np.zeros(self.nq)
            for k in range(self.K):
                for j in range(self.steps):
                    tt = (k * self.steps + j) * h
                    y, q = (np.asarray(v).ravel() for v in step(tt, h, y, q, p0))
                ys.append(y.copy())
                qs.append(q.copy())
            return np.array(ys), np.array(qs)

        if self.objective == "mean-speed":
            # the compiled period map with the NLP's steps (the same RK8 step)
            from sleigh.integrate.flow import broadcast_states
            from sleigh.tangent.sampled import sample_flow

            s0 = self.system.with_parameters(**dict(zip(self.vary, (float(v) for v in w0),
                                                        strict=True)))
            for _ in range(8):
                rows, p_rows, _ = broadcast_states(s0, y)
                smp = sample_flow(s0, rows, periods=50, T=T, p=p_rows,
                                  steps_per_period=self.K * self.steps)
                pts = np.asarray(smp.y)[:, 0]
                if smp.failed[0] or not np.all(np.isfinite(pts)):
                    break
                y = pts[-1].copy()
                if np.max(np.abs(pts[-1] - pts[-2])) < 1e-10 * (1 + np.max(np.abs(y))):
                    break
        ys, qs = one_period(y)
        if not (np.all(np.isfinite(ys)) and np.all(np.isfinite(qs))):
            ys, qs = np.zeros_like(ys), np.zeros_like(qs)
        self.opti.set_initial(self.w, w0)
        self.opti.set_initial(self.Y, ys.T)
        self.opti.set_initial(self.Q, qs.T)
        self.opti.set_initial(self.opti.lam_g, np.zeros(self.opti.ng))
        return w0

    def nlp_functions(self):
        """``(x, f, g)``: the NLP's decision vector (as IPOPT sees it), objective and
        constraints as CasADi functions of it, for checking derivatives."""
        import casadi as ca

        x = self.opti.x
        return ca.Function("f", [x], [self.opti.f]), ca.Function("g", [x], [self.opti.g]), x

    def solve(self, *, max_iter=300, tol=1e-10):
        opti = self.opti
        history = []
        opti.callback(lambda i: history.append(float(opti.debug.value(self.J))))
        opti.solver("ipopt", {"print_time": False, "ipopt.sb": "yes"},
                    {"print_level": 0, "max_iter": int(max_iter), "tol": tol,
                     "constr_viol_tol": 1e-10})
        t0 = time.perf_counter()
        try:
            sol = opti.solve()
        except RuntimeError:
            stats = opti.stats()
            status = stats.get("return_status", "unknown")
            raise OptimizationFailed(f"optimisation of {self.law} failed: IPOPT "
                                     f"{_words(status)} after {stats.get('iter_count', '?')} "
                                     "iterations; no optimum reported") from None
        seconds = time.perf_counter() - t0
        stats = sol.stats()
        if not stats.get("success", False):
            raise OptimizationFailed(f"optimisation of {self.law} failed: IPOPT "
                                     f"{_words(stats.get('return_status'))}")
        return sol, stats, seconds, history

    def sensitivity(self, sol):
        """d(objective)/d(each varied parameter) with the orbit following the parameters
        (the shooting and periodicity equations solved for the nodes by the implicit
        function theorem, CasADi's AD for every derivative)."""
        import casadi as ca

        Z = ca.vertcat(ca.vec(self.Y), ca.vec(self.Q))
        G = [self.g_shoot, ca.vec(self.Q[:, 0])]
        if self.objective == "mean-speed":
            G.append(self.Y[:, self.K] - self.Y[:, 0])
        else:
            G.append(self.Y[:, 0] - self.y_start)
        G = ca.vertcat(*G)
        fn = ca.Function("sens", [Z, self.w],
                         [ca.jacobian(G, Z), ca.jacobian(G, self.w),
                          ca.jacobian(self.J, Z), ca.jacobian(self.J, self.w)])
        GZ, Gw, JZ, Jw = (np.array(v) for v in fn(sol.value(Z), np.atleast_1d(sol.value(self.w))))
        dZ = -np.linalg.lstsq(GZ, Gw, rcond=None)[0]
        return (Jw + JZ @ dZ).ravel()


    def second_order(self, sol):
        """The reduced Hessian at IPOPT's point: the Hessian of the Lagrangian (CasADi's AD)
        on the null space of the equality constraints (shooting, periodicity or the start)
        and of the strongly active inequalities (a bound, region or limit that holds with
        equality and a nonzero multiplier), expressed in the box-scaled varied parameters
        ``(p - lo) / (hi - lo)`` that move along it. Returns a dict for
        :func:`second_order_status` (see there)."""
        import casadi as ca

        opti = self.opti
        Z = ca.vertcat(ca.vec(self.Y), ca.vec(self.Q))
        x = ca.vertcat(self.w, Z)
        nw = len(self.vary)
        lam = ca.MX.sym("lam", opti.ng)
        g = opti.g
        L = opti.f + ca.dot(lam, g)
        if self._hessian is None:
            self._hessian = ca.Function("lagrangian_hessian", [self.w, Z, lam],
                                        [ca.hessian(L, x)[0], ca.jacobian(g, x), g])
        H, Jg, gv = (np.array(v, dtype=float) for v in self._hessian(
            np.atleast_1d(sol.value(self.w)), sol.value(Z), sol.value(opti.lam_g)))
        gv, lam_v = gv.ravel(), np.atleast_1d(sol.value(opti.lam_g)).ravel()
        lbg = np.atleast_1d(sol.value(opti.lbg)).ravel()
        ubg = np.atleast_1d(sol.value(opti.ubg)).ravel()
        f = float(sol.value(opti.f))
        eq = np.isfinite(lbg) & (lbg == ubg)
        slack = np.minimum(np.where(np.isfinite(lbg), gv - lbg, np.inf),
                           np.where(np.isfinite(ubg), ubg - gv, np.inf))
        bound = np.where(np.abs(gv - lbg) < np.abs(ubg - gv), lbg, ubg)
        with np.errstate(invalid="ignore"):
            at = ~eq & (slack <= 1e-6 * (1 + np.abs(np.where(np.isfinite(bound), bound, 0))))
        lam_tol = 1e-7 * (1 + abs(f))
        strong = at & (np.abs(lam_v) > lam_tol)
        weak = at & ~strong
        A = Jg[eq | strong]
        # the null space of the active constraints, in the full NLP space
        if A.shape[0]:
            _, sv, Vt = np.linalg.svd(A, full_matrices=True)
            rank = int(np.sum(sv > 1e-10 * max(sv[0], 1.0)))
            N = Vt[rank:].T
        else:
            N = np.eye(x.shape[0])
        widths = np.array([hi - lo for lo, hi in self.vary.values()])
        out = {"dimension": int(N.shape[1]), "weak": int(np.sum(weak)), "eigenvalues": [],
               "hessian": None, "free": [], "determined": True}
        # which rows are the bounds of the varied parameters (the only rows on w alone)
        rows_w = np.flatnonzero(np.all(Jg[:, nw:] == 0, axis=1) & (np.count_nonzero(
            Jg[:, :nw], axis=1) == 1))
        fixed_w = set()
        for r in rows_w:
            if strong[r]:
                fixed_w.add(int(np.flatnonzero(Jg[r, :nw])[0]))
        out["free"] = [k for i, k in enumerate(self.vary) if i not in fixed_w]
        out["at_bound"] = [k for i, k in enumerate(self.vary) if i in fixed_w]
        out["other_active"] = int(np.sum(strong)) - len(fixed_w)
        if N.shape[1] == 0:
            return out
        Hr = N.T @ H @ N
        W = N[:nw] / widths[:, None]          # how the box-scaled parameters move
        Q, R = np.linalg.qr(W)
        if np.linalg.matrix_rank(R, tol=1e-9 * max(1.0, np.max(np.abs(R)))) < N.shape[1]:
            # a direction of the null space that moves no parameter: the orbit is not
            # determined by the parameters (a multiplier 1 of the cycle)
            out["determined"] = False
            return out
        Ri = np.linalg.inv(R)
        Hu = Ri.T @ Hr @ Ri                   # in orthonormal box-scaled directions
        Hu = -0.5 * (Hu + Hu.T)               # of the maximised objective
        if self.objective == "displacement":  # of the distance, not of its square
            Hu = Hu / (2 * max(float(sol.value(self.J)), 1e-300))
        out["eigenvalues"] = [float(v) for v in np.linalg.eigvalsh(Hu)]
        if out["other_active"] == 0:          # the reduced space is the free parameters
            free = [i for i in range(nw) if i not in fixed_w]
            B = Q.T[:, free] / widths[free][None, :]   # d(coordinates)/d(free parameters)
            Hp = B.T @ Hu @ B
            out["hessian"] = [[float(v) for v in row] for row in 0.5 * (Hp + Hp.T)]
        return out


#: a reduced-Hessian eigenvalue within this fraction of the largest (or of the objective's
#: scale) counts as zero: the second-order condition is then undecided
EIGEN_TOL = 1e-7


def second_order_status(so: dict, *, value: float, bounds: dict) -> tuple[str, bool]:
    """``(words, shown)``: what the point is, from :meth:`GaitProblem.second_order`'s
    ``so`` (the eigenvalues of the reduced Hessian of the maximised objective), ``value``
    the objective and ``bounds`` ``{name: "lower" | "upper"}`` for the varied parameters at
    a bound. ``shown`` is True only for "optimal (second-order condition holds)" and for a
    vertex held by nonzero marginal values ("on the bounds: ...")."""
    on = ", ".join(f"{k} at its {bounds[k]} bound" for k in so.get("at_bound", []) if k in bounds)
    others = int(so.get("other_active", 0))
    if others:
        more = f"{others} active limit or region row(s)"
        on = f"{on}, and {more}" if on else more
    if not so.get("determined", True):
        return ("stationary point, second-order condition not checked: the orbit is not "
                "determined by the parameters (a multiplier 1)"), False
    if so["dimension"] == 0:
        if so.get("weak"):
            return f"on the bounds: {on}, with a zero marginal value (not shown optimal)", False
        return f"on the bounds: {on}", True
    eig = np.asarray(so["eigenvalues"], dtype=float)
    tol = EIGEN_TOL * max(float(np.max(np.abs(eig))), abs(value), 1e-300) + 1e-14
    text = ", ".join(f"{v:.4g}" for v in eig)
    free = ", ".join(so.get("free", [])) or "the free directions"
    if np.all(eig < -tol):
        return "optimal (second-order condition holds)", True
    if np.any(eig > tol) and np.any(eig < -tol):
        return (f"saddle point: the objective rises along some free direction and falls "
                f"along another (reduced Hessian eigenvalues {text})"), False
    if np.all(eig > tol):
        return (f"stationary point, not a maximum: a minimum in {free} (reduced Hessian "
                f"eigenvalues {text})"), False
    if np.any(eig > tol):
        return (f"stationary point, not a maximum: the objective rises along some free "
                f"direction (reduced Hessian eigenvalues {text})"), False
    return (f"stationary point, second-order condition undecided: the reduced Hessian is "
            f"singular (eigenvalues {text})"), False


def _status_words(so, *, value, bounds):
    words, shown = second_order_status(so, value=value, bounds=bounds)
    if not shown and so.get("weak") and so["dimension"] > 0:
        words += ("; a bound or limit holds with a zero marginal value, which the check "
                  "leaves free")
    return words, shown

def _words(status) -> str:
    return str(status or "unknown status").replace("_", " ").lower()


# ------------------------------------------------------------------ re-simulation
def simulate_objective(law, params, *, objective="mean-speed", periods=1, y0=None, form=None,
                       path=None, samples=512, settle=400, chunk=50, rtol=1e-11, atol=1e-12):
    """The objective by the adaptive integrator alone (no optimiser): ``(value, y_start,
    trajectory)``. mean-speed: from ``y0`` (default: rest) run until the period samples
    settle (runs of ``chunk`` periods, at most ``settle`` in all), then one period sampled
    ``samples`` times, the mean
    of v1 by the trapezoidal rule (spectrally accurate for a periodic integrand);
    displacement: ``periods`` periods from ``y0`` with the configuration."""
    from sleigh.integrate.adaptive import solve

    form = _form_for(law, list(params), form, path)
    s = load(law, form=form, path=path, allow_unphysical=True, **params)
    T = float(s.period)
    n = s.dimension
    y = np.zeros(n) if y0 is None else np.asarray(y0, dtype=float)
    if objective == "mean-speed":
        t = 0.0
        for _ in range(max(1, settle // chunk)):
            grid = t + T * np.arange(1, chunk + 1)
            sol = solve(s, y, (t, grid[-1]), rtol=rtol, atol=atol, t_eval=grid)
            if not np.all(np.isfinite(sol.y)):
                break
            y, t = sol.y[-1], float(grid[-1])
            if np.max(np.abs(sol.y[-1] - sol.y[-2])) < 1e-10 * (1 + np.max(np.abs(y))):
                break
        return _cycle_mean(s, y, t, samples, rtol, atol)
    grid = np.linspace(0.0, periods * T, periods * samples + 1)
    sol = solve(s, y, (0.0, periods * T), rtol=rtol, atol=atol, t_eval=grid,
                configuration=True)
    q = sol.q
    d = float(np.hypot(q[-1, 1] - q[0, 1], q[-1, 2] - q[0, 2]))
    return d, y, {"t": sol.t, "y": sol.y, "q": q}


def _cycle_mean(s, y, t0, samples, rtol, atol):
    from sleigh.integrate.adaptive import solve

    T = float(s.period)
    grid = t0 + np.linspace(0.0, T, samples + 1)
    sol = solve(s, y, (t0, t0 + T), rtol=rtol, atol=atol, t_eval=grid, configuration=True)
    v1 = np.asarray(s.velocities(sol.t, sol.y))[..., 0]
    return float(np.mean(v1[:-1])), y, {"t": sol.t, "y": sol.y, "q": sol.q, "v1": v1}


# ------------------------------------------------------------------ the API
#: initial guesses of optimize_gait: the middle of the bounds and random points
STARTS = 4


def multistart(prob, guesses, *, max_iter, keep, better, what):
    """Solve ``prob`` (a GaitProblem or SteerProblem: ``start``, ``solve``, ``J``) from each
    of ``guesses`` in turn and keep the best objective by ``better(new, old)``, with
    ``keep(sol, stats, history)`` taken while that start's solution is current. Returns
    ``((J, kept), objective of each start or None where it failed, IPOPT iterations of all
    starts, seconds)``; raises :class:`OptimizationFailed` when every start fails."""
    t0 = time.perf_counter()
    best, values, failures, total = None, [], [], 0
    for w0 in guesses:
        prob.start(w0)
        try:
            sol, stats, _, history = prob.solve(max_iter=max_iter)
        except OptimizationFailed as exc:
            values.append(None)
            failures.append(str(exc))
            continue
        total += int(stats.get("iter_count", 0))
        J = float(sol.value(prob.J))
        values.append(J)
        if best is None or better(J, best[0]):
            best = (J, keep(sol, stats, history))
    seconds = time.perf_counter() - t0
    if best is None:
        if len(guesses) == 1:
            raise OptimizationFailed(failures[0])
        raise OptimizationFailed(f"{what} failed from all {len(guesses)} starts; the first: "
                                 f"{failures[0].split(': ', 1)[1]}")
    return best, values, total, seconds


def optimize_gait(law, *, vary, fixed=None, objective="mean-speed", periods=1, y0=None,
                  limits=None, form=None, path=None, intervals=INTERVALS, steps=STEPS,
                  max_iter=300, starts=STARTS, seed=0, allow_unphysical=False) -> GaitResult:
    """Maximise ``objective`` over the parameters of ``vary`` (``{name: (lo, hi)}``), the
    others ``fixed``. ``limits``: ``{name: bound}`` at every RK step, ``name`` one of
    :func:`sleigh.optimize.actuators.available` (``v1``, ``omega``, ``wheel.torque``,
    ``p1.speed``, ...). IPOPT starts from the middle of the bounds and from ``starts`` - 1
    points drawn uniformly in them (``seed``); the best point is kept and checked to second
    order (:meth:`GaitProblem.second_order`): ``optimality`` says what it is, ``optimal``
    whether that was shown. Raises :class:`OptimizationFailed` when IPOPT accepts no point
    from any start, :class:`ParameterError` for bad input (mean-speed on a law without a
    stable limit cycle among them). See the module's docstring and docs/optimize.md."""
    from sleigh.integrate.adaptive import solve
    from sleigh.integrate.flow import broadcast_states
    from sleigh.tangent import variational

    if isinstance(starts, bool) or int(starts) != starts or starts < 1:
        raise ParameterError(f"starts: expected a whole number >= 1, got {starts!r}")
    prob = GaitProblem(law, vary=vary, fixed=fixed, objective=objective, periods=periods,
                       y0=y0, limits=limits, form=form, path=path, intervals=intervals,
                       steps=steps, allow_unphysical=allow_unphysical)
    rng = np.random.default_rng(seed)
    guesses = [np.array([0.5 * (lo + hi) for lo, hi in prob.vary.values()])]
    guesses += [np.array([rng.uniform(lo, hi) for lo, hi in prob.vary.values()])
                for _ in range(int(starts) - 1)]
    def keep(sol, stats, history):
        so = prob.second_order(sol)     # while sol is this start's
        w = np.atleast_1d(sol.value(prob.w)).astype(float)
        Y = np.array(sol.value(prob.Y)).reshape(prob.n, -1)
        return (w, Y, stats, history, prob.sensitivity(sol), so)

    best, values, total, seconds = multistart(prob, guesses, max_iter=max_iter, keep=keep,
                                              better=lambda a, b: a > b,
                                              what=f"optimisation of {prob.law}")
    value, (w, Y, stats, history, sens_v, so) = best
    optimum = {k: float(v) for k, v in zip(prob.vary, w, strict=True)}
    sens = dict(zip(prob.vary, (float(v) for v in sens_v), strict=True))
    active, at = [], {}
    for k, (lo, hi) in prob.vary.items():
        tol = 1e-7 * (1 + abs(hi - lo))
        if abs(optimum[k] - lo) < tol:
            active.append(f"{k} = {lo:g} (lower bound)")
            at[k] = "lower"
        elif abs(optimum[k] - hi) < tol:
            active.append(f"{k} = {hi:g} (upper bound)")
            at[k] = "upper"
    params = dict(prob.fixed, **optimum)
    s = load(law, form=prob.form, path=path, allow_unphysical=allow_unphysical, **params)
    y_start = Y[:, 0]
    T = float(s.period)
    defect = None
    multipliers = None
    optimality, shown = _status_words(so, value=value, bounds=at)
    if objective == "mean-speed":
        resim, _, traj = _cycle_mean(s, y_start, 0.0, 512, 1e-11, 1e-12)
        end = solve(s, y_start, (0.0, T), rtol=1e-11, atol=1e-12, t_eval=[T]).y[-1]
        defect = float(np.max(np.abs(end - y_start)))
        rows, p_rows, _ = broadcast_states(s, y_start)
        M = variational.monodromy(s, rows, p_rows, t0=0.0, T=T, k=1)[1][0]
        multipliers = sorted((float(abs(m)) for m in np.linalg.eigvals(np.asarray(M))),
                             reverse=True)
        if not np.all(np.isfinite(multipliers)) or multipliers[0] >= 1.0:
            optimality += (f"; the cycle is not stable (largest |multiplier| "
                           f"{multipliers[0]:.6g}): the sleigh does not settle on it")
            shown = False
    else:
        resim, _, traj = simulate_objective(law, params, objective=objective, periods=prob.periods,
                                            y0=y_start, form=prob.form, path=path)
    for key, top in actuators.largest(s, prob.limits, traj["t"], traj["y"]).items():
        if top > prob.limits[key] * (1 - 1e-4):   # held at the RK steps (docs/optimize.md)
            active.append(f"max |{key}| = {prob.limits[key]:g} (limit)")
    return GaitResult(law=prob.law, form=prob.form, objective=objective, optimum=optimum,
                      fixed=prob.fixed, value=value, sensitivity=sens,
                      status=_words(stats.get("return_status")),
                      iterations=int(stats.get("iter_count", 0)), seconds=seconds,
                      resimulated=float(resim), periods=prob.periods, y0=y_start, period=T,
                      active=active, history=history, trajectory=traj,
                      periodicity_defect=defect, optimality=optimality, optimal=bool(shown),
                      second_order=so, multipliers=multipliers, values=values,
                      starts=[{k: float(v) for k, v in zip(prob.vary, g, strict=True)}
                              for g in guesses],
                      total_iterations=total)
