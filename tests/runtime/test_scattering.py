"""The scattering map Pi(eps, tau0): Z1^- -> Z1^+ for alpha = 0 (section 3.2)."""

import numpy as np
import pytest

import sleigh
from sleigh.analysis import scattering
from sleigh.core.errors import SleighError
from sleigh.plotting import figures


@pytest.fixture(scope="module")
def system():
    return sleigh.load("transverse", **figures.SCATT)


def test_large_z1_approaches_the_symmetry(system):
    """eq2413: Z1^+ ~ -Z1^- for large |Z1^-|."""
    z = -np.array([10.0, 50.0, 100.0, 200.0])
    for tau0 in (0.0, np.pi / 5):
        res = scattering.scattering_map(system, z, tau0=tau0)
        assert res.converged.all()
        rel = np.abs(res.delta) / np.abs(z)
        assert rel[1:].max() < 0.03
        assert rel[-1] < 0.01


def test_lands_on_the_positive_half_line(system):
    """Proposition of section 3.2: from near an unstable point (Z1^- < 0) the orbit tends to
    a stable one, Z1^+ > 0; Z2 stays positive."""
    z = np.linspace(-4.0, -0.25, 9)
    res = scattering.scattering_map(system, z, tau0=0.3)
    assert res.converged.all() and (res.z1_plus > 0).all()
    np.testing.assert_allclose(res.delta, res.z1_plus + z)


def test_positive_start_stays(system):
    res = scattering.scattering_map(system, [0.5, 2.0])
    assert res.converged.all()
    np.testing.assert_allclose(res.z1_plus, [0.5, 2.0], atol=1e-6)


def test_numerically_converged(system):
    z = np.array([-0.5, -2.0, -20.0])
    a = scattering.scattering_map(system, z)
    b = scattering.scattering_map(system, z, rtol=1e-12)
    np.testing.assert_allclose(a.z1_plus, b.z1_plus, rtol=1e-8)


def test_needs_an_invariant_line():
    s = sleigh.load("transverse", alpha=0.1, delta=0.3, mu=0.6, J=0.7)
    with pytest.raises(SleighError, match="invariant"):
        scattering.scattering_map(s, [-1.0])


def test_not_converged_is_reported(system):
    res = scattering.scattering_map(system, [-1e-3], max_periods=5)
    assert not res.converged[0] and res.periods[0] == 5
