"""Optimal gaits: the excitation parameters that maximise the sleigh's forward motion, by
IPOPT (``casadi.Opti``) on the generated CasADi right-hand side (docs/optimize.md).

Two objectives:

* ``"mean-speed"`` (a dissipative law): the periodic orbit of the period map (the limit
  cycle) is found by multiple shooting over one excitation period, with the periodicity
  constraint on the state, and the mean forward speed of the contact point over the cycle,
  ``<v1> = (1/T) integral of v1 dt``, is maximised;
* ``"displacement"`` (any periodic law): the distance ``|(x, y)(N T) - (x, y)(0)|`` that the
  contact point travels in ``N`` periods from a given state.

The shooting intervals are integrated by the RK8 step that
:func:`sleigh.tangent.casadi_step.flow_step_function` builds from the generated functions
(the configuration equations and the integral of v1 ride along), in the time ``t = s T(p)``
with ``T`` the generated period, so that the period may depend on a varied parameter.
Constraints: the bounds, the derived physical region (the generated ``REGION``) and optional
limits on the platform's velocities and on the actuators (:mod:`sleigh.optimize.actuators`,
at every RK step). The optimum is
re-simulated by the adaptive integrator (:func:`sleigh.integrate.adaptive.solve`) and the
objective recomputed from that run.
"""

from __future__ import annotations

import ast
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

    def to_dict(self) -> dict:
        return {"law": self.law, "form": self.form, "objective": self.objective,
                "optimum": self.optimum, "fixed": self.fixed, "value": self.value,
                "sensitivity": self.sensitivity, "status": self.status,
                "iterations": self.iterations, "seconds": self.seconds,
                "resimulated": self.resimulated, "periods": self.periods,
                "y0": self.y0, "period": self.period, "active": self.active,
                "history": self.history, "periodicity_defect": self.periodicity_defect}


# ------------------------------------------------------------------ generated strings
_FUNCS = {"sqrt": "sqrt", "sin": "sin", "cos": "cos", "exp": "exp", "log": "log",
          "Abs": "fabs", "tan": "tan", "atan": "atan"}


