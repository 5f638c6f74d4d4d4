"""Diffusion statistics: the estimator and the tests on synthetic random walks with a known
answer, then a short run on the paper's strange attractor."""

import numpy as np
import pytest

import sleigh
from sleigh.analysis import diffusion
from sleigh.core.errors import SleighError


def _walk(D, dt, steps, seed, anisotropy=1.0):
    """A 2-D Gaussian random walk with <r^2> = 4 D t (variance 2 D dt per axis and step)."""
    rng = np.random.default_rng(seed)
    sd = np.sqrt(2 * D * dt)
    X = np.concatenate([[0.0], np.cumsum(rng.normal(0, sd, steps))])
    Y = np.concatenate([[0.0], np.cumsum(rng.normal(0, sd * anisotropy, steps))])
    return X, Y


def test_random_walk_recovers_D_and_passes_the_tests():
    D, dt, N = 0.7, 0.1, 50
    X, Y = _walk(D, dt, 20000, 1)
    dX, dY = diffusion.segment_displacements(X, Y, N)
    res = diffusion.displacement_statistics(dX, dY, N * dt)
    assert res.segments == 400
    assert abs(res.D - D) < 3 * res.D_stderr
    # both error bars near the exact standard error D sqrt(1 / (M - 1)) of independent segments
    exact = D / np.sqrt(res.segments - 1)
    assert 0.5 < res.D_stderr / exact < 2.0 and 0.8 < res.D_stderr_iid / exact < 1.25
    assert res.rayleigh_p > 0.01 and res.rayleigh_p_fitted > 0.01 and res.uniform_p > 0.01
    np.testing.assert_allclose(res.half_sum_rate, 2 * res.D)
    assert res.verdict[0] and res.summary()["diffusive"] is True


def test_error_bar_coverage_and_test_sizes():
    """Over 60 independent walks: the t-ratios (D - D_true) / stderr have unit spread and
    rarely exceed 3 (Student t with 19 degrees of freedom: 0.7 %), and the KS tests reject
    at the 5 % level about 5 % of the time (here: at most 10 of 60)."""
    D, dt, N = 0.7, 0.1, 50
    z, rej_r, rej_t = [], 0, 0
    for seed in range(100, 160):
        X, Y = _walk(D, dt, 10000, seed)
        dX, dY = diffusion.segment_displacements(X, Y, N)
        res = diffusion.displacement_statistics(dX, dY, N * dt, bootstrap=200, seed=seed)
        z.append((res.D - D) / res.D_stderr)
        rej_r += res.rayleigh_p_fitted < 0.05
        rej_t += res.uniform_p < 0.05
    z = np.array(z)
    assert np.mean(np.abs(z) > 3) <= 0.05
    assert 0.7 < np.std(z) < 1.4 and abs(np.mean(z)) < 0.5
    assert rej_r <= 10 and rej_t <= 10


def test_tests_reject_what_they_should():
    D, dt, N = 0.7, 0.1, 50
    X, Y = _walk(D, dt, 20000, 5, anisotropy=0.3)  # not isotropic
    dX, dY = diffusion.segment_displacements(X, Y, N)
    res = diffusion.displacement_statistics(dX, dY, N * dt)
    assert res.uniform_p < 1e-3 and res.rayleigh_p_fitted < 0.01
    diffusive, why = res.verdict
    assert not diffusive and "azimuths are not uniform" in why


def test_a_directed_walk_is_not_a_diffusion():
    """A walk with a growing drift (an accelerating gait): the azimuths are not uniform and
    the distances not Rayleigh, so the verdict is not a diffusion, whatever D says. (A
    constant acceleration gives every group the same spread: the groups' D do not drift;
    the snakeboard's growing speed makes them, tests/runtime/test_mechanisms.py.)"""
    rng = np.random.default_rng(7)
    t = np.arange(20001) * 0.1
    X = 0.02 * t ** 2 + np.concatenate([[0.0], np.cumsum(rng.normal(0, 0.4, 20000))])
    Y = np.concatenate([[0.0], np.cumsum(rng.normal(0, 0.4, 20000))])
    dX, dY = diffusion.segment_displacements(X, Y, 50)
    res = diffusion.displacement_statistics(dX, dY, 5.0)
    diffusive, why = res.verdict
    assert not diffusive and "azimuths are not uniform" in why and "not Rayleigh" in why
    assert res.summary()["diffusive"] is False


def test_estimator_formula():
    dX = np.array([1.0, -1.0, 2.0, -2.0])
    dY = np.array([0.0, 1.0, 0.0, -1.0])
    res = diffusion.displacement_statistics(dX, dY, 2.0, groups=2, bootstrap=0)
    expected = (np.var(dX, ddof=1) + np.var(dY, ddof=1)) / (4 * 2.0)
    np.testing.assert_allclose(res.D, expected)
    np.testing.assert_allclose(res.theta, [0, 3 * np.pi / 4, 0, np.arctan2(-1, -2) + 2 * np.pi])
    with pytest.raises(SleighError, match="segments"):
        diffusion.displacement_statistics(dX, dY, 2.0, groups=10)


def test_segments():
    X = np.arange(11.0)
    dX, dY = diffusion.segment_displacements(X, 2 * X, 3)
    np.testing.assert_allclose(dX, [3, 3, 3])
    np.testing.assert_allclose(dY, [6, 6, 6])


def test_strange_attractor_diffuses():
    """alpha = 0.5, delta = 0.3, mu = 0.64, J = 0.25 from (0, 0.3): 160 segments of
    N = 10 periods from 16 trajectories advanced together (about 130 stacked periods, a few
    seconds). N = 10 periods (tau = 63) is several times the decorrelation time of the
    heading (lambda1 ~ 0.11 per unit tau), so the azimuths are uniform; the distances need
    N of order 100 to become Rayleigh (the paper, after Kuznetsov), so they are not tested."""
    s = sleigh.load("transverse", alpha=0.5, delta=0.3, mu=0.64, J=0.25)
    res = diffusion.diffusion(s, [0.0, 0.3], segment_periods=10, segments=160, transient=30,
                              trajectories=16, rtol=1e-8, atol=1e-10)
    assert res.segments == 160 and res.segment_time == pytest.approx(20 * np.pi)
    assert res.D > 0 and np.isfinite(res.D_stderr) and 0 < res.D_stderr < res.D
    assert res.uniform_p > 0.01
    assert np.all(np.isfinite(res.dX))
