"""The integration core of the analyses (sleigh.tangent.sampled, sleigh.tangent.variational):
the compiled flow kernel against DOP853 and against the numpy fallback, the default steps
against the 1e-9 map-error target, every analysis without a compiler, and the Lyapunov
defaults for short runs."""

from __future__ import annotations

import math

import numpy as np
import pytest

import sleigh
from sleigh.analysis import contact, diffusion, growth, poincare, scattering
from sleigh.analysis.lyapunov import lyapunov_spectrum
from sleigh.core.errors import SleighError
from sleigh.tangent import compiled, sampled, variational

TWO_PI = 2 * math.pi
FIG22 = dict(alpha=0.5, delta=0.3, mu=0.64, J=0.25)
FIG50 = dict(alpha=0.5, delta=0.3, mu=0.25, J=0.25)
FIG55 = dict(alpha=0.95, delta=0.3, mu=0.1, J=0.25)
FIG07 = dict(alpha=1 / 3, delta=0.0, J=1 / 16, mu=1 / 4)
FIG20 = dict(alpha=0.0, delta=0.0, J=1 / 16, mu=1 / 4)
SCATT = dict(alpha=0.0, delta=0.3, mu=0.6, J=0.7)
needs_compiled = pytest.mark.skipif(compiled.unavailable_reason() is not None,
                                    reason=str(compiled.unavailable_reason()))


def _orbit(params, y0, count):
    s = sleigh.load("transverse", **params)
    smp = sampled.sample_flow(s, np.array([y0]), periods=3 * count, T=TWO_PI,
                              method="DOP853", rtol=1e-12, atol=1e-14)
    return s, smp.y[::3, 0]


@needs_compiled
def test_compiled_configuration_path_agrees_with_dop853():
    """State and (phi, X, Y) after 5 periods on the fig22 attractor. The default steps give a
    one-period map error <= 2e-10 there (test below); the orbit is chaotic with exponent
    0.11 per unit time, so 5 periods amplify an error by at most about
    exp(0.11 * 2 pi * 5) ~ 32: the difference must stay below 5 * 32 * 2e-10 ~ 3e-8, and
    is checked at 1e-7 (the DOP853 reference at rtol 1e-12 is ~1e-11 off)."""
    s = sleigh.load("transverse", **FIG22)
    y0 = np.array([[0.0, 0.3], [0.2, -0.1], [1.0, 0.4]])
    q0 = np.array([[0.0, 0.0, 0.0], [0.5, 1.0, -1.0], [0.0, 0.0, 0.0]])
    a = sampled.sample_flow(s, y0, periods=5, T=TWO_PI, q0=q0, backend="compiled")
    b = sampled.sample_flow(s, y0, periods=5, T=TWO_PI, q0=q0, method="DOP853",
                            rtol=1e-12, atol=1e-14)
    assert a.backend == "compiled" and a.steps_per_period == sampled.STEPS_PER_PERIOD
    assert a.y.shape == (6, 3, 2) and a.q.shape == (6, 3, 3)
    np.testing.assert_allclose(a.y, b.y, rtol=0, atol=1e-7)
    np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-7)
    assert np.abs(a.q[-1, 0, 1:]).max() > 0.1  # the contact point did move


@needs_compiled
def test_numpy_fallback_agrees_with_compiled():
    """The same RK8 steps in numpy and in C differ by rounding only (one step's rounding
    ~1e-16, amplified over 2 periods by a few): 1e-11 allows for it, not for a wrong step;
    samples inside the period too, batched parameters too."""
    s = sleigh.load("transverse", alpha=np.array([0.5, 0.3]), delta=0.3, mu=0.64, J=0.25)
    y0 = np.array([[0.0, 0.3], [0.1, 0.2]])
    kw = dict(periods=2, T=TWO_PI, q0=np.zeros((2, 3)), samples_per_period=4, p=s.p)
    a = sampled.sample_flow(s, y0, backend="compiled", **kw)
    b = sampled.sample_flow(s, y0, backend="numpy", **kw)
    assert (a.backend, b.backend) == ("compiled", "numpy")
    assert a.y.shape == b.y.shape == (9, 2, 2)
    np.testing.assert_allclose(a.y, b.y, rtol=0, atol=1e-11)
    np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-11)
    # the two parameter rows really differ
    assert np.abs(a.y[-1, 0] - a.y[-1, 1]).max() > 1e-3


