"""The stroboscopic (Poincaré) map over the excitation period, its periodic points and a
classification of orbits.

The map ``P_{t0}: y(t0) -> y(t0 + T)`` of a periodically excited law (``T = system.period``,
``2*pi`` in the dimensionless form) is computed by integrating the generated right-hand
side; many initial points (and batched parameters) are advanced together.

Periodic points of period ``k`` solve ``P^k(y) = y``. They are found by Newton's method on
``F(y) = P^k(y) - y`` whose derivative ``M - I`` comes from the variational equations
``dV/dtau = Df(tau, y) V``, ``V(t0) = I``; ``M = V(t0 + kT)`` is the monodromy matrix and its
eigenvalues are the multipliers. By Liouville's formula ``det M = exp(int div f dtau)``.

Classification (:func:`classify`) of the forward orbit of each initial point, in this order:

``"escape"``
    the state left the ball ``|y| < threshold``, the integration failed (blow-up, NaN), or
    the norms of the iterates grow as a power of time with a significantly positive
    exponent in every sub-window (:func:`sleigh.analysis.stats.power_law_fit` on the second
    half of the run, the same test as ``sleigh growth``); the paper's acceleration regime.
``"periodic"``
    the iterates return, within ``tol``, to a point after ``p <= max_period`` periods over the
    last quarter of the run; or the largest Lyapunov exponent of the map is significantly
    negative (the orbit is attracted to a periodic orbit whose period is longer than
    ``max_period`` or that it has not reached yet; ``period`` is then None).
``"chaotic"``
    the largest Lyapunov exponent is significantly positive.
``"quasi-periodic"``
    bounded, not periodic, and the exponent is compatible with zero (an invariant curve).
``"unresolved"``
    the exponent is neither significantly positive (or negative) nor compatible with zero,
    or its block means drift: the run is too short to tell; run longer.

The largest Lyapunov exponent (per unit of the law's time) is estimated from one tangent
vector advanced with the variational equations and renormalised every period, after the
transient: ``lambda = sum(log|v_k|) / (K T)``. Its standard error ``se`` comes from batch
means (``blocks`` consecutive blocks of the K periods) so that the correlation of successive
periods is accounted for, and the block means are tested for a drift
(:func:`sleigh.analysis.stats.drift_test`, 99%). The thresholds are multiples of ``se``,
with Student quantiles of ``blocks - 1`` degrees of freedom: "significantly positive" is
``lambda > z se`` with ``z = t_{confidence}`` (one-sided; 4.30 for the default 0.999 and 10
blocks), "compatible with zero" is ``|lambda| <= z0 se`` with ``z0 = t_{0.975}`` (2.26: zero
is inside the 95% interval). Between the two, or when the block means drift, the orbit is
"unresolved". ``min_exponent`` (default 0) can add an absolute floor to the first test.
On an invariant curve the block sums telescope, so ``lambda`` is ``O(1/K)`` while the
spread of the block means is ``O(blocks/K)``: the t-ratio stays of order one there, whereas on a
chaotic orbit it grows like ``sqrt(K)``. The paper's strange attractor (alpha=0.5, delta=0.3,
mu=0.64, J=0.25, y0=(0, 0.3)) gives lambda ~ 0.11 (paper: 0.11), the quasi-periodic orbit of
fig50 ~ 1e-4 and its chaotic orbit ~ 0.03.

Limits of a finite run: an orbit creeping towards a weakly stable point looks like an
invariant curve. Orbits left "quasi-periodic" are therefore checked by Newton's method for a
stable point of period 1 or 2 near their last iterate that they are approaching; if found,
they are "periodic". The orbit of fig55 (alpha=0.95, delta=0.3, mu=0.1, J=0.25, y0=(0, 1))
approaches the stable fixed point (0.768, 0.0377), multipliers 0.9936 and 0.0071, along a
slow curve whose residual ``|P(y) - y|`` decreases *away* from the point; Newton cannot
reach it from the early iterates. Over runs of a few hundred periods its exponent
(~ 1e-4, many standard errors from zero) drifts, so it is "unresolved", not chaotic; it
settles after ~3000 periods.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from sleigh.analysis.stats import block_stderr, drift_test, late_exceeds_early, power_law_fit, t_quantile
from sleigh.core.errors import SleighError
from sleigh.integrate import flow
from sleigh.integrate.base import ATOL, RTOL, period_of, whole_number
from sleigh.tangent import variational
from sleigh.tangent.sampled import sample_flow

CLASSES = ("escape", "periodic", "quasi-periodic", "chaotic", "unresolved")
FATES = ("escaped", "escaping", "failed", "bounded", "unknown")


# ---------------------------------------------------------------------- the map
@dataclass
class MapOrbits:
    """Iterates of the stroboscopic map.

    ``points`` has shape ``(K + 1, *shape, n)``: the state at ``t0 + (transient + j) T``,
    j = 0..K (NaN after an escape or a failed integration). ``escaped`` / ``failed`` and
    ``escape_period`` (the iterate index from the start, -1 if none) have shape ``shape``.
    """

    t0: float
    period: float
    transient: int
    points: np.ndarray
    escaped: np.ndarray
    failed: np.ndarray
    escape_period: np.ndarray
    state: tuple

    @property
    def times(self) -> np.ndarray:
        k = self.transient + np.arange(self.points.shape[0])
        return self.t0 + k * self.period


def period_map(system, y, *, t0: float = 0.0, k: int = 1, period=None, rtol=RTOL,
               atol=ATOL, method="rk8", steps_per_period=None) -> np.ndarray:
    """``P^k(y)`` for states ``y`` of shape ``(..., n)``; ``k < 0`` iterates backwards.
    ``method``: ``"rk8"`` (fixed steps, compiled where possible) or an adaptive one."""
    T = period_of(system, period)
    rows, p, shape = flow.broadcast_states(system, y)
    step = 1 if k >= 0 else -1
    smp = sample_flow(system, rows, periods=abs(int(k)), T=step * T, p=p, t0=t0,
                      method=method, steps_per_period=steps_per_period, rtol=rtol, atol=atol)
    return smp.y[-1].reshape(shape + (system.dimension,))


def stroboscopic_map(system, y0, *, periods: int, t0: float = 0.0, transient: int = 0,
                     threshold: float = 1e3, period=None, rtol=RTOL, atol=ATOL,
                     method="rk8", steps_per_period=None, progress=None) -> MapOrbits:
    """Orbits of the stroboscopic map from ``y0`` (shape ``(..., n)``, broadcast against the
    parameter batch): ``periods`` iterates after ``transient`` ones.

    An orbit escapes when its norm exceeds ``threshold``; its later iterates are NaN.
    ``method``: ``"rk8"`` (fixed steps, compiled where possible; ``steps_per_period``) or an
    adaptive one (``"DOP853"``, ``"Radau"``, ``"cvodes"``, ...).
    ``progress(done, total)`` is called as periods are done.
    """
    periods, transient = whole_number(periods, "periods"), whole_number(transient, "transient", zero=True)
    T = period_of(system, period)
    rows, p, shape = flow.broadcast_states(system, y0)
    m, n = rows.shape
    total = transient + periods
    smp = sample_flow(system, rows, periods=total, T=T, p=p, t0=t0, method=method,
                      steps_per_period=steps_per_period, rtol=rtol, atol=atol,
                      progress=progress)
    pts, esc_at, escaped, failed = _escapes(smp, threshold)
    pts = pts[transient:]
    return MapOrbits(t0=float(t0), period=T, transient=transient,
                     points=pts.reshape((periods + 1,) + shape + (n,)),
                     escaped=escaped.reshape(shape), failed=failed.reshape(shape),
                     escape_period=esc_at.reshape(shape), state=system.state)


def orbit_fates(orbits: MapOrbits, *, confidence: float = 0.99, min_exponent: float = 0.1,
                time_name: str = "tau") -> tuple[np.ndarray, np.ndarray]:
    """What became of each orbit of :func:`stroboscopic_map`: ``(fate, reason)``, arrays of
    strings of shape ``shape``, the fate one of :data:`FATES`.

    ``"failed"`` the integration failed; ``"escaped"`` the state left the ball of the
    threshold; ``"escaping"`` it stayed inside, but its norm grows: the trend test of
    ``sleigh growth`` (:func:`sleigh.analysis.stats.power_law_fit`) on the second half of the
    iterates finds ``|y| ~ tau^k`` with k above ``min_exponent`` in every sub-window, one
    sign, and late values beyond the early ones; ``"bounded"`` none of these;
    ``"unknown"`` too few iterates (fewer than 24) to test for a trend.
    """
    pts = orbits.points.reshape(orbits.points.shape[0], -1, orbits.points.shape[-1])
    K, m, _ = pts.shape
    fate = np.full(m, "bounded", dtype=object)
    why = np.full(m, "", dtype=object)
    times = orbits.times
    failed, escaped = orbits.failed.reshape(-1), orbits.escaped.reshape(-1)
    at = orbits.escape_period.reshape(-1)
    late = slice(K // 2, None)
    for i in range(m):
        if failed[i]:
            fate[i], why[i] = "failed", "the integration failed"
            continue
        if escaped[i]:
            fate[i], why[i] = "escaped", f"left the threshold ball after {at[i]} periods"
            continue
        norms = np.linalg.norm(pts[late, i], axis=1)
        if K - K // 2 < 12:
            fate[i], why[i] = "unknown", f"{K} iterates: too few to test for growth"
            continue
        fit = power_law_fit(times[late], norms, confidence=confidence,
                            min_exponent=min_exponent, time_name=time_name)
        if fit["accelerating"]:
            fate[i] = "escaping"
            why[i] = (f"|y| grows like {time_name}^{fit['exponent']:.3g} (interval "
                      f"{fit['interval'][0]:.3g}..{fit['interval'][1]:.3g} over the windows)")
        else:
            why[i] = f"no growth of |y|: {fit['reason']}"
    shape = orbits.escaped.shape
    return fate.reshape(shape).astype(str), why.reshape(shape).astype(str)


def _escapes(smp, threshold):
    """Period samples with the escapes applied: ``(points, escape_period, escaped, failed)``;
    an orbit escapes at the first iterate whose norm exceeds ``threshold`` (kept; NaN after
    it); one that failed before that is ``failed`` with escape period 0."""
    pts = np.array(smp.y)
    with np.errstate(invalid="ignore"):
        big = np.linalg.norm(pts, axis=-1) > threshold
    m = pts.shape[1]
    esc_at = np.full(m, -1)
    escaped = np.zeros(m, dtype=bool)
    failed = np.zeros(m, dtype=bool)
    for i in range(m):
        hit = np.flatnonzero(big[1:, i]) + 1  # the start itself is not tested
        if hit.size and (smp.fail_sample[i] < 0 or hit[0] < smp.fail_sample[i]):
            esc_at[i], escaped[i] = hit[0], True
            pts[hit[0] + 1:, i] = np.nan
        elif smp.failed[i]:
            esc_at[i], failed[i] = 0, True
    return pts, esc_at, escaped, failed


# ---------------------------------------------------------------------- variational
def monodromy(system, y, *, t0: float = 0.0, k: int = 1, period=None, rtol=RTOL,
              atol=ATOL, method="rk8", steps_per_period=None) -> tuple[np.ndarray, np.ndarray]:
    """``(P^k(y), M)`` with ``M = dP^k/dy`` from the variational equations; shapes
    ``(..., n)`` and ``(..., n, n)``. Rows that fail to integrate are NaN. ``method``:
    ``"rk8"`` (the fixed-step period map of :mod:`sleigh.tangent`) or an explicit adaptive
    one (``"DOP853"``)."""
    T = period_of(system, period)
    rows, p, shape = flow.broadcast_states(system, y)
    n = rows.shape[1]
    yk, M = variational.monodromy(system, rows, p, t0=t0, T=T, k=int(k), method=method,
                                  steps_per_period=steps_per_period, rtol=rtol, atol=atol)
    return yk.reshape(shape + (n,)), M.reshape(shape + (n, n))


@dataclass
class PeriodicPoint:
    """A periodic point of the stroboscopic map (arrays of shape ``shape`` for batches).

    ``point`` (..., n); ``period`` k; ``multipliers`` (..., n) complex, sorted by decreasing
    modulus; ``monodromy`` (..., n, n); ``residual`` ``|P^k(y) - y|``; ``converged``;
    ``iterations``; ``stability`` one of "stable", "unstable", "saddle", "neutral" (some
    multiplier within ``neutral_tol`` of the unit circle), or "" where not converged;
    ``time_unit`` the period T of the map. A point is converged only when its residual is
    below the tolerance *and* its monodromy matrix is finite. :attr:`exponents` are the
    exact Lyapunov exponents of the periodic orbit, ``log|multiplier| / (k T)``: what a
    Lyapunov spectrum of an orbit converging onto the point tends to.
    """

    point: np.ndarray
    period: int
    multipliers: np.ndarray
    monodromy: np.ndarray
    residual: np.ndarray
    converged: np.ndarray
    iterations: np.ndarray
    stability: np.ndarray
    t0: float = 0.0
    time_unit: float = float("nan")

    @property
    def exponents(self) -> np.ndarray:
        """``log|multiplier| / (k T)`` (..., n), descending; NaN where not converged."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.log(np.abs(self.multipliers)) / (self.period * self.time_unit)

    def as_dicts(self) -> list[dict]:
        out = []
        flat = self.point.reshape(-1, self.point.shape[-1])
        mul = self.multipliers.reshape(-1, self.multipliers.shape[-1])
        lam = self.exponents.reshape(-1, self.multipliers.shape[-1])
        for i in range(flat.shape[0]):
            out.append({
                "point": flat[i], "period": self.period, "t0": self.t0,
                "converged": bool(self.converged.reshape(-1)[i]),
                "iterations": int(self.iterations.reshape(-1)[i]),
                "residual": float(self.residual.reshape(-1)[i]),
                "multipliers": {"real": mul[i].real, "imag": mul[i].imag,
                                "abs": np.abs(mul[i])},
                "stability": str(self.stability.reshape(-1)[i]),
                "exponents": lam[i],
            })
        return out


