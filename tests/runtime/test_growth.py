"""Growth law fits and the mean growth rate <g> of eq1713 (3.8)."""

import numpy as np
import pytest
from scipy.integrate import quad

import sleigh
from sleigh.analysis import growth
from sleigh.core.errors import SleighError

# (alpha, mu, J), all in the physical region for delta = 0
SETS = [(1 / 3, 0.25, 1 / 16), (0.5, 0.4, 0.3), (-0.2, 0.1, 0.05), (0.6, 0.6, 0.8)]


def _g_quadrature(alpha, mu, J, C0):
    """<g> by quadrature of g(tau) = mu (C0 - alpha mu cos) cos / (J + mu (1 - mu) sin^2)."""
    def g(t):
        return mu * (C0 - alpha * mu * np.cos(t)) * np.cos(t) / (J + mu * (1 - mu) * np.sin(t) ** 2)
    return quad(g, 0, 2 * np.pi, epsabs=1e-13, epsrel=1e-11, limit=200)[0] / (2 * np.pi)


def test_average_growth_rate_equals_eq1713():
    a, mu, J = (np.array(v) for v in zip(*SETS, strict=True))
    s = sleigh.load("transverse", alpha=a, delta=0.0, mu=mu, J=J)
    states = np.array([[0.0, 0.1], [0.4, -0.3], [-1.0, 0.7], [2.0, 0.0]])
    rate = growth.average_growth_rate(s, states)
    closed = growth.mean_growth_closed_form(a, mu, J)
    np.testing.assert_allclose(rate, closed, rtol=1e-6)
    quadrature = [_g_quadrature(*p, C0=st[1]) for p, st in zip(SETS, states, strict=True)]
    np.testing.assert_allclose(rate, quadrature, rtol=1e-6)
    np.testing.assert_allclose(closed, quadrature, rtol=1e-10)


def test_closed_form_limits():
    assert growth.mean_growth_closed_form(0.0, 0.3, 0.2) == 0.0
    # B -> 0: (sqrt(1 + B^2) - 1) / B^2 -> 1/2
    np.testing.assert_allclose(growth.mean_growth_closed_form(1.0, 1.0, 0.5), -1.0)


def test_fit_for_delta_zero_gives_the_slope_and_linear_growth():
    alpha, mu, J = SETS[0]
    s = sleigh.load("transverse", alpha=alpha, delta=0.0, mu=mu, J=J)
    res = growth.fit_growth(s, [0.0, 0.1], periods=40)
    np.testing.assert_allclose(res.rate, growth.mean_growth_closed_form(alpha, mu, J), rtol=1e-6)
    assert res.accelerating
    assert abs(res.exponent - 1) < 1e-6
    lo, hi = res.interval
    assert lo <= res.exponent <= hi
    np.testing.assert_allclose(res.y[:, 1], 0.1, atol=1e-12)  # Z2 = C0
    d = res.summary()
    assert set(d) >= {"exponent", "interval", "accelerating"}


def test_no_growth():
    """alpha = delta = 0: Z1 is periodic; fig55's parameters: convergence to a stable point."""
    s = sleigh.load("transverse", alpha=0.0, delta=0.0, mu=0.25, J=1 / 16)
    assert not growth.fit_growth(s, [0.3, 0.2], periods=20).accelerating
    s = sleigh.load("transverse", alpha=0.95, delta=0.3, mu=0.1, J=0.25)
    res = growth.fit_growth(s, [0.77, 0.04], periods=30, rtol=1e-8, atol=1e-10)
    assert not res.accelerating and abs(res.exponent) < 0.05


def test_acceleration_for_negative_alpha():
    """alpha < 0 (eq33 (4.4)): Z1 -> +infinity, sub-linearly (k well below 1)."""
    s = sleigh.load("transverse", alpha=-0.1, delta=0.3, mu=0.3, J=0.25)
    res = growth.fit_growth(s, [0.0, 0.3], periods=60, rtol=1e-8, atol=1e-10)
    assert res.accelerating and res.y[-1, 0] > 0
    assert 0.2 < res.interval[0] <= res.interval[1] < 0.7


def test_power_law_fit_on_synthetic_data():
    rng = np.random.default_rng(3)
    tau = np.linspace(100, 400, 60)
    vals = 2.0 * tau ** 0.5 * np.exp(rng.normal(0, 0.01, tau.size))
    fit = growth.power_law_fit(tau, vals)
    lo, hi = fit["interval"]
    assert lo < 0.5 < hi and fit["accelerating"]
    bounded = 1.0 + 0.2 * np.sin(0.37 * tau)
    assert not growth.power_law_fit(tau, bounded)["accelerating"]
    assert not growth.power_law_fit(tau, np.sin(tau))["accelerating"]  # changes sign


