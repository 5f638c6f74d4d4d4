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
    with pytest.raises(SleighError, match="component"):
        growth.fit_growth(s, [0, 0.1], periods=5, component="W")