def find_periodic_point(system, guess, *, k: int = 1, t0: float = 0.0, tol: float = 1e-10,
                        maxiter: int = 30, max_step: float = 1.0, neutral_tol: float = 1e-6,
                        threshold: float = 1e3, max_distance: float = np.inf, period=None,
                        rtol=RTOL, atol=ATOL, method="rk8",
                        steps_per_period=None) -> PeriodicPoint:
    """Periodic points of period ``k`` by Newton's method from ``guess`` (shape ``(..., n)``,
    batched like every map function).

    A step solves ``(M - I) dy = -(P^k(y) - y)`` in the least-squares sense (so a degenerate
    ``M - I``, e.g. a line of fixed points, gives the minimum-norm step); steps longer than
    ``max_step`` are shortened, and a backtracking line search halves a step until the
    residual decreases (up to 10 times; a row that cannot decrease it stops, unconverged).
    Converged when ``|P^k(y) - y| <= tol * (1 + |y|)``; the multipliers are the eigenvalues of
    the monodromy matrix at the converged point. Points beyond ``threshold``, or farther than
    ``max_distance`` from their guess, are refused. ``method``: ``"rk8"`` (fixed steps,
    ``steps_per_period``) or ``"DOP853"`` for the map and its monodromy matrix.
    """
    k = whole_number(k, "k")
    T = period_of(system, period)
    rows, p, shape = flow.broadcast_states(system, guess)
    m, n = rows.shape

    def evaluate(idx, pts):
        # the rows' parameters straight to the map: a Newton step of a few rows is a small
        # call, and a sub-system per call (with_parameters) would cost as much as the step
        img, Mi = variational.monodromy(system, pts, p[idx], t0=t0, T=T, k=k, method=method,
                                        steps_per_period=steps_per_period, rtol=rtol,
                                        atol=atol)
        r = img - pts
        ri = np.linalg.norm(r, axis=1)
        far = np.linalg.norm(pts - rows[idx], axis=1) > max_distance
        ri[~np.isfinite(ri) | (np.linalg.norm(pts, axis=1) > threshold) | far] = np.inf
        return r, ri, Mi

    y = rows.copy()
    all_idx = np.arange(m)
    r, res, M = evaluate(all_idx, y)
    conv = np.zeros(m, dtype=bool)
    its = np.zeros(m, dtype=int)
    live = np.isfinite(res)
    for it in range(maxiter + 1):
        done = live & (res <= tol * (1.0 + np.linalg.norm(y, axis=1)))
        conv |= done
        live &= ~done
        idx = np.flatnonzero(live)
        if not len(idx) or it == maxiter:
            break
        its[idx] = it + 1
        dy = np.zeros((len(idx), n))
        for j, i in enumerate(idx):
            dy[j] = np.linalg.lstsq(M[i] - np.eye(n), -r[i], rcond=1e-12)[0]
        size = np.linalg.norm(dy, axis=1)
        dy *= np.minimum(1.0, max_step / np.where(size > 0, size, 1.0))[:, None]
        step = np.ones(len(idx))
        pending = np.ones(len(idx), dtype=bool)
        for _ in range(10):
            cand = np.flatnonzero(pending)
            if not len(cand):
                break
            trial = y[idx[cand]] + step[cand, None] * dy[cand]
            rt, rit, Mt = evaluate(idx[cand], trial)
            good = rit < (1.0 - 1e-4 * step[cand]) * res[idx[cand]]
            g = idx[cand[good]]
            y[g], r[g], res[g], M[g] = trial[good], rt[good], rit[good], Mt[good]
            pending[cand[good]] = False
            step[cand[~good]] *= 0.5
        live[idx[pending]] = False
    conv &= np.all(np.isfinite(M.reshape(m, -1)), axis=1)  # no multipliers, no convergence
    mult = np.full((m, n), np.nan, dtype=complex)
    stab = np.full(m, "", dtype=object)
    for i in np.flatnonzero(conv):
        ev = np.linalg.eigvals(M[i])
        ev = ev[np.argsort(-np.abs(ev), kind="stable")]
        mult[i] = ev
        a = np.abs(ev)
        if np.any(np.abs(a - 1) <= neutral_tol):
            stab[i] = "neutral"
        elif np.all(a < 1):
            stab[i] = "stable"
        elif np.all(a > 1):
            stab[i] = "unstable"
        else:
            stab[i] = "saddle"
    return PeriodicPoint(point=y.reshape(shape + (n,)), period=k,
                         multipliers=mult.reshape(shape + (n,)),
                         monodromy=M.reshape(shape + (n, n)), residual=res.reshape(shape),
                         converged=conv.reshape(shape), iterations=its.reshape(shape),
                         stability=stab.reshape(shape), t0=float(t0),
                         time_unit=float(np.ravel(period_of(system, period))[0]))


