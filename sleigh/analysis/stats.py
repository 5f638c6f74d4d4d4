"""The fits and error bars of the analyses, in one place: Student-t intervals, the
least-squares line and the power-law fit of :mod:`sleigh.analysis.growth` (widened to cover
the drift of the local exponent over sub-windows), the standard error of a mean from block
estimates (Lyapunov exponents, the classification's local exponents) and the test of those
block estimates for a drift (:func:`drift_test`). See docs/architecture.md.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from scipy import stats

from sleigh.core.errors import SleighError


@lru_cache(maxsize=1024)
def t_quantile(q: float, dof: int) -> float:
    """The ``q`` quantile of Student's t distribution with ``dof`` degrees of freedom."""
    return float(stats.t.ppf(q, dof))


def block_sizes(n: int, blocks: int) -> list[int]:
    """The lengths of ``blocks`` consecutive blocks of ``n`` items, as even as they can be
    (the first ``n % blocks`` one longer), as ``numpy.array_split`` would cut them, without
    making an array of ``n`` indices (a run of 10**9 periods needs none)."""
    q, r = divmod(int(n), int(blocks))
    return [q + 1] * r + [q] * (int(blocks) - r)


def drift_row(drift: dict, i) -> dict:
    """The :func:`drift_test` of series ``i`` of a batch, as the test of that one series
    alone gives it (its arrays as Python scalars)."""
    return {k: (v[i].item() if isinstance(v, np.ndarray) else v) for k, v in drift.items()}


def block_stderr(estimates, axis: int = -1) -> np.ndarray:
    """Standard error of the mean of block estimates along ``axis``: their standard
    deviation (ddof 1) over ``sqrt(blocks)`` (blocks much longer than the correlation time
    are nearly independent)."""
    est = _blocks_first(estimates, axis)
    K = est.shape[0]
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = sum_over_blocks(est) / K
        ss = sum_over_blocks(est, lambda e, k: np.square(e - mean))
        return np.sqrt(ss / (K - 1)) / np.sqrt(K)


def _blocks_first(estimates, axis: int) -> np.ndarray:
    """The block estimates with the blocks as the leading axis, contiguous: the sums over
    the blocks are then whole-row adds (a batch of 10**4 series of 10 blocks: some 10 times
    faster than reducing a short last axis row by row, docs/performance.md)."""
    return np.ascontiguousarray(np.moveaxis(np.asarray(estimates, dtype=float), axis, 0))


def sum_over_blocks(est: np.ndarray, term=None) -> np.ndarray:
    """``sum_k term(est[k], k)`` (default ``est[k]``) over the leading axis, one block after
    another: a series alone and a row of a batch get the same bits (numpy would sum a lone
    series pairwise, a batch's rows in order), and no temporary is larger than one block of
    the batch."""
    total = np.zeros(est.shape[1:])
    for k in range(est.shape[0]):
        total += est[k] if term is None else term(est[k], k)
    return total[()]  # a lone series: a scalar, as numpy's reductions give


@lru_cache(maxsize=1024)
def _interval(confidence: float, dof: int) -> float:
    if not 0 < confidence < 1:
        raise SleighError(f"confidence: expected a number in (0, 1), got {confidence}")
    return float(stats.t.ppf(0.5 + confidence / 2, dof)) if dof > 0 else math.inf


