"""The fixed-step ensemble integrator: order of convergence against exact solutions, batches.

The observed order is the least-squares slope of log(error) against log(step) over step
sizes where the error is far above rounding; it must be within 0.5 of the nominal order.
"""

from __future__ import annotations

import numpy as np
import pytest

import sleigh
from sleigh.integrate import BLOWUP, OK
from sleigh.integrate.ensemble import RK4, RK8, integrate, rk_step, solve_ensemble

ALPHA, MU, J, C0 = 0.1, 0.5, 0.05, 0.3  # physical (eqN) with delta = 0; B**2 = 5


def balanced_exact(tau):
    """Z1(tau) - Z1(0) for delta = 0, Z2 = C0 (paper section 3.1, eq1714 with eq1713 and the
    closed form of f(tau), valid on (-pi/2, pi/2))."""
    B2 = MU * (1 - MU) / J
    B = np.sqrt(B2)
    g_mean = -ALPHA * MU**2 / (J * B2) * (np.sqrt(1 + B2) - 1)

    def f(t):
        return MU / (J * B2) * (C0 * B * np.arctan(B * np.sin(t)) + ALPHA * MU * np.sqrt(1 + B2)
                                * (t - np.arctan(np.sqrt(1 + B2) * np.tan(t))))

    return g_mean * tau + f(tau) - f(0.0)


def observed_order(errors, steps):
    h = 1.0 / np.asarray(steps, dtype=float)
    return np.polyfit(np.log(h), np.log(np.asarray(errors)), 1)[0]


def test_balanced_sleigh_exact_solution():
    """RK8 on the generated balanced (delta = 0) transverse system: Z2 stays exactly constant
    and Z1 converges to the paper's closed-form quadrature. A quadrature only probes the
    conditions on (b, c), and for this integrand the error is still dominated by the h**9
    term at every step size above rounding, so only "at least order 8" is asserted here;
    the full order conditions are tested on the nonlinear problem below."""
    s = sleigh.load("transverse", alpha=ALPHA, delta=0.0, mu=MU, J=J)
    tau = 1.0
    steps = [6, 8, 12, 16]
    errors = []
    for n in steps:
        sol = solve_ensemble(s, [0.0, C0], (0.0, tau), steps=n)
        assert sol.y[-1, 1] == C0
        errors.append(abs(sol.y[-1, 0] - balanced_exact(tau)))
    assert errors[-1] < 1e-13
    assert observed_order(errors, steps) > RK8.order - 0.5, errors


@pytest.mark.parametrize("tableau, steps", [(RK8, [4, 5, 6, 8, 10, 12]),
                                            (RK4, [10, 20, 40, 80])])
def test_order_nonlinear(tableau, steps):
    """y' = y**2 cos t (nonlinear, non-autonomous): y = y0 / (1 - y0 sin t), for a batch of
    initial values at once; the observed order is within 0.5 of the nominal order."""
    y0 = np.array([[0.5], [-0.7], [0.2]])

    def fun(t, y):
        return y**2 * np.cos(t)

    T = 2.0
    exact = y0 / (1 - y0 * np.sin(T))
    errors = []
    for n in steps:
        sol = integrate(fun, y0, (0.0, T), n, tableau=tableau)
        assert sol.success
        errors.append(np.abs(sol.y[:, -1] - exact).max())
    assert errors[-1] > 1e-13  # the fit stays above rounding
    assert abs(observed_order(errors, steps) - tableau.order) < 0.5, errors


def test_rk_step_local_error_linear():
    """One RK8 step of y' = lambda y: the stability function matches exp(z) to order 8, so the
    one-step error falls like z**9 (slope within 0.5 of 9)."""
    z = np.array([0.8, 0.4, 0.2])  # errors from 1e-8 down to 4e-14, above rounding
    y = rk_step(lambda t, y: y * z[:, None], 0.0, np.ones((3, 1)), 1.0)[:, 0]
    err = np.abs(y - np.exp(z))
    slope = np.polyfit(np.log(z), np.log(err), 1)[0]
    assert abs(slope - (RK8.order + 1)) < 0.5, err


def test_ensemble_batches_and_masks():
    s = sleigh.load("transverse", alpha=np.array([-0.1, 0.5])[:, None], delta=0.3, mu=0.3,
                    J=0.25)
    y0 = np.zeros((2, 4, 2))
    y0[:, :, 1] = np.linspace(-0.2, 0.2, 4)
    sol = solve_ensemble(s, y0, (0, 20 * 2 * np.pi), steps_per_period=32, save_every=64,
                         blowup=1.0)
    assert sol.y.shape == (2, 4, 11, 2)
    assert sol.t.shape == (11,)
    assert (sol.status[1] == OK).all()
    assert (sol.status[0] == BLOWUP).any()
    bad = sol.status == BLOWUP
    assert np.isnan(sol.y[bad][:, -1]).all()
    assert np.isfinite(sol.y[~bad]).all()


def test_ensemble_argument_errors():
    s = sleigh.load("transverse", alpha=0.5, delta=0.3, mu=0.25, J=0.25)
    with pytest.raises(sleigh.SleighError, match="exactly one"):
        solve_ensemble(s, [0, 0.2], (0, 1))
    with pytest.raises(sleigh.SleighError, match="steps"):
        integrate(lambda t, y: y, np.ones((1, 1)), (0, 1), 0)