# ---------------------------------------------------------------------- classification
@dataclass
class Classification:
    """Classes of orbits (arrays of shape ``shape``).

    ``kind`` one of :data:`CLASSES`; ``period`` the period of a periodic orbit (0 where
    none or not resolved); ``lyapunov`` / ``lyapunov_stderr`` the largest exponent of the
    map per unit time and its standard error (NaN for escapes); ``reason`` a short
    explanation; ``orbits`` the map iterates (:class:`MapOrbits`); ``periodic_points`` the
    Newton-refined points with their multipliers (one dict per periodic orbit, keyed by its
    flat index) when ``refine`` is on; ``start`` the initial points (..., n) the orbits
    started from (before the transient); ``drift_t`` the t-statistic of the drift of the
    exponent's block means.
    """

    kind: np.ndarray
    period: np.ndarray
    lyapunov: np.ndarray
    lyapunov_stderr: np.ndarray
    reason: np.ndarray
    orbits: MapOrbits
    periodic_points: dict = field(default_factory=dict)
    start: np.ndarray | None = None
    drift_t: np.ndarray | None = None

    def as_dicts(self) -> list[dict]:
        out = []
        pts = self.orbits.points
        first = pts[0] if self.start is None else self.start
        start = np.asarray(first).reshape(-1, pts.shape[-1])
        for i, kind in enumerate(self.kind.reshape(-1)):
            d = {"start": start[i], "class": str(kind),
                 "period": int(self.period.reshape(-1)[i]) or None,
                 "lyapunov": float(self.lyapunov.reshape(-1)[i]),
                 "lyapunov_stderr": float(self.lyapunov_stderr.reshape(-1)[i]),
                 "reason": str(self.reason.reshape(-1)[i])}
            if self.drift_t is not None:
                d["drift_t"] = float(self.drift_t.reshape(-1)[i])
            if i in self.periodic_points:
                d["periodic_point"] = self.periodic_points[i]
            out.append(d)
        return out