def linear_fit(x, y, *, confidence: float = 0.95) -> dict:
    """Least-squares line ``y = a + b x``: slope, intercept, standard error of the slope and
    its Student-t interval at ``confidence``."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    n = x.size
    if n < 3:
        raise SleighError(f"a fit needs at least 3 samples, got {n}")
    xm, ym = x.mean(), y.mean()
    sxx = np.sum((x - xm) ** 2)
    if sxx == 0:
        raise SleighError("a fit needs samples at more than one time")
    b = np.sum((x - xm) * (y - ym)) / sxx
    a = ym - b * xm
    resid = y - (a + b * x)
    s2 = np.sum(resid ** 2) / (n - 2)
    se = math.sqrt(s2 / sxx)
    h = _interval(confidence, n - 2) * se
    return {"slope": float(b), "intercept": float(a), "stderr": se,
            "interval": [float(b - h), float(b + h)], "n": int(n)}


WINDOWS = 4  # sub-windows of a power-law fit whose exponents must agree with the whole
DRIFT_Z = 3.0  # first and last sub-window exponents differ by more than this many errors
K_RESOLUTION = 1e-6  # a smaller drift of k is below the printed precision (and the integrator's)


def windowed_linear_fit(x, y, *, confidence: float = 0.95, windows: int = WINDOWS,
                        what: str = "slope") -> dict:
    """:func:`linear_fit` on the whole sample and on ``windows`` consecutive sub-windows
    (when there are at least 3 samples per window): ``interval`` is the regression interval
    widened to cover the sub-window slopes (``regression_interval`` the narrow one,
    ``window_slopes`` the slopes); ``converged`` unless the first and last sub-window slopes
    differ by more than ``DRIFT_Z`` combined standard errors and by more than
    ``K_RESOLUTION * max(1, |slope|)``; ``convergence`` is one line saying which, calling the
    slope ``what``."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    fit = linear_fit(x, y, confidence=confidence)
    lo, hi = fit["interval"]
    local, errs = [], []
    if windows >= 2 and x.size >= 3 * windows:
        for idx in np.array_split(np.arange(x.size), windows):
            w = linear_fit(x[idx], y[idx], confidence=confidence)
            local.append(w["slope"])
            errs.append(w["stderr"])
    converged = False
    if local:
        lo, hi = min(lo, *local), max(hi, *local)
        diff = local[-1] - local[0]
        scale = math.hypot(errs[0], errs[-1])
        if (abs(diff) > DRIFT_Z * scale
                and abs(diff) > K_RESOLUTION * max(1.0, abs(fit["slope"]))):
            convergence = (f"not converged: the {what} drifts from {local[0]:.4g} to "
                           f"{local[-1]:.4g} over {windows} windows "
                           f"({abs(diff) / scale if scale else math.inf:.3g} standard errors);"
                           " the interval covers the drift, run longer")
        else:
            converged = True
            convergence = (f"converged: the {what}s of {windows} windows agree "
                           f"({min(local):.4g}..{max(local):.4g})")
    else:
        convergence = f"drift of the {what} not tested (fewer than {3 * windows} samples)"
    return dict(fit, interval=[float(lo), float(hi)], regression_interval=fit["interval"],
                window_slopes=[float(v) for v in local], converged=converged,
                convergence=convergence)


def power_law_fit(tau, values, *, confidence: float = 0.95, min_exponent: float = 0.1,
                  windows: int = WINDOWS, time_name: str = "tau") -> dict:
    """Fit ``|values| ~ C tau^k`` on samples with ``tau > 0`` and decide ``accelerating``.

    The exponent is the slope of ``log|values|`` on ``log tau`` (least squares) with its
    Student-t interval at ``confidence``. That interval only measures the residuals about
    one line; a local exponent that drifts with the window is a different, usually larger,
    error. So ``k`` is also fitted on ``windows`` consecutive sub-windows of the samples
    (``window_exponents``), and the reported ``interval`` is the regression interval widened
    to cover them (``regression_interval`` keeps the narrow one). The local exponent has
    ``converged`` unless the first and last sub-window exponents differ by more than
    ``DRIFT_Z`` (3) of their combined standard errors (about 0.3 % for a fixed exponent and
    independent residuals) and by more than ``K_RESOLUTION`` (1e-6, the printed precision of
    k; the integration error of an exact power law is below it); ``convergence`` says which.

    ``accelerating`` (the rule of :mod:`sleigh.analysis.growth`): one sign throughout, the
    late values exceed the early ones (the median of the last tenth is above the maximum of
    the first half), and the *widened* interval lies above ``min_exponent``, i.e. every
    sub-window agrees: the verdict does not depend on the window. ``time_name`` is the
    law's time (``tau`` or ``t``) used in the texts. Returns ``exponent``, ``interval``,
    ``regression_interval``, ``stderr``, ``prefactor``, ``window_exponents``, ``converged``,
    ``convergence``, ``accelerating``, ``reason``, ``n``.
    """
    tau, values = np.asarray(tau, dtype=float), np.asarray(values, dtype=float)
    ok = np.isfinite(values) & (tau > 0)
    tau, values = tau[ok], values[ok]
    out = {"exponent": math.nan, "interval": [math.nan, math.nan],
           "regression_interval": [math.nan, math.nan], "stderr": math.nan,
           "prefactor": math.nan, "window_exponents": [], "converged": False,
           "convergence": "not fitted", "accelerating": False, "n": int(tau.size)}
    mag = np.abs(values)
    pos = mag > 0
    if pos.sum() < 3:
        out["reason"] = out["convergence"] = "fewer than 3 non-zero samples"
        return out
    lt, lm = np.log(tau[pos]), np.log(mag[pos])
    fit = windowed_linear_fit(lt, lm, confidence=confidence, windows=windows,
                              what="local exponent")
    lo, hi = fit["interval"]
    local = fit["window_slopes"]
    out.update(exponent=fit["slope"], interval=fit["interval"],
               regression_interval=fit["regression_interval"], stderr=fit["stderr"],
               prefactor=math.exp(fit["intercept"]), n=fit["n"], window_exponents=local,
               converged=fit["converged"], convergence=fit["convergence"])
    signs = np.sign(values)
    if not (np.all(signs > 0) or np.all(signs < 0)):
        out["reason"] = "changes sign in the fit window"
    elif not lo > min_exponent:
        out["reason"] = (f"exponent interval {lo:.3g}..{hi:.3g} (over the windows) does not "
                         f"lie above {min_exponent:g}")
    elif not late_exceeds_early(mag):
        out["reason"] = "late values do not exceed the early ones"
    else:
        out["accelerating"] = True
        out["reason"] = (f"|value| ~ {time_name}^{fit['slope']:.3g}, interval "
                         f"{lo:.3g}..{hi:.3g} > {min_exponent:g}"
                         + (" in every window" if local else " (windows not tested)"))
    return out


