"""sleigh.load: parameter checks and the bridge to the generated code."""

from __future__ import annotations

import numpy as np
import pytest

import sleigh
from sleigh import ParameterError, SleighError

from .. import paper

PAPER = dict(alpha=0.5, delta=0.3, mu=0.64, J=0.25)


def test_load_defaults_to_the_dimensionless_form():
    s = sleigh.load("transverse", **PAPER)
    assert s.form == "dimensionless" and s.state == ("Z1", "Z2") and s.time == "tau"
    assert s.period == pytest.approx(2 * np.pi)
    d = sleigh.load("classic", m_s=1.0, I_s=2.0, d1=0.3, d2=0.1)
    assert d.form == "dimensional" and d.period is None


def test_dimensional_period():
    s = sleigh.load("transverse", form="dimensional", m_s=1.0, I_s=1.0, d1=0.2, m_p=0.5,
                    a=0.1, b=0.3, Omega=4.0)
    assert s.period == pytest.approx(2 * np.pi / 4.0)
    assert s.parameters == ("m_s", "I_s", "d1", "m_p", "a", "b", "Omega")


@pytest.mark.parametrize("kw,fragments", [
    (dict(PAPER, J=None), ["missing parameter(s) J"]),
    (dict(PAPER, beta=1.0), ["unknown parameter(s) beta", "expected: alpha, delta, mu, J"]),
    (dict(PAPER, mu=float("inf")), ["parameter mu", "finite"]),
    (dict(PAPER, mu="x"), ["parameter mu", "expected a number"]),
    (dict(PAPER, mu=1.2), ["mu", "physical region", "(1 - mu)/mu > 0"]),
    (dict(PAPER, mu=-0.1), ["mu", "physical region"]),
    (dict(PAPER, alpha=-0.3), ["alpha", "delta", "physical region", "centre of mass"]),
])
def test_bad_parameters_are_refused_with_one_line(kw, fragments):
    kw = {k: v for k, v in kw.items() if v is not None}
    with pytest.raises(ParameterError) as info:
        sleigh.load("transverse", **kw)
    msg = str(info.value)
    assert "\n" not in msg
    for f in fragments:
        assert f in msg, msg


@pytest.mark.parametrize("alpha,delta,mu,J", [
    (0.5, 0.3, 0.64, 0.25), (0.95, 0.3, 0.1, 0.25), (0.0, 0.0, 0.25, 1 / 16),
    (1 / 3, 0.0, 0.25, 1 / 16), (-0.5, 0.3, 0.3, 0.25), (2.0, 0.3, 0.3, 0.25),
    (0.5, 0.3, 0.25, 0.25),
])
def test_physical_region_matches_eqN(alpha, delta, mu, J):
    """The derived region (from m_s, I_s > 0 and I_s - m_s d1^2 > 0) agrees with the paper's
    eqN (3.4) with 0 < mu < 1 at the paper's figure parameters (two of which, fig42's
    alpha = -0.5 and alpha = 2, lie outside it)."""
    inside = paper.eqN(alpha, delta, mu, J) > 0 and 0 < mu < 1 and J > 0
    if inside:
        sleigh.load("transverse", alpha=alpha, delta=delta, mu=mu, J=J)
    else:
        with pytest.raises(ParameterError):
            sleigh.load("transverse", alpha=alpha, delta=delta, mu=mu, J=J)
    s = sleigh.load("transverse", alpha=alpha, delta=delta, mu=mu, J=J, allow_unphysical=True)
    assert np.all(np.isfinite(s.rhs(0.3, [0.1, 0.2])))


def test_batch_region_check_names_the_index():
    with pytest.raises(ParameterError, match=r"batch index \(1,\)"):
        sleigh.load("transverse", alpha=np.array([0.5, 2.0]), delta=0.3, mu=0.64, J=0.25)


def test_unknown_law_and_form():
    with pytest.raises(SleighError, match="not generated"):
        sleigh.load("nope")
    with pytest.raises(SleighError, match="no dimensionless form"):
        sleigh.load("classic", form="dimensionless", m_s=1, I_s=1, d1=0, d2=0)


def test_rhs_matches_eq04_numerically():
    s = sleigh.load("transverse", **PAPER)
    rng = np.random.default_rng(0)
    for _ in range(5):
        tau, z1, z2 = rng.uniform(-3, 3, 3)
        D = 0.25 + 0.64 * 0.36 * np.sin(tau) ** 2
        w = z2 - 0.5 * 0.64 * np.cos(tau)
        want = [w * (0.3 * w + 0.64 * np.cos(tau) * D) / D**2, -0.3 * w * z1 / D]
        np.testing.assert_allclose(s.rhs(tau, [z1, z2]), want, rtol=1e-13)


def test_laws_lists_every_shipped_law():
    assert set(sleigh.laws()) >= {"transverse", "longitudinal", "balanced", "rotor",
                                  "two_masses", "classic"}