def classify(system, y0, *, periods: int = 400, transient: int = 100, t0: float = 0.0,
             threshold: float = 1e3, tol: float = 1e-6, max_period: int = 16,
             blocks: int = 10, confidence: float = 0.999, min_exponent: float = 0.0,
             refine: bool = True, period=None, rtol: float = 1e-9, atol: float = 1e-11,
             method: str = "rk8", steps_per_period=None, progress=None) -> Classification:
    """Classify the forward orbits of ``y0`` (shape ``(..., n)``, batched parameters
    allowed) as escape / periodic / quasi-periodic / chaotic; see the module docstring
    for the rules and their justification.

    ``periods`` periods are measured after ``transient`` ones. Periodic orbits are refined
    by Newton's method (``refine``) to give their multipliers. ``method``: ``"rk8"``
    (fixed steps, compiled where possible) or ``"DOP853"`` (``rtol``/``atol``).
    """
    periods, transient = whole_number(periods, "periods"), whole_number(transient, "transient", zero=True)
    if periods < 4 * blocks:
        raise SleighError(f"periods: need at least {4 * blocks} measured periods "
                          f"({blocks} blocks of 4) to classify, got {periods}")
    if not 0.5 < confidence < 1:
        raise SleighError(f"confidence: expected a number in (0.5, 1), got {confidence}")
    T = period_of(system, period)
    rows, p, shape = flow.broadcast_states(system, y0)
    m, n = rows.shape
    start = np.array(rows, dtype=float)
    total = transient + periods
    walk, logs, esc_at, failed, messages = variational.tangent_walk(
        system, rows, p, t0=t0, T=T, periods=total, threshold=threshold, method=method,
        steps_per_period=steps_per_period, rtol=rtol, atol=atol, progress=progress)
    pts = walk[transient:]
    logs = logs[transient:]
    orbits = MapOrbits(t0=float(t0), period=T, transient=transient,
                       points=pts.reshape((periods + 1,) + shape + (n,)),
                       escaped=(esc_at > 0).reshape(shape), failed=failed.reshape(shape),
                       escape_period=np.where(failed & (esc_at < 0), 0, esc_at).reshape(shape),
                       state=system.state)

    kind = np.full(m, "", dtype=object)
    reason = np.full(m, "", dtype=object)
    per = np.zeros(m, dtype=int)
    lam = np.full(m, np.nan)
    lse = np.full(m, np.nan)
    tq = t_quantile(confidence, blocks - 1)
    t0q = t_quantile(0.975, blocks - 1)
    times = t0 + (transient + np.arange(periods + 1)) * T
    tname = system.time
    # the statistics of every row at once (each row's series contiguous, so each reduction
    # is the one a single series gets); the verdicts below are per row
    qs = return_periods(pts, tol, max_period)
    L = np.ascontiguousarray(np.asarray(logs, dtype=float).T) / T  # (m, periods)
    lam[:] = L.mean(axis=1)
    cuts = np.cumsum([0] + [len(b) for b in np.array_split(np.arange(L.shape[1]), blocks)])
    means = np.column_stack([L[:, a:b].mean(axis=1) for a, b in zip(cuts[:-1], cuts[1:],
                                                                     strict=True)])
    lse[:] = block_stderr(means, axis=1)
    drifts = drift_test(means, axis=1)
    dt = np.array(drifts["t"], dtype=float)
    gone = failed | (esc_at > 0)  # no statistics for an orbit that failed or escaped
    lam[gone], lse[gone], dt[gone] = np.nan, np.nan, np.nan
    # |y| over the second half, and the rows whose growth needs a power-law fit: where the
    # late values do not exceed the early ones (or the samples start at t = 0) the fit
    # cannot say accelerating (stats.late_exceeds_early, its own last condition)
    late = slice(periods // 2, None)
    norms = np.ascontiguousarray(np.linalg.norm(pts[late], axis=-1).T)  # (m, samples)
    may_grow = ((~np.all(np.isfinite(norms), axis=1) | late_exceeds_early(norms))
                & (times[late][0] > 0))
    verdicts = exponent_verdicts(lam, lse, drifts, tq=tq, t0q=t0q, min_exponent=min_exponent,
                                 max_period=max_period)
    for i in range(m):
        if failed[i]:
            kind[i], reason[i] = "escape", f"integration failed: {messages.get(i, '')}"
            continue
        if esc_at[i] > 0:
            kind[i], reason[i] = "escape", f"|y| > {threshold:g} after {esc_at[i]} periods"
            continue
        q = int(qs[i])
        if q:
            kind[i], per[i] = "periodic", q
            reason[i] = f"returns within {tol:g} after {q} period(s)"
            continue
        if may_grow[i]:
            fit = power_law_fit(times[late], norms[i], confidence=0.99, time_name=tname)
            if fit["accelerating"]:
                kind[i] = "escape"
                reason[i] = (f"|y| grows like {tname}^{fit['exponent']:.3g} "
                             f"(interval {fit['interval'][0]:.3g}..{fit['interval'][1]:.3g} "
                             "over the windows)")
                continue
        kind[i], reason[i] = verdicts[0][i], verdicts[1][i]

    found = {}
    # a slow approach to a weakly stable periodic point (multiplier close to 1) looks like an
    # invariant curve over a finite run: look for a stable point of period 1 or 2 that the
    # orbit is approaching
    sub = _batched(system, p)
    for q in (1, 2):
        idx = np.flatnonzero((kind == "quasi-periodic") | (kind == "unresolved")
                             | ((kind == "periodic") & (per == 0)))
        if not len(idx) or q > max_period:
            break
        pp = find_periodic_point(sub(idx), pts[-1, idx], k=q, t0=t0, period=period,
                                 max_step=0.25, tol=max(1e-10, 1e-3 * tol), maxiter=12,
                                 max_distance=1.0, threshold=threshold, rtol=rtol, atol=atol,
                                 method=method, steps_per_period=steps_per_period)
        for j, d in zip(idx, pp.as_dicts(), strict=True):
            if not (d["converged"] and d["stability"] == "stable"):
                continue
            orbit = pts[:, j]
            dist = np.linalg.norm(orbit - d["point"], axis=1)
            K = len(dist)
            if not (dist[-1] < 0.9 * dist[K // 2] and dist[-1] <= np.min(dist[K // 2:]) * 1.0001):
                continue
            kind[j], per[j] = "periodic", q
            mods = ", ".join(f"{a:.4g}" for a in d["multipliers"]["abs"])
            reason[j] = (f"approaching a stable point of period {q} (distance {dist[-1]:.2g}, "
                         f"|multipliers| {mods})")
            found[int(j)] = d
    if refine:
        for q in sorted(set(per[per > 0])):
            idx = np.array([j for j in np.flatnonzero(per == q) if int(j) not in found])
            if not len(idx):
                continue
            guess = pts[-1, idx]
            pp = find_periodic_point(sub(idx), guess, k=int(q), t0=t0, period=period,
                                     tol=max(1e-10, 1e-3 * tol), method=method, steps_per_period=steps_per_period)
            for j, d in zip(idx, pp.as_dicts(), strict=True):
                found[int(j)] = d
    return Classification(kind=kind.reshape(shape).astype(str), period=per.reshape(shape),
                          lyapunov=lam.reshape(shape), lyapunov_stderr=lse.reshape(shape),
                          reason=reason.reshape(shape).astype(str), orbits=orbits,
                          periodic_points=found, start=start.reshape(shape + (n,)),
                          drift_t=dt.reshape(shape))



def exponent_verdict(lam: float, se: float, drift: dict, *, tq: float, t0q: float,
                     min_exponent: float = 0.0, max_period: int = 16,
                     resolution: float = 0.0) -> tuple[str, str]:
    """The class of a bounded orbit that does not return to a point, from its largest
    exponent ``lam``, its standard error ``se`` and the drift test of its block means
    (:func:`sleigh.analysis.stats.drift_test` of one series): ``(kind, reason)``, kind one of
    ``"unresolved"`` (drifting, or between the two thresholds), ``"chaotic"`` (``lam > tq
    se`` and above ``min_exponent``), ``"periodic"`` (``lam < -tq se``: attracted to a
    periodic orbit of period above ``max_period`` or not reached yet) and
    ``"quasi-periodic"`` (``|lam| <= t0q se``). The rules of the module docstring; the
    classification and the parameter chart both use them. ``resolution`` (default 0): the
    chart sets it to ``log(T)/T`` for a run of length ``T``. A tangent vector growing
    linearly in time, the shear along a family of invariant curves, gives a finite-time
    exponent of that size, which tends to 0 and drifts, with block means so smooth that the
    drift test fires. So an exponent of at most ``resolution`` whose block means move by at
    most ``resolution`` is ``"quasi-periodic"`` even where the drift test fires; a larger
    drift (an orbit creeping onto a weakly attracting point) stays ``"unresolved"``.
    """
    kinds, reasons = exponent_verdicts(
        np.array([lam], dtype=float), np.array([se], dtype=float),
        {k: np.array([v]) for k, v in drift.items()}, tq=tq, t0q=t0q,
        min_exponent=min_exponent, max_period=max_period, resolution=resolution)
    return str(kinds[0]), reasons[0]


_VERDICTS = ("quasi-periodic", "unresolved", "chaotic", "periodic", "quasi-periodic",
             "unresolved")


def exponent_verdicts(lam, se, drift: dict, *, tq: float, t0q: float, min_exponent=0.0,
                      max_period: int = 16, resolution=0.0) -> tuple[np.ndarray, list]:
    """:func:`exponent_verdict` of many orbits at once: ``lam``, ``se`` arrays (m,), ``drift``
    the batched :func:`sleigh.analysis.stats.drift_test` (arrays (m,)), ``min_exponent`` and
    ``resolution`` numbers or arrays (m,). Returns the kinds (an array of m strings) and the
    m reasons; the rules are decided on the arrays, only the reasons are written per orbit."""
    lam = np.asarray(lam, dtype=float)
    se = np.asarray(se, dtype=float)
    m = lam.shape[0]
    res = np.broadcast_to(np.asarray(resolution, dtype=float), (m,))
    low = np.broadcast_to(np.asarray(min_exponent, dtype=float), (m,))
    first = np.asarray(drift["first"], dtype=float)
    last = np.asarray(drift["last"], dtype=float)
    drifting = np.asarray(drift["drifting"], dtype=bool)
    t = np.asarray(drift["t"], dtype=float)
    thr = np.broadcast_to(np.asarray(drift["threshold"], dtype=float), (m,))
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(se > 0, lam / np.where(se > 0, se, 1.0),
                         np.where(lam == 0, 0.0, np.inf * lam))
        small = np.abs(lam) <= res
        still = np.abs(last - first) <= res
        steady = ~drifting
        chaotic = steady & (ratio > tq) & (lam > low)
        periodic = steady & ~chaotic & (ratio < -tq)
        zero = np.abs(ratio) <= t0q
        rule = np.select([drifting & small & still, drifting, chaotic, periodic,
                          zero | small], [0, 1, 2, 3, 4], 5)
    kinds = np.array(_VERDICTS, dtype=object)[rule]
    reasons = []
    for i in range(m):
        r = int(rule[i])
        est = f"largest exponent {float(lam[i]):.3g} +- {float(se[i]):.2g}"
        if r == 0:
            why = (f"bounded, not periodic, {est}: within the resolution {float(res[i]):.2g} "
                   "of the run (log T / T)")
        elif r == 1:
            why = (f"{est}, but its block means drift from {float(first[i]):.3g} to "
                   f"{float(last[i]):.3g} (t = {float(t[i]):.3g}, |t| > {float(thr[i]):.3g}): "
                   "not converged, run longer")
        elif r == 2:
            why = f"{est} > {tq:.3g} standard errors"
        elif r == 3:
            why = (f"{est} < -{tq:.3g} standard errors: attracted to a periodic orbit of "
                   f"period > {max_period} or not yet reached")
        elif r == 4:
            within = (f"within {t0q:.3g} standard errors" if zero[i]
                      else f"within the resolution {float(res[i]):.2g} of the run (log T / T)")
            why = f"bounded, not periodic, {est}: compatible with 0 ({within})"
        else:
            why = (f"{est} ({float(ratio[i]):.3g} standard errors): neither compatible with 0 "
                   f"(<= {t0q:.3g}) nor significant (> {tq:.3g}); not converged, run longer")
        reasons.append(why)
    return kinds, reasons


def return_periods(orbits: np.ndarray, tol: float, max_period: int) -> np.ndarray:
    """For each of the m orbits of ``orbits`` (shape ``(K, m, n)``: K points of m orbits), the
    smallest p <= max_period with |y_{j+p} - y_j| <= tol (1 + |y_j|) over the last quarter of
    the orbit (at least 2p + 1 points), else 0: an int array of m."""
    K, m = orbits.shape[:2]
    out = np.zeros(m, dtype=int)
    left = np.ones(m, dtype=bool)
    window = max(K // 4, 2)
    for q in range(1, max_period + 1):
        w = max(window, 2 * q + 1)
        if w + q > K or not left.any():
            break
        rows = np.flatnonzero(left)
        a, b = orbits[K - w - q:K - q, rows], orbits[K - w:, rows]
        d = np.linalg.norm(b - a, axis=-1) / (1.0 + np.linalg.norm(a, axis=-1))
        hit = np.all(d <= tol, axis=0)
        out[rows[hit]] = q
        left[rows[hit]] = False
    return out


class _batched:
    """Sub-systems of the rows ``idx`` of a stacked parameter array."""

    def __init__(self, system, p):
        self.system, self.p = system, p

    def __call__(self, idx):
        s = self.system
        vals = {name: self.p[idx, j] for j, name in enumerate(s.parameters)}
        return s.with_parameters(**vals)
