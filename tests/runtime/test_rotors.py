"""The reaction-wheel sleigh on the generated code, against the averaged and harmonic-balance
estimates derived in docs/rotors.md.

In tau = Omega t, Z1 = u/(b Omega), Z2 = omega/Omega the law reads
    Z1' = Z2^2 - gamma_s Z1,   Z2' = -(gamma_w + beta Z1) Z2 - epsilon sin(tau).
* Without friction, averaging over the fast forcing gives dZ/dtau = eps^2 / (2 (1 + beta^2 Z^2))
  for the slow part Z of Z1, i.e. Z + beta^2 Z^3 / 3 = eps^2 tau / 2 (Z(0) = 0), so
  Z1 ~ C tau^(1/3) with C = (3 eps^2 / (2 beta^2))^(1/3).
* With friction, harmonic balance (Z1 = Zbar + its second harmonic, Z2 at the forcing
  frequency) gives 2 gamma_s Zbar (1 + (gamma_w + beta Zbar)^2) = eps^2; the neglected second
  harmonic of Z1 has the relative size gamma_s / 2, the tolerance of the comparison.
"""

from __future__ import annotations

import numpy as np
import pytest

import sleigh
from sleigh.analysis import growth
from sleigh.analysis.stats import power_law_fit

# the published parameters: b = 0.15, M = 1.5, c_s = 0.85, c_w = 0.5, Omega = 25, A = 45,
# I_z = 0.2 M (b^2 + (b/1.5)^2)
B, MASS, C_S, C_W, OMEGA, AMP = 0.15, 1.5, 0.85, 0.5, 25.0, 45.0
I_Z = 0.2 * MASS * (B**2 + (B / 1.5) ** 2)
I_TOT = I_Z + MASS * B**2


def published(c_w=C_W):
    return dict(beta=MASS * B**2 / I_TOT, gamma_s=C_S / (MASS * OMEGA),
                gamma_w=c_w / (I_TOT * OMEGA), epsilon=AMP / (I_TOT * OMEGA**2))


def harmonic_balance(beta, gamma_s, gamma_w, epsilon):
    """The positive root of 2 gamma_s Z (1 + (gamma_w + beta Z)^2) = epsilon^2."""
    coeffs = [2 * gamma_s * beta**2, 4 * gamma_s * beta * gamma_w,
              2 * gamma_s * (1 + gamma_w**2), -epsilon**2]
    roots = [r.real for r in np.roots(coeffs) if abs(r.imag) < 1e-9 and r.real > 0]
    assert len(roots) == 1     # the cubic is increasing in Z > 0
    return roots[0]


def averaged(tau, beta, epsilon):
    """The slow part of Z1 without friction: Z + beta^2 Z^3/3 = epsilon^2 tau/2."""
    out = []
    for t in np.atleast_1d(tau):
        r = np.roots([beta**2 / 3, 0.0, 1.0, -epsilon**2 * t / 2])
        out.append(r[np.argmin(abs(r.imag))].real)
    return np.array(out)


@pytest.mark.parametrize("c_w", [C_W, 0.0], ids=["with c_w", "without c_w"])
def test_limit_cycle_mean_speed_is_the_harmonic_balance(c_w):
    p = published(c_w)
    s = sleigh.load("reaction_wheel", **p)
    res = growth.fit_growth(s, [0.0, 0.0], periods=300)
    assert res.saturates and res.cycle == 1 and not res.accelerating
    assert res.reason.startswith("saturates")
    estimate = harmonic_balance(**p)
    tol = p["gamma_s"] / 2
    assert abs(res.mean / estimate - 1) < tol, (res.mean, estimate)
    # v1 = Z1 in this form: the reported mean speed is the mean of Z1
    assert res.mean_v1 == pytest.approx(res.mean, rel=1e-12)
    # the cycle's mean is not the stroboscopic sample: the fit sees the map, the mean the flow
    assert res.mean != pytest.approx(res.y[-1, 0], rel=1e-6)


@pytest.mark.parametrize("A,c_s,Omega", [(30.0, C_S, OMEGA), (AMP, 2 * C_S, OMEGA),
                                         (AMP, C_S, 2 * OMEGA)],
                         ids=["A=30", "c_s doubled", "Omega=50"])
def test_the_mean_speed_follows_A_Omega_and_c_s_as_the_cubic_says(A, c_s, Omega):
    """The dependence on the forcing and the resistance, not only one point: each variation
    moves the mean, and the harmonic balance follows it within its own error gamma_s/2."""
    p = dict(beta=MASS * B**2 / I_TOT, gamma_s=c_s / (MASS * Omega),
             gamma_w=C_W / (I_TOT * Omega), epsilon=A / (I_TOT * Omega**2))
    res = growth.fit_growth(sleigh.load("reaction_wheel", **p), [0.0, 0.0], periods=300)
    assert res.saturates
    assert abs(res.mean / harmonic_balance(**p) - 1) < p["gamma_s"] / 2
    assert abs(res.mean / harmonic_balance(**published()) - 1) > 0.1


