"""Motion of the contact point: closed forms of section 3.1, the complex form eq15 (3.6) as
a cross-check, the four cases of fig20 and the growth of the path for alpha != 0."""

import numpy as np
import pytest

import sleigh
from sleigh.analysis import contact
from sleigh.analysis.growth import mean_growth_closed_form
from sleigh.core.errors import SleighError
from sleigh.plotting import figures

TWO_PI = 2 * np.pi
MU, J = 0.25, 1 / 16


def _theta(tau, c):
    """The continuous angle with tan(theta) = c tan(tau), theta(0) = 0."""
    return np.unwrap(np.arctan2(c * np.sin(tau), np.cos(tau)))


@pytest.mark.parametrize("alpha", [0.0, 1 / 3])
def test_closed_form_for_delta_zero(alpha):
    """Z2 = C0; Z1 = <g> tau + f(tau) and phi = Omega_0 theta(tau) - (alpha mu/(J B))
    arctan(B sin tau) (section 3.1; f as printed there, with its branches joined)."""
    C0 = 0.07
    s = sleigh.load("transverse", alpha=alpha, delta=0.0, mu=MU, J=J)
    path = contact.contact_path(s, [0.0, C0], periods=3, samples_per_period=40)
    tau = path.tau
    B2 = MU * (1 - MU) / J
    B, c = np.sqrt(B2), np.sqrt(1 + B2)
    g = mean_growth_closed_form(alpha, MU, J)
    Z1 = g * tau + MU / (J * B2) * (C0 * B * np.arctan(B * np.sin(tau))
                                    + alpha * MU * c * (tau - _theta(tau, c)))
    np.testing.assert_allclose(path.y[:, 1], C0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(path.y[:, 0], Z1, rtol=0, atol=1e-8)
    Om = contact.mean_rotation_rate(C0, MU, J)
    phi = Om * _theta(tau, c) - alpha * MU / (J * B) * np.arctan(B * np.sin(tau))
    np.testing.assert_allclose(path.phi, phi, rtol=0, atol=1e-8)


def test_fig20_cases():
    """alpha = delta = 0: velocities bounded and 2pi-periodic; Omega_0 even -> the path is
    2pi-periodic, p/q = 3/2 -> closed after 4pi only, odd -> a fixed drift per period,
    irrational -> bounded and not closed."""
    s = sleigh.load("transverse", **figures.FIG20)
    Om = np.array([w for _, w, _ in figures.FIG20_CASES])  # sqrt(2)/2, 2, 3/2, 1
    C0 = contact.c0_for_rotation(Om, MU, J)
    path = contact.contact_path(s, np.stack([0 * C0, C0], -1), periods=8, samples_per_period=32)
    k = path.period_index
    v = s.velocities(path.tau[:, None], path.y)  # (K, 4, 2)
    spp = k[1]
    np.testing.assert_allclose(v[spp:], v[:-spp], atol=1e-8)  # 2pi-periodic velocities
    np.testing.assert_allclose(path.phi[k[-1]] / path.tau[k[-1]], Om, rtol=1e-9)
    z = path.X + 1j * path.Y
    zk = z[k]
    # even: back at the origin every period
    assert np.abs(zk[:, 1]).max() < 1e-8 and np.abs(z[:, 1]).max() > 0.3
    # 3/2: closed after two periods, not after one
    assert np.abs(zk[2::2, 2]).max() < 1e-8 and np.abs(zk[1::2, 2]).min() > 0.5
    # odd: the same nonzero displacement every period
    step = np.diff(zk[:, 3])
    assert abs(step[0]) > 1.0 and np.abs(step - step[0]).max() < 1e-8
    # irrational: bounded, lobes rotated by an incommensurate angle (never back at 0)
    assert np.abs(z[:, 0]).max() < 2.0 and np.abs(zk[1:, 0]).min() > 1e-3


def test_complex_form_cross_check():
    """eq0044 (3.3) through the generated configuration against eq15 (3.6)."""
    for params, y0, periods in ((figures.FIG07, [0.0, 0.11], 5),
                                (figures.FIG22, [0.0, 0.3], 2)):
        s = sleigh.load("transverse", **params)
        a = contact.contact_path(s, y0, periods=periods, samples_per_period=16)
        b = contact.contact_path_complex(s, y0, periods=periods, samples_per_period=16)
        scale = 1 + np.abs(a.q).max()
        assert np.abs(a.q - b.q).max() < 1e-8 * scale
        np.testing.assert_allclose(a.y, b.y, atol=1e-9)


def test_complex_form_refuses_other_laws():
    s = sleigh.load("balanced", alpha=0.2, mu=0.3, J=0.5)
    with pytest.raises(SleighError, match="eq15"):
        contact.contact_path_complex(s, [0.0, 0.1])


def test_distance_grows_like_tau_or_tau_squared():
    """alpha = 1/3, delta = 0 (fig07, fig25): |z| = O(tau) for Omega_0 = 1/2, ~ tau^2 for
    Omega_0 = 1 (section 3.1, case <g> != 0)."""
    s = sleigh.load("transverse", **figures.FIG07)
    C0 = contact.c0_for_rotation(np.array([0.5, 1.0]), MU, J)
    path = contact.contact_path(s, np.stack([0 * C0, C0], -1), periods=40, samples_per_period=16)
    spp = path.period_index[1]
    r = path.distance[1:].reshape(40, spp, 2).max(axis=1)  # largest distance in each period
    tau = path.tau[path.period_index[1:]]
    late = slice(20, None)
    slopes = [np.polyfit(np.log(tau[late]), np.log(r[late, j]), 1)[0] for j in range(2)]
    assert abs(slopes[0] - 1) < 0.15 and abs(slopes[1] - 2) < 0.15


def test_figure_functions(tmp_path):
    from sleigh.plotting.figures import FIGURES, make_figure

    assert {"fig20", "fig07", "fig25", "fig50", "fig22", "fig55", "fig16", "Scatt"} <= set(FIGURES)
    fig = make_figure("fig20", periods=2)
    assert len(fig.axes) == 4
    fig.savefig(tmp_path / "f.png")
    assert (tmp_path / "f.png").read_bytes()[:4] == b"\x89PNG"
    fig = make_figure("fig22", periods=2, params={"mu": 0.6})
    assert "mu = 0.6" in fig._suptitle.get_text()
    with pytest.raises(SleighError, match="unknown parameter"):
        make_figure("fig22", periods=2, params={"nu": 1.0})
