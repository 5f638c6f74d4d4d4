"""Unbounded growth ("nonholonomic acceleration"): detection and the growth law.

:func:`fit_growth` integrates one trajectory, samples it once per excitation period
(``tau_j = t0 + j T``; sampling at a fixed phase removes the periodic part of the motion)
and, on the late part of the run (the last ``fit_fraction`` of the samples), fits

* the power law ``|Z1| ~ tau^k`` by least squares on ``log|Z1| = c + k log tau``, with the
  Student-t interval ``k +- t_{(1+confidence)/2, n-2} * se(k)``;
* the straight line ``Z1 = a + r tau`` (``rate`` r, with its t-interval): for the balanced
  sleigh (delta = 0) ``Z1(tau) = <g> tau + f(tau)`` with f 2pi-periodic (eq1714 (3.7)), so the
  period samples lie exactly on a line of slope ``<g>``, eq1713 (3.8).

The regression interval of k only measures the scatter about one line. On many laws the
local exponent drifts with the window (it falls slowly as the run gets longer), so k is also
fitted on ``windows`` consecutive sub-windows of the fit window and the interval is widened
to cover them (:func:`sleigh.analysis.stats.power_law_fit`); ``converged`` is False, with
the drift in ``convergence``, when the first and last sub-window exponents differ by more
than three standard errors. Windows that agree are not enough: the result is converged only
when the interval also tells the growth laws apart (:func:`resolved`): it lies on one side
of ``min_exponent`` and holds at most one of :data:`REGIME_EXPONENTS` (0 bounded, 1/3, 1/2,
1 linear, 2); otherwise ``convergence`` says "not converged" with the interval and what to
raise (a longer run narrows it).

The trajectory is "accelerating" when, over the fit window, the component keeps one sign,
the lower end of the widened interval of k exceeds ``min_exponent`` (so every sub-window
agrees and the verdict does not depend on the window), and the late values exceed the
early ones (the median of the last tenth is above the maximum of the first half). A bounded
orbit fails the last test once the run covers the orbit's recurrences; an orbit converging
to a periodic one has ``k -> 0``.

A dissipative law (docs/rotors.md) may instead *saturate*: the orbit settles on a limit
cycle, a periodic point of the period map. When the run is not accelerating and the last
period samples repeat with some period p <= :data:`MAX_CYCLE` (every state variable within
:data:`SATURATION_TOL` of its value p periods earlier, relative to 1 + max |y|, over the
last 2p samples), the result ``saturates``, with ``cycle`` = p and ``mean`` the time mean of
the component over the cycle (``mean_v1`` that of the forward speed v1 in the form's
units, where the form defines it), from one more run of p periods sampled 32 times a period.

:func:`average_growth_rate` is the mean slope ``(Z1(t0 + kT) - Z1(t0)) / (kT)`` from the
integrated flow; for delta = 0 it equals ``<g>``, whose closed form is
:func:`mean_growth_closed_form`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from sleigh.analysis.stats import linear_fit, power_law_fit, windowed_linear_fit  # noqa: F401  (API)
from sleigh.core.errors import SleighError
from sleigh.integrate import flow
from sleigh.integrate.base import ATOL, RTOL, period_of, whole_number
from sleigh.tangent.sampled import sample_flow


@dataclass
class GrowthResult:
    """Result of :func:`fit_growth`.

    ``exponent`` k and its ``interval`` / ``stderr`` (fit of ``|component| ~ tau^k``);
    ``accelerating`` and the ``reason``; ``rate`` (slope of the component against tau) with
    ``rate_interval``; ``tau`` and ``y`` the period samples (``y`` of shape (K+1, n));
    ``fit_from`` the first time in the fit window; ``component`` its name;
    ``regression_interval`` the interval of the one regression, ``window_exponents`` the
    exponents of the sub-windows, ``converged`` and ``convergence`` the drift verdict;
    ``time_name`` the law's time (tau or t); ``rate_interval`` is widened the same way to
    the slopes of the sub-windows, with ``rate_converged`` / ``rate_convergence``.
    """

    exponent: float
    interval: list
    stderr: float
    accelerating: bool
    reason: str
    rate: float
    rate_interval: list
    rate_stderr: float
    prefactor: float
    tau: np.ndarray
    y: np.ndarray
    fit_from: float
    confidence: float
    component: str
    state: tuple
    regression_interval: list = field(default_factory=list)
    window_exponents: list = field(default_factory=list)
    converged: bool = False
    convergence: str = ""
    time_name: str = "tau"
    rate_converged: bool = False
    rate_convergence: str = ""
    saturates: bool = False
    cycle: int = 0
    mean: float = float("nan")
    mean_v1: float = float("nan")

    def summary(self) -> dict:
        return {"exponent": self.exponent, "interval": self.interval, "stderr": self.stderr,
                "regression_interval": self.regression_interval,
                "window_exponents": self.window_exponents, "converged": bool(self.converged),
                "convergence": self.convergence, "time": self.time_name,
                "rate_converged": bool(self.rate_converged),
                "rate_convergence": self.rate_convergence,
                "accelerating": bool(self.accelerating), "reason": self.reason,
                "rate": self.rate, "rate_interval": self.rate_interval,
                "rate_stderr": self.rate_stderr, "prefactor": self.prefactor,
                "component": self.component, "confidence": self.confidence,
                "saturates": bool(self.saturates), "cycle": self.cycle,
                "mean": self.mean, "mean_v1": self.mean_v1,
                "fit_from": self.fit_from, "tau_end": float(self.tau[-1]),
                "final_state": dict(zip(self.state, self.y[-1].tolist(), strict=True)),
                "samples": int(self.tau.size)}


#: relative distance of the period samples to their value p periods earlier below which the
#: orbit is on a limit cycle (the integration error of the period map is about 1e-10)
SATURATION_TOL = 1e-7
#: the longest limit cycle of the period map looked for, in periods
MAX_CYCLE = 8
#: samples a period for the time mean over the limit cycle
CYCLE_SAMPLES = 32
#: the exponents k of the growth laws the fit tells apart: bounded or saturating (0), the
#: averaged law without friction tau^(1/3) (docs/rotors.md), tau^(1/2), linear growth
#: (delta = 0, eq1713 (3.8)) and tau^2
REGIME_EXPONENTS = ((0.0, "0 (bounded)"), (1 / 3, "1/3"), (0.5, "1/2"), (1.0, "1 (linear)"),
                    (2.0, "2"))


def resolved(interval, min_exponent: float) -> str:
    """Empty when the interval of k tells the regimes apart: it lies on one side of
    ``min_exponent`` (bounded against accelerating) and holds at most one of
    :data:`REGIME_EXPONENTS` (the nearest; its neighbours excluded). Otherwise what it
    cannot tell apart, in words."""
    lo, hi = (float(v) for v in interval)
    if not (np.isfinite(lo) and np.isfinite(hi)):
        return "is not finite"
    inside = [name for k, name in REGIME_EXPONENTS if lo <= k <= hi]
    why = [", ".join(inside)] if len(inside) > 1 else []
    if lo <= min_exponent <= hi:
        why.append(f"the min exponent {min_exponent:g}")
    return f"holds {' and '.join(why)}" if why else ""


def _resolution_verdict(pw: dict, min_exponent: float, confidence: float):
    """(converged, convergence) of the exponent: the windows agree (stats) *and* the
    interval is narrow enough to tell the growth laws apart (:func:`resolved`)."""
    if not pw["converged"]:
        return False, pw["convergence"]
    why = resolved(pw["interval"], min_exponent)
    if not why:
        return True, pw["convergence"]
    lo, hi = pw["interval"]
    return False, (f"not converged: the {100 * confidence:g}% interval [{lo:.4g}, {hi:.4g}] "
                   f"of k {why}: too wide to tell the growth laws apart (its windows agree "
                   "only within it); raise --periods (a longer run narrows it)")


def cycle_length(Y, *, tol: float = SATURATION_TOL, max_cycle: int = MAX_CYCLE) -> int:
    """The least p <= ``max_cycle`` such that the last 2p period samples ``Y`` (K+1, n)
    each lie within ``tol * (1 + max|y|)`` of the sample p periods earlier; 0 if none."""
    Y = np.asarray(Y, dtype=float)
    if not np.all(np.isfinite(Y[-1])):
        return 0
    scale = tol * (1.0 + float(np.max(np.abs(Y[-1]))))
    for p in range(1, max_cycle + 1):
        if Y.shape[0] < 3 * p + 1:
            break
        now, before = Y[-2 * p:], Y[-3 * p:-p]
        if np.all(np.abs(now - before) <= scale):
            return p
    return 0


def fit_growth(system, y0, *, periods: int = 200, t0: float = 0.0, fit_fraction: float = 0.5,
               confidence: float = 0.95, min_exponent: float = 0.1, component: int | str = 0,
               windows: int = 4, period=None, rtol=RTOL, atol=ATOL, method="rk8",
               steps_per_period: int | None = None, progress=None) -> GrowthResult:
    """Integrate from ``y0`` at ``t0`` for ``periods`` periods and fit the growth law of
    ``component`` (index or name, default the first state variable, Z1) on the last
    ``fit_fraction`` of the period samples, and on ``windows`` sub-windows of them for the
    drift of the exponent. One parameter set (no batch).

    ``method``: ``"rk8"`` (fixed steps, compiled where possible, ``steps_per_period``
    default :data:`sleigh.tangent.sampled.STEPS_PER_PERIOD`) or an adaptive one
    (``"DOP853"``, ``"Radau"``, ``"cvodes"``, ... with ``rtol``/``atol``)."""
    if system.batch_shape:
        raise SleighError("fit_growth works on one parameter set; loop over the batch")

    periods = whole_number(periods, "periods")
    windows = whole_number(windows, "windows")
    if not 0 < fit_fraction <= 1:
        raise SleighError(f"fit_fraction: expected a number in (0, 1], got {fit_fraction}")
    if isinstance(component, str):
        if component not in system.state:
            raise SleighError(f"component {component!r}: expected one of "
                              f"{', '.join(system.state)}")
        component = system.state.index(component)
    T = period_of(system, period)
    y0 = np.asarray(y0, dtype=float)
    rows, _, _ = flow.broadcast_states(system, y0)
    if rows.shape[0] != 1:
        raise SleighError("fit_growth takes one initial state")
    smp = sample_flow(system, rows, periods=periods, T=T, t0=t0, method=method,
                      steps_per_period=steps_per_period, rtol=rtol, atol=atol,
                      progress=progress)
    if smp.failed[0]:
        k = max(int(smp.fail_sample[0]) - 1, 0)
        raise SleighError(f"integration failed near tau = {smp.tau[k]:g}: "
                          f"{smp.messages.get(0, '')}; try --method LSODA or fewer periods")
    tau = smp.tau
    Y = smp.y[:, 0]
    n_fit = max(int(round(fit_fraction * (periods + 1))), 3)
    if n_fit > periods + 1:
        raise SleighError(f"periods: need at least 2 periods to fit, got {periods}")
    sel = slice(periods + 1 - n_fit, None)
    pw = power_law_fit(tau[sel], Y[sel, component], confidence=confidence,
                       min_exponent=min_exponent, windows=windows, time_name=system.time)
    pw["converged"], pw["convergence"] = _resolution_verdict(pw, min_exponent, confidence)
    lin = windowed_linear_fit(tau[sel], Y[sel, component], confidence=confidence,
                              windows=windows, what="slope")
    cycle = 0 if pw["accelerating"] else cycle_length(Y)
    mean = mean_v1 = float("nan")
    reason = pw["reason"]
    if cycle:
        cyc = sample_flow(system, Y[-1][None, :], periods=cycle, T=T, t0=float(tau[-1]),
                          samples_per_period=CYCLE_SAMPLES, method=method,
                          steps_per_period=steps_per_period, rtol=rtol, atol=atol)
        ys, ts = cyc.y[:-1, 0], cyc.tau[:-1]
        mean = float(np.mean(ys[:, component]))     # equal spacing over whole periods
        vel = np.asarray(system.velocities(ts, ys))    # (samples, 2): v1, omega; or omega
        if vel.ndim == 2 and vel.shape[-1] == 2:
            mean_v1 = float(np.mean(vel[:, 0]))
        speed = f", mean v1 = {mean_v1:.6g}" if np.isfinite(mean_v1) else ""
        reason = (f"saturates: a limit cycle of the period map (period {cycle}), mean "
                  f"{system.state[component]} = {mean:.6g} over the cycle{speed}")
    return GrowthResult(exponent=pw["exponent"], interval=pw["interval"], stderr=pw["stderr"],
                        accelerating=pw["accelerating"], reason=reason,
                        rate=lin["slope"], rate_interval=lin["interval"],
                        rate_stderr=lin["stderr"], prefactor=pw["prefactor"], tau=tau, y=Y,
                        fit_from=float(tau[sel][0]), confidence=confidence,
                        component=system.state[component], state=system.state,
                        regression_interval=pw["regression_interval"],
                        window_exponents=pw["window_exponents"], converged=pw["converged"],
                        convergence=pw["convergence"], time_name=system.time,
                        rate_converged=lin["converged"], rate_convergence=lin["convergence"],
                        saturates=bool(cycle), cycle=cycle, mean=mean, mean_v1=mean_v1)


def average_growth_rate(system, y0, *, t0: float = 0.0, periods: int = 1, component: int = 0,
                        period=None, rtol=RTOL, atol=ATOL):
    """Mean slope ``(Z1(t0 + kT) - Z1(t0)) / (kT)`` of the integrated flow over ``k =
    periods`` periods; vectorised over states ``(..., n)`` and parameter batches.

    For delta = 0 it is ``<g>`` of eq1713 (3.8) whatever the state (Z2 = C0 is then a first
    integral and Z1 - <g> tau is periodic).
    """
    from sleigh.analysis.poincare import period_map

    periods = whole_number(periods, "periods")
    T = period_of(system, period)
    rows, _, shape = flow.broadcast_states(system, y0)
    img = period_map(system, np.broadcast_to(y0, shape + (system.dimension,)), t0=t0,
                     k=periods, period=period, rtol=rtol, atol=atol)
    start = rows.reshape(shape + (system.dimension,))
    rate = (img[..., component] - start[..., component]) / (periods * T)
    return float(rate) if np.ndim(rate) == 0 else rate


def mean_growth_closed_form(alpha, mu, J):
    """``<g> = -(alpha mu^2 / (J B^2)) (sqrt(1 + B^2) - 1)``, ``B^2 = mu (1 - mu) / J``
    (eq1713 (3.8)); for mu (1 - mu) = 0 the limit ``-alpha mu^2 / (2 J)``."""
    alpha, mu, J = (np.asarray(v, dtype=float) for v in (alpha, mu, J))
    B2 = mu * (1 - mu) / J
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.where(B2 != 0, (np.sqrt(1 + B2) - 1) / np.where(B2 != 0, B2, 1), 0.5)
    g = -alpha * mu ** 2 / J * ratio
    return float(g) if g.ndim == 0 else g
