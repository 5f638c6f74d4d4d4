"""The derived growth law (derive.asymptotics, through the generated code of the
growth_law claims) against long integrations of the generated system, and the derived
boundary of acceleration against simulations on both sides (docs/asymptotics.md).

Tolerance: the expansion neglects terms of relative size O(1/Z1); the relative error of
Z1 = (Z1(0)**3 + 3 c tau)**(1/3) must stay below 1/Z1(0), the size of the first neglected
order with the constant 1 (measured: a few 1e-3 from Z1(0) = 5)."""

import numpy as np
import pytest

import sleigh
from sleigh.analysis import crosscheck
from sleigh.analysis.growth import fit_growth
from sleigh.paper.asymptotics import derived, threshold


def _law_error(law, claim, params, y0, periods, unphysical=False):
    k, pre, c = derived(law, claim, params)[:3]
    s = sleigh.load(law, allow_unphysical=unphysical, **params)
    r = fit_growth(s, y0, periods=periods, method="rk8", steps_per_period=256)
    tau, z = r.tau - r.tau[0], r.y[:, 0]
    n = 1 / k  # Z1**n - Z10**n = n c tau
    pred = (z[0] ** n + n * c * tau) ** k
    return k, c, float(np.max(np.abs(z - pred) / pred)), z


@pytest.mark.parametrize("params, unphysical", [
    ({"alpha": 2.0, "delta": 0.3, "mu": 0.3, "J": 0.25}, True),
    ({"alpha": 1.4, "delta": 0.3, "mu": 0.1, "J": 0.25}, False),
    ({"alpha": -0.5, "delta": 0.3, "mu": 0.5, "J": 1.0}, False),
])
def test_transverse_growth_law_against_integration(params, unphysical):
    z0 = 5.0
    k, c, err, z = _law_error("transverse", "asymptotic-growth", params,
                              [z0, params["alpha"] * params["mu"]], 1500, unphysical)
    assert k == pytest.approx(1 / 3)
    assert c > 0
    assert z[-1] > 1.1 * z0            # it does grow, so the comparison tests something
    assert err < 1 / z0


@pytest.mark.parametrize("params", [
    {"beta": 0.5, "gamma_s": 0.0, "gamma_w": 0.0, "epsilon": 1.0},
    {"beta": 0.4, "gamma_s": 0.0, "gamma_w": 0.0, "epsilon": 1.2},
])
def test_reaction_wheel_growth_law_against_integration(params):
    z0 = 5.0
    k, c, err, z = _law_error("reaction_wheel", "asymptotic-growth-frictionless", params,
                              [z0, 0.0], 600)
    assert c == pytest.approx(params["epsilon"] ** 2 / (2 * params["beta"] ** 2), rel=1e-12)
    assert z[-1] > 2 * z0
    assert err < 1 / z0


@pytest.mark.parametrize("mu", [0.1, 0.3])
def test_the_derived_boundary_against_simulations_on_both_sides(mu):
    """From Z1 = 10 on the slow manifold, just below the derived threshold Z1 falls and
    just above it Z1 grows (fig55's delta and J)."""
    delta, J = 0.3, 0.25
    a0 = threshold(mu, delta, J)
    assert a0 == pytest.approx((J + 0.75 * mu * (1 - mu)) / delta, rel=1e-10)
    change = {}
    for h in (-0.03, 0.03):
        alpha = a0 + h
        s = sleigh.load("transverse", alpha=alpha, delta=delta, mu=mu, J=J,
                        allow_unphysical=True)
        r = fit_growth(s, [10.0, alpha * mu], periods=1500, method="rk8",
                       steps_per_period=256)
        change[h] = r.y[-1, 0] - r.y[150, 0]
    assert change[-0.03] < 0 < change[0.03], change


@pytest.mark.parametrize("params", [
    {"alpha": 0.5, "delta": 0.3, "mu": 0.3, "J": 0.25, "sigma0": 0.0, "sigma1": 0.2},
    {"alpha": 0.1, "delta": 0.3, "mu": 0.5, "J": 0.4, "sigma0": 0.1, "sigma1": -0.3},
])
def test_slip_growth_law_against_integration(params):
    """A periodic slip: Z1**2 - Z10**2 = 2 c tau with c = mu sigma1 (alpha - delta)/(2 delta)
    (sleigh_slip's claim, derived by the averaging), from Z1 = 20 on the slow manifold. Its
    first correction is large (measured at the first parameters: d(Z1**2)/dtau is 0.016,
    0.026, 0.032, 0.036 at Z1 = 5, 10, 20, 40 against 2c = 0.04, a deficit of about 3.5/Z1),
    so the bound 1/Z10 holds from Z1 = 20 (3.5 % over 1000 periods), not from 5 (28 %)."""
    z0 = 20.0
    k, c, err, z = _law_error("sleigh_slip", "asymptotic-growth-periodic-slip", params,
                              [z0, params["alpha"] * params["mu"]
                               + params["delta"] * params["sigma0"]], 1000)
    assert k == pytest.approx(1 / 2)
    p = params
    assert c == pytest.approx(p["mu"] * p["sigma1"] * (p["alpha"] - p["delta"])
                              / (2 * p["delta"]), rel=1e-12)
    assert z[-1] > 1.2 * z0
    assert err < 1 / z0


def test_verify_numeric_check_of_the_growth_claims():
    got = {c.id: c for c in crosscheck.crosscheck("transverse", ids={"asymptotic-growth"})}
    got.update({c.id: c for c in crosscheck.crosscheck(
        "reaction_wheel", ids={"asymptotic-growth-frictionless", "asymptotic-mean-speed"})})
    got.update({c.id: c for c in crosscheck.crosscheck(
        "sleigh_slip", ids={"asymptotic-growth-periodic-slip"})})
    assert set(got) == {"asymptotic-growth", "asymptotic-growth-frictionless",
                        "asymptotic-mean-speed", "asymptotic-growth-periodic-slip"}
    assert all(c.ok is True for c in got.values()), [c.detail for c in got.values()]