@pytest.mark.parametrize("params,y0", [(FIG22, (0.0, 0.3)), (FIG50, (0.0, 0.4)),
                                       (FIG55, (0.0, 1.0)), (FIG07, (0.0, 0.5)),
                                       (FIG20, (0.0, 0.5)), (SCATT, (-2.0, 0.1))],
                         ids=["fig22", "fig50", "fig55", "fig07", "fig20", "scatt"])
def test_default_steps_meet_the_map_error_target(params, y0):
    """The one-period map of (y, phi, X, Y) at the default steps is within 1e-9 of DOP853 at
    rtol 1e-13 at points on the orbits of the paper's parameter sets (the numpy path where
    there is no compiler: the same steps)."""
    s, pts = _orbit(params, y0, 4)
    q0 = np.zeros((len(pts), 3))
    ref = sampled.sample_flow(s, pts, periods=1, T=TWO_PI, q0=q0, method="DOP853",
                              rtol=1e-13, atol=1e-15)
    got = sampled.sample_flow(s, pts, periods=1, T=TWO_PI, q0=q0)
    err = max(np.abs(got.y[-1] - ref.y[-1]).max(), np.abs(got.q[-1] - ref.q[-1]).max())
    assert err <= 1e-9
    # and the cheaper half of the default steps would not do everywhere: the check can fail
    if params in (FIG55, FIG07):
        half = sampled.sample_flow(s, pts, periods=1, T=TWO_PI, q0=q0,
                                   steps_per_period=sampled.STEPS_PER_PERIOD // 2)
        assert max(np.abs(half.y[-1] - ref.y[-1]).max(),
                   np.abs(half.q[-1] - ref.q[-1]).max()) > 1e-9


def test_steps_are_rounded_to_the_samples():
    assert sampled.steps_for(1) == sampled.STEPS_PER_PERIOD
    assert sampled.steps_for(48) % 48 == 0 and sampled.steps_for(48) >= sampled.STEPS_PER_PERIOD
    assert sampled.steps_for(5, 12) == 15
    with pytest.raises(SleighError, match="method 'rk4'"):
        sampled.check_method("rk4")


@needs_compiled
def test_monodromy_fixed_step_agrees_with_dop853():
    """M = dP/dy from the period map without re-orthonormalisation against the variational
    equations under DOP853: the map error at the default steps is ~1e-10, so 1e-8."""
    s = sleigh.load("transverse", **FIG50)
    rows = np.array([[0.0, 0.4], [0.3, 0.1]])
    p = np.broadcast_to(s.p, (2, 4))
    for k in (1, 2):
        ya, Ma = variational.monodromy(s, rows, p, t0=0.0, T=TWO_PI, k=k)
        yb, Mb = variational.monodromy(s, rows, p, t0=0.0, T=TWO_PI, k=k, method="DOP853")
        np.testing.assert_allclose(ya, yb, atol=1e-8)
        np.testing.assert_allclose(Ma, Mb, atol=1e-8 * max(1.0, np.abs(Mb).max()))
    # Liouville: det M = exp(int div), which is not 1 here (the law is not area-preserving)
    assert abs(np.linalg.det(Ma[0]) - 1) > 1e-3


def test_every_analysis_runs_without_a_compiler(monkeypatch):
    """SLEIGH_NO_COMPILE=1: the numpy fallback serves every analysis, with the numbers of the
    adaptive path to within the fixed steps' error (short runs and 48 steps a period, whose
    map error at fig50 is ~3e-11: the numpy path is slow)."""
    monkeypatch.setenv("SLEIGH_NO_COMPILE", "1")
    assert compiled.unavailable_reason() == "SLEIGH_NO_COMPILE is set"
    s = sleigh.load("transverse", **FIG50)
    y0 = np.array([0.0, 0.4])
    fast = dict(steps_per_period=48)
    smp = sampled.sample_flow(s, y0[None], periods=1, T=TWO_PI, **fast)
    assert smp.backend == "numpy"
    orb = poincare.stroboscopic_map(s, y0, periods=3, **fast)
    ref = poincare.stroboscopic_map(s, y0, periods=3, method="DOP853")
    np.testing.assert_allclose(orb.points, ref.points, atol=1e-8)
    g = growth.fit_growth(s, y0, periods=4, **fast)
    np.testing.assert_allclose(g.y, growth.fit_growth(s, y0, periods=4, method="DOP853").y,
                               atol=1e-8)
    cls = poincare.classify(s, np.array([[0.0, 0.4], [5e3, 0.0]]), periods=40, transient=0,
                            refine=False, steps_per_period=16)
    assert cls.kind[1] == "escape" and cls.kind[0] in poincare.CLASSES
    pp = poincare.find_periodic_point(s, [0.3, 0.1], maxiter=3, **fast)
    assert pp.iterations.size == 1 and np.all(np.isfinite(pp.monodromy))
    path = contact.contact_path(s, y0, periods=1, samples_per_period=4, **fast)
    assert path.q.shape == (5, 3) and np.all(np.isfinite(path.q))
    d = diffusion.diffusion(s, y0, segment_periods=1, segments=4, transient=0, groups=2,
                            bootstrap=0, steps_per_period=16)
    assert d.segments == 4 and np.isfinite(d.D)
    sc = sleigh.load("transverse", **SCATT)
    res = scattering.scattering_map(sc, [-1.0], method="rk8", max_periods=30, **fast)
    ref = scattering.scattering_map(sc, [-1.0], max_periods=30)
    assert res.converged[0] and ref.converged[0]
    assert abs(res.z1_plus[0] - ref.z1_plus[0]) < 1e-6
    ly = lyapunov_spectrum(s, y0, periods=2, transient=0, steps_per_period=16)
    assert ly.backend == "numpy" and ly.status == 0


def test_lyapunov_short_runs_at_the_defaults():
    """periods=2 works without a blocks argument (blocks = min(10, periods)); an explicit
    bad value is still an error naming blocks; periods=1 names periods."""
    s = sleigh.load("transverse", **FIG22)
    r = lyapunov_spectrum(s, [0.0, 0.3], periods=2, transient=1)
    assert r.status == 0 and r.blocks.shape == (2, 3)
    assert lyapunov_spectrum(s, [0.0, 0.3], periods=30, transient=0).blocks.shape == (10, 3)
    with pytest.raises(SleighError, match="blocks"):
        lyapunov_spectrum(s, [0.0, 0.3], periods=2, blocks=5)
    with pytest.raises(SleighError, match="periods"):
        lyapunov_spectrum(s, [0.0, 0.3], periods=1)


@needs_compiled
def test_blow_up_is_reported_not_silent():
    """An orbit that leaves |y| <= blowup is marked and NaN from there on; the others are
    untouched."""
    s = sleigh.load("transverse", **FIG22)
    y0 = np.array([[0.0, 0.3], [0.0, 50.0]])
    smp = sampled.sample_flow(s, y0, periods=3, T=TWO_PI, blowup=20.0)
    assert smp.status[0] == 0 and smp.status[1] != 0
    k = smp.fail_sample[1]
    assert k >= 1 and np.all(np.isnan(smp.y[k:, 1])) and np.all(np.isfinite(smp.y[:, 0]))