def late_exceeds_early(values) -> np.ndarray | bool:
    """The last condition of :func:`power_law_fit`'s ``accelerating``: the median of
    ``|values|`` over the last tenth of the samples lies above their maximum over the first
    half. Along the last axis, for every row of a batch at once (a bool array; a bool for one
    series). Cheap, so a batch tests it first: a row that fails it cannot be accelerating,
    and only the others need the fit."""
    mag = np.abs(np.asarray(values, dtype=float))
    n = mag.shape[-1]
    if n == 0:
        return np.zeros(mag.shape[:-1], dtype=bool) if mag.ndim > 1 else False
    out = (np.median(mag[..., -max(n // 10, 1):], axis=-1)
           > np.max(mag[..., :max(n // 2, 1)], axis=-1))
    return out if mag.ndim > 1 else bool(out)


# ---------------------------------------------------------------------- drift
DRIFT_CONFIDENCE = 0.99


def drift_test(estimates, axis: int = -1, *, confidence: float = DRIFT_CONFIDENCE) -> dict:
    """Test block estimates for a drift: the least-squares line of the block estimates on
    the block index, and the t-statistic of its slope against the scatter about the line
    (``blocks - 2`` degrees of freedom). Blocks much longer than the correlation time are
    nearly independent, so for a converged estimate the slope is noise and
    ``|t| > t_{(1+confidence)/2, blocks-2}`` happens with probability ``1 - confidence``.

    Vectorised over the other axes. Returns arrays ``slope`` (per block), ``t``,
    ``first``/``last`` (the line at the first and the last block), ``drifting`` (bool) and
    the scalars ``threshold``, ``blocks``, ``tested`` (False for fewer than 4 blocks, when
    nothing is flagged). A constant (zero-scatter) series has ``t = 0`` and is not drifting
    unless its slope is nonzero; NaN rows are not drifting.
    """
    est = _blocks_first(estimates, axis)  # (K, ...): the sums run over the blocks
    K = est.shape[0]
    x = np.arange(K, dtype=float) - (K - 1) / 2
    sxx = float(np.sum(x ** 2)) if K > 1 else 1.0
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = sum_over_blocks(est) / K
    slope = sum_over_blocks(est, lambda e, k: e * x[k]) / sxx  # sum(x (est - mean)), x centred
    x0, x1 = (float(x[0]), float(x[-1])) if K else (0.0, 0.0)
    out = {"slope": slope, "first": mean + slope * x0, "last": mean + slope * x1,
           "blocks": int(K), "tested": K >= 4, "confidence": confidence}
    if K < 4:
        out.update(t=np.full(slope.shape, np.nan), drifting=np.zeros(slope.shape, dtype=bool),
                   threshold=math.inf)
        return out
    resid2 = sum_over_blocks(est, lambda e, k: np.square(e - mean - slope * x[k]))
    se = np.sqrt(resid2 / ((K - 2) * sxx))
    # a slope below the rounding level of the estimates is no slope
    top = np.zeros(est.shape[1:])
    for k in range(K):
        np.maximum(top, np.abs(est[k]), out=top)
    tiny = np.abs(slope) <= 1e-12 * np.maximum(top, 1e-300)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(tiny, 0.0, slope / se)
    thr = t_quantile(0.5 + confidence / 2, K - 2)
    drifting = np.isfinite(slope) & (np.abs(t) > thr)
    out.update(t=t, drifting=drifting, threshold=thr)
    return out