def casadi_expr(text: str, env: dict):
    """A generated formula (``PERIOD``, a ``REGION`` entry: sympy's printed arithmetic of
    the parameters) as a CasADi expression of ``env``'s symbols, read by walking its syntax
    tree: numbers, names, + - * / **, and a few functions; anything else is refused. A
    comparison ``a > b`` gives ``a - b``."""
    import casadi as ca

    def ev(node):
        if isinstance(node, ast.Expression):
            return ev(node.body)
        if isinstance(node, ast.Compare) and len(node.ops) == 1:
            return ev(node.left) - ev(node.comparators[0])
        if isinstance(node, ast.BinOp):
            a, b = ev(node.left), ev(node.right)
            ops = {ast.Add: lambda: a + b, ast.Sub: lambda: a - b, ast.Mult: lambda: a * b,
                   ast.Div: lambda: a / b, ast.Pow: lambda: a ** b}
            if type(node.op) in ops:
                return ops[type(node.op)]()
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            v = ev(node.operand)
            return -v if isinstance(node.op, ast.USub) else v
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) \
                and not isinstance(node.value, bool):
            return float(node.value)
        if isinstance(node, ast.Name):
            if node.id in env:
                return env[node.id]
            if node.id == "pi":
                return math.pi
            if node.id == "E":
                return math.e
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) \
                and node.func.id in _FUNCS and len(node.args) == 1 and not node.keywords:
            return getattr(ca, _FUNCS[node.func.id])(ev(node.args[0]))
        raise SleighError(f"generated formula {text!r}: cannot read {ast.dump(node)[:60]}")

    return ev(ast.parse(text, mode="eval"))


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
    env = {n: p[i] for i, n in enumerate(system.parameters)}
    entries = [(casadi_expr(text, env), strict) for text, strict, _ in mod.REGION]

    def enters(i, strict):
        return any(st == strict and not isinstance(e, float) and ca.depends_on(e, p[i])
                   for e, st in entries)

    out = []
    for i, name in enumerate(system.parameters):
        if enters(i, False) and not enters(i, True) and ca.depends_on(div, p[i]):
            out.append(name)
    return out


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
        if objective == "mean-speed":
            fr = friction_parameters(s)
            if not fr:
                raise ParameterError(f"mean-speed needs a dissipative law: {self.law} has no "
                                     "[dissipation] (its speed has no limit cycle); use "
                                     "--objective displacement")
            if all(self.fixed.get(n, 1.0) == 0.0 for n in fr if n not in self.vary):
                if not any(n in self.vary for n in fr):
                    raise ParameterError(f"mean-speed needs a dissipative law: {self.law} with "
                                         f"{' = '.join(fr)} = 0 has no resistance")
        n, names = s.dimension, s.parameters
        self.n = n
        self.limits = actuators.check_limits(s, limits)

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
        env = {name: self.p[i] for i, name in enumerate(names)}
        self.T = casadi_expr(mod.PERIOD, env)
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
            for text, strict, origin in mod.REGION:
                e = casadi_expr(text, env)
                if isinstance(e, float) or not ca.depends_on(e, self.w):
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

    # -------------------------------------------------------------- start and solve
    def start(self):
        """The initial guess: the middle of the bounds, the orbit from ``y0`` (mean-speed:
        from ``y0``, default rest, run until the period samples settle, at most 400
        periods)."""
        w0 = np.array([0.5 * (lo + hi) for lo, hi in self.vary.values()])
        p0 = self.system.p.astype(float)
        T = float(self.system.period)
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
            for _ in range(400):
                y_new = one_period(y)[0][-1]
                if not np.all(np.isfinite(y_new)):
                    break
                done = np.max(np.abs(y_new - y)) < 1e-10 * (1 + np.max(np.abs(y_new)))
                y = y_new
                if done:
                    break
        ys, qs = one_period(y)
        if not (np.all(np.isfinite(ys)) and np.all(np.isfinite(qs))):
            ys, qs = np.zeros_like(ys), np.zeros_like(qs)
        self.opti.set_initial(self.w, w0)
        self.opti.set_initial(self.Y, ys.T)
        self.opti.set_initial(self.Q, qs.T)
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
def optimize_gait(law, *, vary, fixed=None, objective="mean-speed", periods=1, y0=None,
                  limits=None, form=None, path=None, intervals=INTERVALS, steps=STEPS,
                  max_iter=300, allow_unphysical=False) -> GaitResult:
    """Maximise ``objective`` over the parameters of ``vary`` (``{name: (lo, hi)}``), the
    others ``fixed``. ``limits``: ``{name: bound}`` at every RK step, ``name`` one of
    :func:`sleigh.optimize.actuators.available` (``v1``, ``omega``, ``wheel.torque``,
    ``p1.speed``, ...). Raises :class:`OptimizationFailed` when IPOPT does not accept a point,
    :class:`ParameterError` for bad input (a law without dissipation asked for mean-speed
    among them). See the module's docstring and docs/optimize.md."""
    from sleigh.integrate.adaptive import solve

    prob = GaitProblem(law, vary=vary, fixed=fixed, objective=objective, periods=periods,
                       y0=y0, limits=limits, form=form, path=path, intervals=intervals,
                       steps=steps, allow_unphysical=allow_unphysical)
    t0 = time.perf_counter()
    prob.start()
    sol, stats, _, history = prob.solve(max_iter=max_iter)
    seconds = time.perf_counter() - t0
    w = np.atleast_1d(sol.value(prob.w)).astype(float)
    optimum = {k: float(v) for k, v in zip(prob.vary, w, strict=True)}
    value = float(sol.value(prob.J))
    sens = dict(zip(prob.vary, (float(v) for v in prob.sensitivity(sol)), strict=True))
    active = []
    for k, (lo, hi) in prob.vary.items():
        tol = 1e-7 * (1 + abs(hi - lo))
        if abs(optimum[k] - lo) < tol:
            active.append(f"{k} = {lo:g} (lower bound)")
        elif abs(optimum[k] - hi) < tol:
            active.append(f"{k} = {hi:g} (upper bound)")
    params = dict(prob.fixed, **optimum)
    s = load(law, form=prob.form, path=path, allow_unphysical=allow_unphysical, **params)
    Y = np.array(sol.value(prob.Y)).reshape(prob.n, -1)
    y_start = Y[:, 0]
    T = float(s.period)
    defect = None
    if objective == "mean-speed":
        resim, _, traj = _cycle_mean(s, y_start, 0.0, 512, 1e-11, 1e-12)
        end = solve(s, y_start, (0.0, T), rtol=1e-11, atol=1e-12, t_eval=[T]).y[-1]
        defect = float(np.max(np.abs(end - y_start)))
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
                      periodicity_defect=defect)