def test_turning_resistance_lowers_the_speed_as_harmonic_balance_says():
    means = {}
    for c_w in (C_W, 0.0):
        r = growth.fit_growth(sleigh.load("reaction_wheel", **published(c_w)), [0.0, 0.0],
                              periods=300)
        means[c_w] = r.mean
    ratio = means[C_W] / means[0.0]
    predicted = harmonic_balance(**published(C_W)) / harmonic_balance(**published(0.0))
    assert ratio < 1
    assert abs(ratio / predicted - 1) < published()["gamma_s"] / 2


def test_dimensional_form_gives_the_same_speed():
    """The dimensional law (m_s, b, I_z, J_r, ...) on its own generated code: the mean forward
    speed v1 is b Omega times the dimensionless mean, whatever the rotor's J_r."""
    dimless = growth.fit_growth(sleigh.load("reaction_wheel", **published()), [0.0, 0.0],
                                periods=300)
    for J_r in (0.001, 0.005):
        d = sleigh.load("reaction_wheel", form="dimensional", m_s=MASS, b=B, I_z=I_Z, J_r=J_r,
                        A=AMP, Omega=OMEGA, c_s=C_S, c_w=C_W)
        res = growth.fit_growth(d, [0.0, 0.0], periods=300)
        assert res.saturates
        assert res.mean_v1 == pytest.approx(B * OMEGA * dimless.mean, rel=1e-6)


@pytest.mark.parametrize("beta,epsilon", [(MASS * B**2 / I_TOT, AMP / (I_TOT * OMEGA**2)),
                                          (0.4, 1.0)])
def test_without_friction_the_speed_grows_like_tau_one_third(beta, epsilon):
    s = sleigh.load("reaction_wheel", beta=beta, gamma_s=0.0, gamma_w=0.0, epsilon=epsilon)
    res = growth.fit_growth(s, [0.0, 0.0], periods=2000)
    assert res.accelerating and not res.saturates
    lo, hi = res.interval
    half = (hi - lo) / 2
    # the averaged law on the same samples and window: its exponent and prefactor are what
    # the fit should find at these times (1/3 and C only as tau -> oo)
    sel = res.tau >= res.fit_from
    pred = power_law_fit(res.tau[sel], averaged(res.tau[sel], beta, epsilon))
    assert abs(res.exponent - pred["exponent"]) < 3 * half, (res.exponent, pred["exponent"], half)
    # the local exponent drifts down towards 1/3 (not converged at these times), and the
    # averaged law drifts the same way, window by window
    np.testing.assert_allclose(res.window_exponents, pred["window_exponents"], atol=3 * half)
    assert res.window_exponents[0] > res.window_exponents[-1] > 1 / 3
    # the prefactor's error follows from the exponent's: d log C = dk * <log tau>
    dlogC = 3 * half * np.mean(np.log(res.tau[sel]))
    assert abs(np.log(res.prefactor / pred["prefactor"])) < dlogC
    # the interval is narrow enough to tell 1/3 from the neighbouring laws
    assert not lo <= 0.25 <= hi and not lo <= 0.5 <= hi and half < 0.01
    asymptotic = (3 * epsilon**2 / (2 * beta**2)) ** (1 / 3)
    assert pred["exponent"] - 1 / 3 < 0.01
    assert abs(pred["prefactor"] / asymptotic - 1) < 0.05


def test_cycle_length_finds_the_period_of_the_map():
    n = 40
    fixed = np.ones((n, 2))
    assert growth.cycle_length(fixed) == 1
    two = np.tile([[1.0, 2.0], [3.0, -1.0]], (n // 2, 1))
    assert growth.cycle_length(two) == 2
    growing = np.column_stack([np.arange(n) ** (1 / 3), np.zeros(n)])
    assert growth.cycle_length(growing) == 0
    creeping = fixed + np.linspace(0, 1e-3, n)[:, None]      # converges too slowly to tell
    assert growth.cycle_length(creeping) == 0


NEW_LAWS = {
    "reaction_wheel": ["-p", "beta=0.7758620689655172", "-p", "gamma_s=0.022666666666666668",
                       "-p", "gamma_w=0.45977011494252873", "-p", "epsilon=1.6551724137931034"],
    "snakeboard_rotor": ["-p", "alpha=0.5", "-p", "delta=0.3", "-p", "mu=0.64", "-p", "J=0.25",
                         "-p", "kappa=0.1"],
    "deforming_rod": ["-p", "alpha=0.5", "-p", "delta=0.2", "-p", "mu=0.3", "-p", "J=1.0",
                      "-p", "iota=0.05", "-p", "theta0=0.8"],
}
COMMANDS = {
    "simulate": ["--periods", "5"],
    "lyapunov": ["--periods", "40", "--transient", "5"],
    "poincare": ["--periods", "20"],
    "growth": ["--periods", "40"],
    "diffusion": ["--periods", "3"],
}


@pytest.mark.parametrize("law", sorted(NEW_LAWS))
@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_every_analysis_runs_on_the_new_laws(capsys, law, command):
    import json

    from sleigh import cli

    rc = cli.main([command, law, *NEW_LAWS[law], *COMMANDS[command], "--json"])
    out = capsys.readouterr().out
    assert rc == 0, out
    data = json.loads(out)
    assert data
    if command == "lyapunov":
        assert np.isfinite(data["exponents"]).all()
        # the spectrum sums to the mean divergence, friction included
        assert sum(data["exponents"]) == pytest.approx(data["divergence_mean"], abs=1e-6)
