"""Diffusion of the contact point on a strange attractor (paper section 4, after the chart
figure; alpha = 0.5, delta = 0.3, mu = 0.64, J = 0.25).

A long trajectory of ``(Z1, Z2, phi, X, Y)`` is cut into consecutive segments of ``N``
periods; each segment gives a displacement ``(dX, dY)`` of the contact point, its length
``r`` and azimuth ``theta`` in ``[0, 2 pi)``. For an isotropic random walk the displacements
over a time ``t`` are (asymptotically) Gaussian with variance ``2 D t`` per axis, so

* ``r`` follows the Rayleigh law with scale ``sigma``, ``sigma^2 = 2 D t``; ``theta`` is
  uniform on ``[0, 2 pi)``. Both are checked by Kolmogorov-Smirnov tests
  (``scipy.stats.kstest``). The Rayleigh scale is fitted (maximum likelihood,
  ``sigma^2 = sum r^2 / (2M)``), which makes the plain KS p-value conservative; the
  Lilliefors-type p-value ``rayleigh_p_fitted`` corrects this by a parametric bootstrap
  (the whole fit-and-test repeated on Rayleigh samples of the same size).
* ``<r^2> = 4 D t`` in two dimensions, hence the estimator
  ``D = (var dX + var dY) / (4 t)``, ``t = N T`` with ``T`` the excitation period. In the
  dimensionless form t is measured in tau = Omega t and lengths in b (X = x/b), so D is in
  units of ``b^2 Omega``. (The paper's wording, "the half-sum of the dispersions divided by
  the time interval", is ``(var dX + var dY) / (2 t) = 2 D``; it is reported as
  ``half_sum_rate``.)
* The error bar of D is the spread over ``groups`` disjoint groups of consecutive segments:
  ``stderr = std(D_g) / sqrt(groups)``. Segments much longer than the correlation time of the
  attractor are nearly independent, so the groups are too; with several trajectories the
  groups hold consecutive segments of one trajectory where the counts allow. The estimate
  of the standard error has ``groups - 1`` degrees of freedom (default 20 groups).

Several trajectories (``trajectories > 1``, started from tiny perturbations of ``y0`` and
decorrelated by the transient) can be advanced together: on an ergodic attractor they
sample the same statistics as one trajectory of the same total length, at a fraction of
the cost (the integrator advances them in one stack).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

from sleigh.core.errors import SleighError
from sleigh.integrate import flow
from sleigh.integrate.base import period_of, whole_number
from sleigh.tangent.sampled import sample_flow

#: a KS test (or the drift test) that rejects below this p-value says "not a diffusion": about
#: 0.3 % false alarms over the three on a true diffusion
P_REJECT = 1e-3


@dataclass
class DiffusionResult:
    """Statistics of segment displacements (see the module docstring).

    ``D`` and ``D_stderr`` (from the groups); ``D_stderr_iid`` the standard error if the
    segments were independent (from their spread; compare the two to see correlation);
    ``D_groups`` the per-group estimates; ``msd_D`` =
    ``<r^2> / (4t)`` (includes any drift); ``drift`` the mean displacement per unit time;
    ``rayleigh_scale``, ``rayleigh_ks``, ``rayleigh_p`` (plain KS with the fitted scale),
    ``rayleigh_p_fitted`` (bootstrap-corrected); ``uniform_ks``, ``uniform_p``;
    ``dX``, ``dY``, ``r``, ``theta`` per segment; ``segment_time`` t; ``segments`` M.
    """

    D: float
    D_stderr: float
    D_stderr_iid: float
    D_groups: np.ndarray
    msd_D: float
    half_sum_rate: float
    drift: np.ndarray
    rayleigh_scale: float
    rayleigh_ks: float
    rayleigh_p: float
    rayleigh_p_fitted: float
    uniform_ks: float
    uniform_p: float
    dX: np.ndarray
    dY: np.ndarray
    r: np.ndarray
    theta: np.ndarray
    segment_time: float
    segment_periods: int | None = None
    trajectories: int = 1

    @property
    def segments(self) -> int:
        return int(self.r.size)

    @property
    def verdict(self) -> tuple[bool, str]:
        """``(diffusive, reason)``: D is a diffusion coefficient only where the walk looks
        like one: azimuths uniform, distances Rayleigh (each KS test rejecting at
        :data:`P_REJECT`), and, for one trajectory (its groups in time order), the groups'
        D free of a drift (:func:`sleigh.analysis.stats.drift_test`): an accelerating or
        directed motion (a gait) gives a D that grows with the run and means nothing."""
        from sleigh.analysis.stats import drift_test

        why = []
        if self.uniform_p < P_REJECT:
            why.append(f"the azimuths are not uniform (KS p = {self.uniform_p:.2g}): a "
                       "directed motion, not an isotropic walk")
        if self.trajectories == 1 and self.D_groups.size >= 4:
            d = drift_test(self.D_groups, confidence=1 - P_REJECT)
            if bool(d["drifting"]):
                why.append(f"the groups' D drift from {float(d['first']):.3g} to "
                           f"{float(d['last']):.3g} (t = {float(d['t']):.3g}): not stationary")
        if self.rayleigh_p_fitted < P_REJECT:
            why.append(f"the distances are not Rayleigh (bootstrap p = "
                       f"{self.rayleigh_p_fitted:.2g}): not Gaussian yet, or not a walk; "
                       "lengthen the segments")
        if not why:
            return True, ("a diffusion: azimuths uniform, distances Rayleigh"
                          + (", D steady over the groups" if self.trajectories == 1 else ""))
        return False, "not a diffusion: " + "; ".join(why) + " (D is not a diffusion coefficient here)"

    def summary(self) -> dict:
        diffusive, why = self.verdict
        return {"diffusive": diffusive, "verdict": why,
                "D": self.D, "D_stderr": self.D_stderr, "D_stderr_iid": self.D_stderr_iid,
                "groups": int(self.D_groups.size),
                "msd_D": self.msd_D, "half_sum_rate": self.half_sum_rate,
                "drift": self.drift, "rayleigh_scale": self.rayleigh_scale,
                "rayleigh_ks": self.rayleigh_ks, "rayleigh_p": self.rayleigh_p,
                "rayleigh_p_fitted": self.rayleigh_p_fitted, "uniform_ks": self.uniform_ks,
                "uniform_p": self.uniform_p, "segments": self.segments,
                "segment_periods": self.segment_periods, "segment_time": self.segment_time,
                "trajectories": self.trajectories,
                "time_unit": "the law's time (tau for the dimensionless form)"}


def displacement_statistics(dX, dY, segment_time: float, *, groups: int = 20,
                            group_of=None, bootstrap: int = 1000, seed: int = 0,
                            segment_periods=None, trajectories: int = 1) -> DiffusionResult:
    """Statistics of displacements ``(dX, dY)`` over segments of duration ``segment_time``.

    ``group_of`` (integer per segment) assigns segments to groups for the error bar; by
    default ``groups`` contiguous blocks in the order given.
    """
    dX, dY = np.asarray(dX, dtype=float).ravel(), np.asarray(dY, dtype=float).ravel()
    M = dX.size
    if dX.shape != dY.shape:
        raise SleighError("dX and dY differ in length")
    if not np.all(np.isfinite(dX) & np.isfinite(dY)):
        raise SleighError("displacements contain non-finite values (a trajectory escaped?)")
    if not segment_time > 0:
        raise SleighError(f"segment time: expected a positive number, got {segment_time}")
    if group_of is None:
        if groups < 2:
            raise SleighError(f"groups: need at least 2 for an error bar, got {groups}")
        if M < 2 * groups:
            raise SleighError(f"need at least {2 * groups} segments for {groups} groups, got {M}")
        group_of = np.arange(M) * groups // M
    group_of = np.asarray(group_of)
    labels = np.unique(group_of)
    if labels.size < 2:
        raise SleighError("need at least 2 groups of segments for an error bar")

    def D_of(x, y):
        return (np.var(x, ddof=1) + np.var(y, ddof=1)) / (4.0 * segment_time)

    D = D_of(dX, dY)
    sq = (dX - dX.mean()) ** 2 + (dY - dY.mean()) ** 2
    se_iid = np.std(sq, ddof=1) / np.sqrt(M) / (4.0 * segment_time)
    Dg = np.array([D_of(dX[group_of == g], dY[group_of == g]) for g in labels])
    se = np.std(Dg, ddof=1) / np.sqrt(labels.size)
    r = np.hypot(dX, dY)
    theta = np.mod(np.arctan2(dY, dX), 2 * np.pi)
    sigma = np.sqrt(np.sum(r ** 2) / (2 * M))
    ks_r = stats.kstest(r, "rayleigh", args=(0.0, sigma))
    ks_t = stats.kstest(theta, "uniform", args=(0.0, 2 * np.pi))
    p_fit = _rayleigh_fitted_pvalue(ks_r.statistic, M, bootstrap, seed)
    return DiffusionResult(
        D=float(D), D_stderr=float(se), D_stderr_iid=float(se_iid), D_groups=Dg,
        msd_D=float(np.mean(r ** 2) / (4 * segment_time)),
        half_sum_rate=float(2 * D), drift=np.array([dX.mean(), dY.mean()]) / segment_time,
        rayleigh_scale=float(sigma), rayleigh_ks=float(ks_r.statistic),
        rayleigh_p=float(ks_r.pvalue), rayleigh_p_fitted=p_fit,
        uniform_ks=float(ks_t.statistic), uniform_p=float(ks_t.pvalue), dX=dX, dY=dY, r=r,
        theta=theta, segment_time=float(segment_time), segment_periods=segment_periods,
        trajectories=int(trajectories))


def _rayleigh_fitted_pvalue(statistic: float, M: int, B: int, seed: int) -> float:
    """P(KS >= statistic) when the scale is fitted to M Rayleigh samples (bootstrap of B)."""
    if B <= 0:
        return float("nan")
    rng = np.random.default_rng(seed)
    r = np.sort(np.sqrt(-2.0 * np.log1p(-rng.random((B, M)))), axis=1)  # Rayleigh(1)
    sig = np.sqrt(np.sum(r ** 2, axis=1) / (2 * M))
    F = 1.0 - np.exp(-0.5 * (r / sig[:, None]) ** 2)
    i = np.arange(1, M + 1)
    d = np.maximum(np.max(i / M - F, axis=1), np.max(F - (i - 1) / M, axis=1))
    return float((1 + np.sum(d >= statistic)) / (B + 1))


def segment_displacements(X, Y, N: int):
    """Displacements over consecutive, disjoint segments of ``N`` samples of the paths
    ``X``, ``Y`` (axis 0 is time; further axes are independent paths)."""
    X, Y = np.asarray(X, dtype=float), np.asarray(Y, dtype=float)
    S = (X.shape[0] - 1) // N
    if S < 1:
        raise SleighError(f"a path of {X.shape[0]} samples holds no segment of {N}")
    ends = np.arange(S + 1) * N
    return np.diff(X[ends], axis=0), np.diff(Y[ends], axis=0)


def diffusion(system, y0, *, segment_periods: int = 20, segments: int = 200,
              transient: int = 50, trajectories: int = 1, spread: float = 1e-6,
              groups: int = 20, t0: float = 0.0, period=None, rtol: float = 1e-9,
              atol: float = 1e-11, seed: int = 0, bootstrap: int = 1000,
              method: str = "rk8", steps_per_period=None, progress=None) -> DiffusionResult:
    """Diffusion statistics from ``segments`` segments of ``segment_periods`` periods each,
    after ``transient`` periods, from ``y0`` (one parameter set).

    With ``trajectories = K > 1`` the segments are split among K trajectories started at
    ``y0 + spread * noise`` (seeded) and advanced together. ``method``: ``"rk8"`` (fixed
    steps, compiled where possible; ``steps_per_period``) or an adaptive one (``"DOP853"``,
    ... with ``rtol``/``atol``).
    """

    if system.batch_shape:
        raise SleighError("diffusion works on one parameter set")
    N = whole_number(segment_periods, "segment_periods")
    segments = whole_number(segments, "segments")
    transient = whole_number(transient, "transient", zero=True)
    K = whole_number(trajectories, "trajectories")
    T = period_of(system, period)
    rows, _, _ = flow.broadcast_states(system, y0)
    if rows.shape[0] != 1:
        raise SleighError("diffusion takes one initial state (use trajectories=K for more)")
    rng = np.random.default_rng(seed)
    start = rows + spread * rng.standard_normal((K, system.dimension)) * (np.arange(K) > 0)[:, None]
    per_traj = -(-segments // K)
    total = transient + per_traj * N
    smp = sample_flow(system, start, periods=total, T=T, t0=t0, q0=np.zeros((K, 3)),
                      method=method, steps_per_period=steps_per_period, rtol=rtol, atol=atol,
                      progress=progress)
    if smp.failed.any():
        raise SleighError(f"integration failed: {next(iter(smp.messages.values()))}")
    Q = smp.q[transient:]  # (per_traj * N + 1, K, 3)
    dX, dY = segment_displacements(Q[..., 1], Q[..., 2], N)  # (per_traj, K)
    dX, dY = dX.T.ravel()[:segments], dY.T.ravel()[:segments]  # trajectory by trajectory
    return displacement_statistics(dX, dY, N * T, groups=min(groups, segments // 2),
                                   bootstrap=bootstrap, seed=seed, segment_periods=N,
                                   trajectories=K)


