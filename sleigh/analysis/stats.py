"""The fits and error bars of the analyses, in one place: Student-t intervals, the
least-squares line and the power-law fit of :mod:`sleigh.analysis.growth`, and the standard
error of a mean from block estimates (Lyapunov exponents, the classification's local
exponents). See docs/architecture.md.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import stats

from sleigh.core.errors import SleighError


def t_quantile(q: float, dof: int) -> float:
    """The ``q`` quantile of Student's t distribution with ``dof`` degrees of freedom."""
    return float(stats.t.ppf(q, dof))


def block_stderr(estimates, axis: int = -1) -> np.ndarray:
    """Standard error of the mean of block estimates along ``axis``: their standard
    deviation (ddof 1) over ``sqrt(blocks)`` (blocks much longer than the correlation time
    are nearly independent)."""
    est = np.asarray(estimates, dtype=float)
    return est.std(axis=axis, ddof=1) / np.sqrt(est.shape[axis])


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


def power_law_fit(tau, values, *, confidence: float = 0.95, min_exponent: float = 0.1) -> dict:
    """Fit ``|values| ~ C tau^k`` on samples with ``tau > 0``; decide ``accelerating`` by the
    rule of :mod:`sleigh.analysis.growth`'s docstring. Returns ``exponent``, ``interval``, ``stderr``,
    ``prefactor``, ``accelerating``, ``reason``, ``n``."""
    tau, values = np.asarray(tau, dtype=float), np.asarray(values, dtype=float)
    ok = np.isfinite(values) & (tau > 0)
    tau, values = tau[ok], values[ok]
    out = {"exponent": math.nan, "interval": [math.nan, math.nan], "stderr": math.nan,
           "prefactor": math.nan, "accelerating": False, "n": int(tau.size)}
    mag = np.abs(values)
    pos = mag > 0
    if pos.sum() < 3:
        out["reason"] = "fewer than 3 non-zero samples"
        return out
    fit = linear_fit(np.log(tau[pos]), np.log(mag[pos]), confidence=confidence)
    out.update(exponent=fit["slope"], interval=fit["interval"], stderr=fit["stderr"],
               prefactor=math.exp(fit["intercept"]), n=fit["n"])
    signs = np.sign(values)
    n = values.size
    if not (np.all(signs > 0) or np.all(signs < 0)):
        out["reason"] = "changes sign in the fit window"
    elif not fit["interval"][0] > min_exponent:
        out["reason"] = (f"exponent interval {fit['interval'][0]:.3g}..{fit['interval'][1]:.3g}"
                         f" does not lie above {min_exponent:g}")
    elif not np.median(mag[-max(n // 10, 1):]) > np.max(mag[:max(n // 2, 1)]):
        out["reason"] = "late values do not exceed the early ones"
    else:
        out["accelerating"] = True
        out["reason"] = (f"|value| ~ tau^{fit['slope']:.3g}, interval "
                         f"{fit['interval'][0]:.3g}..{fit['interval'][1]:.3g} > {min_exponent:g}")
    return out