def test_bad_arguments():
    s = sleigh.load("transverse", alpha=0.3, delta=0.0, mu=0.25, J=1 / 16)
    with pytest.raises(SleighError, match="fit_fraction"):
        growth.fit_growth(s, [0, 0.1], periods=5, fit_fraction=0)
    with pytest.raises(SleighError, match="windows"):
        growth.fit_growth(s, [0, 0.1], periods=5, windows=0)
    with pytest.raises(SleighError, match="component"):
        growth.fit_growth(s, [0, 0.1], periods=5, component="W")


def test_interval_covers_the_drift_of_the_local_exponent():
    """alpha < 0: the local exponent falls slowly with the window (0.43 over periods 25..50,
    0.37 over 200..400), far outside the regression's own interval. The reported interval
    covers the exponents of the sub-windows and the result says it has not converged."""
    s = sleigh.load("transverse", alpha=-0.1, delta=0.3, mu=0.3, J=0.25)
    res = growth.fit_growth(s, [0.0, 0.3], periods=60, rtol=1e-8, atol=1e-10)
    lo, hi = res.interval
    rlo, rhi = res.regression_interval
    assert len(res.window_exponents) == 4
    assert lo <= min(res.window_exponents) and max(res.window_exponents) <= hi
    assert lo <= rlo <= rhi <= hi and hi - lo > 3 * (rhi - rlo)
    # the drift is real: the local exponent of the last window is outside the regression's
    # interval of the whole window, and falls from the first window to the last
    assert not rlo <= res.window_exponents[-1] <= rhi
    assert res.window_exponents[0] > res.window_exponents[-1]
    assert not res.converged and "not converged" in res.convergence
    assert res.accelerating  # every window grows with k > 0.1
    # Z1 ~ tau^0.4 is no line: its slope falls from window to window, and says so
    assert not res.rate_converged and "slope drifts" in res.rate_convergence
    d = res.summary()
    assert d["converged"] is False and d["regression_interval"] == res.regression_interval


def test_converged_fit_of_an_exact_power_law():
    """delta = 0: the period samples lie on a line through the origin, k = 1 in every window."""
    alpha, mu, J = SETS[0]
    s = sleigh.load("transverse", alpha=alpha, delta=0.0, mu=mu, J=J)
    res = growth.fit_growth(s, [0.0, 0.1], periods=40)
    assert res.converged and res.accelerating
    np.testing.assert_allclose(res.window_exponents, 1.0, atol=1e-6)
    assert res.rate_converged  # the slope <g> is the same in every window


def test_window_statistics_on_noisy_power_laws():
    """Synthetic tau^0.5 with independent log-normal noise, 200 seeds: the widened 95%
    interval covers the true exponent at least as often as the regression's (binomial: at
    the nominal 95% coverage, fewer than 90% of 200 happens with probability < 1e-3), and
    'not converged' (first and last windows differ by more than 3 standard errors: 0.3%
    under the null) is said at most 5 times (probability < 1e-3 at a rate of 0.5%)."""
    tau = np.linspace(200, 400, 80)
    covered = drifted = 0
    for seed in range(200):
        rng = np.random.default_rng(seed)
        vals = 2.0 * tau ** 0.5 * np.exp(rng.normal(0, 0.02, tau.size))
        fit = growth.power_law_fit(tau, vals)
        covered += fit["interval"][0] <= 0.5 <= fit["interval"][1]
        drifted += not fit["converged"]
    assert covered >= 180, covered
    assert drifted <= 5, drifted


def test_accelerating_only_when_every_window_agrees():
    """Growth like tau^0.8 that stops in the last fifth of the window: the fit over the
    whole window still has an interval far above 0.1 and the late values exceed the early
    ones, but the last window is flat, so it is not called accelerating."""
    tau = np.linspace(100, 400, 120)
    vals = np.minimum(tau, 340.0) ** 0.8
    whole = growth.linear_fit(np.log(tau), np.log(vals))
    assert whole["interval"][0] > 0.5  # what the single regression would have said
    fit = growth.power_law_fit(tau, vals)
    assert not fit["accelerating"] and fit["window_exponents"][-1] < 0.1
    assert "every window" not in fit["reason"] and "over the windows" in fit["reason"]


def test_time_name_of_a_dimensional_law():
    """A dimensional law's time is t: the texts say t^k, never tau^k."""
    d = sleigh.load("transverse", form="dimensional", m_s=1.0, I_s=1.0, d1=-0.05, m_p=0.5,
                    a=0.1, b=0.3, Omega=4.0)  # delta = 0: P grows linearly
    res = growth.fit_growth(d, [0.0, 0.1], periods=16)
    assert res.accelerating and res.time_name == "t"
    assert "t^1" in res.reason and "tau" not in res.reason
    assert res.summary()["time"] == "t"
