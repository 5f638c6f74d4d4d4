"""Stroboscopic map, periodic points, multipliers and classification against known answers."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import sleigh
from sleigh.analysis import poincare
from sleigh.core.errors import SleighError

TWO_PI = 2 * np.pi
FIG22 = {"alpha": 0.5, "delta": 0.3, "mu": 0.64, "J": 0.25}
FIG50 = {"alpha": 0.5, "delta": 0.3, "mu": 0.25, "J": 0.25}
SCATT = {"alpha": 0.0, "delta": 0.3, "mu": 0.6, "J": 0.7}


def test_identity_map_for_alpha_delta_zero():
    """alpha = delta = 0: <g> = 0 and Z2 is conserved, so every point is a fixed point of
    the period map (Z1 = f(tau) is 2pi-periodic) and both multipliers are 1."""
    s = sleigh.load("transverse", alpha=0.0, delta=0.0, mu=0.25, J=1 / 16)
    y = np.array([[0.3, 0.1], [-1.0, 0.5], [2.0, -0.3], [0.0, 0.0]])
    for t0 in (0.0, 1.3):
        assert np.abs(poincare.period_map(s, y, t0=t0) - y).max() < 1e-9
    img, M = poincare.monodromy(s, y)
    assert np.abs(M - np.eye(2)).max() < 1e-8
    pp = poincare.find_periodic_point(s, y)
    assert pp.converged.all() and (pp.iterations == 0).all()
    assert np.abs(pp.multipliers - 1).max() < 1e-8
    assert set(pp.stability) == {"neutral"}


def _line_multiplier(z1, delta, mu, J):
    # on Z2 = 0 the variational equation of Z2 is dZ2/dtau = -delta Z1 Z2 / Delta(tau), and
    # int_0^{2pi} dtau / (J + mu (1 - mu) sin^2 tau) = 2 pi / sqrt(J (J + mu (1 - mu)))
    return np.exp(-TWO_PI * delta * z1 / np.sqrt(J * (J + mu * (1 - mu))))


def test_line_of_fixed_points_and_its_multipliers():
    """alpha = 0, delta > 0: Sigma_s = {Z2 = 0} is filled with fixed points with
    multipliers 1 and exp(-2 pi delta Z1 / sqrt(J (J + mu (1 - mu)))): stable for Z1 > 0,
    unstable for Z1 < 0 (section 3.2)."""
    s = sleigh.load("transverse", **SCATT)
    z1 = np.array([-1.0, -0.5, 0.5, 1.0])
    y = np.stack([z1, 0 * z1], -1)
    assert np.abs(poincare.period_map(s, y) - y).max() < 1e-12
    pp = poincare.find_periodic_point(s, y)
    expected = _line_multiplier(z1, SCATT["delta"], SCATT["mu"], SCATT["J"])
    mul = np.sort(np.abs(pp.multipliers), axis=-1)
    other = np.where(expected < 1, mul[:, 0], mul[:, 1])
    one = np.where(expected < 1, mul[:, 1], mul[:, 0])
    np.testing.assert_allclose(other, expected, rtol=1e-8)
    np.testing.assert_allclose(one, 1.0, atol=1e-8)


def test_newton_lands_on_the_line_of_fixed_points():
    s = sleigh.load("transverse", **SCATT)
    pp = poincare.find_periodic_point(s, [0.5, 0.01])
    assert pp.converged and abs(pp.point[1]) < 1e-8
    lam = _line_multiplier(pp.point[0], SCATT["delta"], SCATT["mu"], SCATT["J"])
    np.testing.assert_allclose(np.sort(np.abs(pp.multipliers)), [lam, 1.0], rtol=1e-7)


def test_monodromy_matches_finite_differences_and_liouville():
    """The variational equations against central differences of the map, and
    det M = exp(int div dtau) (Liouville)."""
    s = sleigh.load("transverse", **FIG22)
    y = np.array([0.2, 0.3])
    img, M = poincare.monodromy(s, y)
    h = 1e-5
    fd = np.empty((2, 2))
    for j in range(2):
        e = np.zeros(2)
        e[j] = h
        fd[:, j] = (poincare.period_map(s, y + e) - poincare.period_map(s, y - e)) / (2 * h)
    np.testing.assert_allclose(M, fd, rtol=1e-6, atol=1e-7)

    def f(t, u):
        return np.append(s.rhs(t, u[:2]), s.divergence(t, u[:2]))

    sol = solve_ivp(f, (0, TWO_PI), [*y, 0.0], method="DOP853", rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(img, sol.y[:2, -1], rtol=1e-8)
    np.testing.assert_allclose(np.log(np.linalg.det(M)), sol.y[2, -1], rtol=1e-7, atol=1e-9)


def test_involution_maps_forward_to_backward_orbits():
    """Z1 -> -Z1, tau -> -tau (Inv01): P^{-1}(R y) = R P(y) for the map at t0 = 0."""
    R = np.array([-1.0, 1.0])
    for params in (FIG22, FIG50):
        s = sleigh.load("transverse", **params)
        y = np.array([[0.3, 0.2], [-0.7, 0.1], [0.1, -0.4]])
        forward = poincare.period_map(s, y)
        backward = poincare.period_map(s, R * y, k=-1)
        np.testing.assert_allclose(backward, R * forward, rtol=1e-8, atol=1e-9)


def test_batched_parameters_match_single_runs():
    s = sleigh.load("transverse", alpha=[0.5, 0.5], delta=0.3, mu=[0.64, 0.25], J=0.25)
    y = np.array([[0.0, 0.3], [0.0, 0.2]])
    both = poincare.period_map(s, y, k=2)
    for i, mu in enumerate((0.64, 0.25)):
        one = poincare.period_map(sleigh.load("transverse", alpha=0.5, delta=0.3, mu=mu,
                                              J=0.25), y[i], k=2)
        np.testing.assert_allclose(both[i], one, rtol=1e-9, atol=1e-11)


def test_blow_up_is_reported_per_trajectory():
    """A singular denominator (mu = 2, J = 1: J + mu (1 - mu) sin^2 tau vanishes) makes one
    trajectory fail; the other row of the stack is unaffected."""
    s = sleigh.load("transverse", alpha=0.5, delta=0.3, mu=[0.64, 2.0], J=[0.25, 1.0],
                    allow_unphysical=True)
    orb = poincare.stroboscopic_map(s, [[0.0, 0.3], [0.0, 0.3]], periods=3, rtol=1e-8,
                                    atol=1e-10)
    assert orb.failed.tolist() == [False, True]
    assert np.isfinite(orb.points[:, 0]).all()
    good = poincare.period_map(sleigh.load("transverse", **FIG22), [0.0, 0.3], k=3,
                               rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(orb.points[-1, 0], good, rtol=1e-6)


def test_escape_by_threshold():
    s = sleigh.load("transverse", alpha=1 / 3, delta=0.0, mu=0.25, J=1 / 16)
    orb = poincare.stroboscopic_map(s, [0.0, 0.1], periods=40, threshold=3.0)
    # Z1 = <g> tau with <g> = -1/9: |Z1| passes 3 after 5 periods (2 pi * 5 / 9 = 3.49)
    assert orb.escaped and orb.escape_period == 5
    assert np.isnan(orb.points[6:]).all()


def test_classification_of_known_orbits():
    """One stacked run over batched parameters: the strange attractor of fig22
    (lambda1 ~ 0.11 in the paper), the quasi-periodic orbit of fig50, the identity map
    (periodic, period 1, multipliers 1), linear growth for delta = 0 (escape), and an orbit
    falling onto the stable half of the line of fixed points (periodic, period 1)."""
    rows = [  # alpha, delta, mu, J, y0
        (0.5, 0.3, 0.64, 0.25, (0.0, 0.3)),
        (0.5, 0.3, 0.25, 0.25, (0.0, 0.2)),
        (0.0, 0.0, 0.25, 1 / 16, (0.2, 0.3)),
        (1 / 3, 0.0, 0.25, 1 / 16, (0.0, 0.1)),
        (0.0, 0.3, 0.6, 0.7, (1.0, 0.05)),
    ]
    a, d, mu, J, y0 = (np.array(c) for c in zip(*rows, strict=True))
    s = sleigh.load("transverse", alpha=a, delta=d, mu=mu, J=J)
    c = poincare.classify(s, y0, periods=120, transient=30, rtol=1e-7, atol=1e-9)
    assert c.kind.tolist() == ["chaotic", "quasi-periodic", "periodic", "escape", "periodic"]
    assert 0.07 < c.lyapunov[0] < 0.16
    assert abs(c.lyapunov[1]) < 0.01
    assert c.period[2] == 1 and c.period[4] == 1
    pp = c.periodic_points[2]
    assert pp["converged"] and np.allclose(pp["multipliers"]["abs"], 1.0, atol=1e-6)
    pp = c.periodic_points[4]
    assert pp["converged"] and abs(pp["point"][1]) < 1e-6
    assert "grows" in c.reason[3]


def test_bad_arguments():
    s = sleigh.load("transverse", **FIG22)
    with pytest.raises(SleighError, match="periods"):
        poincare.stroboscopic_map(s, [0, 0.3], periods=0)
    with pytest.raises(SleighError, match="2 components"):
        poincare.period_map(s, [0, 0.3, 1.0])
    with pytest.raises(SleighError, match="no excitation period"):
        poincare.period_map(sleigh.load("classic", m_s=1, I_s=0.5, d1=0.2, d2=0), [1, 0])


# ---------------------------------------------------------------------- honest verdicts
def test_classification_reports_start_points_and_uses_standard_errors():
    """The orbits are reported by the points they started from (not their first recorded
    iterate after the transient), and each bounded, non-returning orbit's class follows from
    its exponent in units of its standard error: chaotic above t_{0.999, 9} = 4.30, quasi-
    periodic within t_{0.975, 9} = 2.26, unresolved between or when the block means drift.
    fig55's orbit, creeping onto a fixed point, has an exponent 35 standard errors above 0
    over this run, but its block means drift: unresolved, not chaotic."""
    rows = [(0.5, 0.3, 0.64, 0.25, (0.0, 0.3)), (0.5, 0.3, 0.25, 0.25, (0.0, 0.2)),
            (0.5, 0.3, 0.25, 0.25, (0.0, 0.4)), (0.95, 0.3, 0.1, 0.25, (0.0, 1.0))]
    a, d, mu, J, y0 = (np.array(c) for c in zip(*rows, strict=True))
    s = sleigh.load("transverse", alpha=a, delta=d, mu=mu, J=J)
    c = poincare.classify(s, y0, periods=120, transient=30, rtol=1e-7, atol=1e-9)
    out = c.as_dicts()
    np.testing.assert_array_equal([o["start"] for o in out], y0)
    assert not np.allclose(c.orbits.points[0], y0)  # the first recorded iterate differs
    hi, zero = 4.297, 2.262
    for o in out:
        ratio = o["lyapunov"] / o["lyapunov_stderr"]
        if o["class"] == "chaotic":
            assert ratio > hi and abs(o["drift_t"]) <= 3.355
        elif o["class"] == "quasi-periodic":
            assert abs(ratio) <= zero
        else:
            assert o["class"] == "unresolved", o
            assert zero < abs(ratio) <= hi or abs(o["drift_t"]) > 3.355
            assert "not converged" in o["reason"]
    assert c.kind[0] == "chaotic" and c.kind[1] == "quasi-periodic"
    assert c.kind[3] == "unresolved" and c.lyapunov[3] > 20 * c.lyapunov_stderr[3]
    assert "drift" in c.reason[3]


def test_orbit_that_grows_below_the_threshold_is_escaping():
    """delta = 0, alpha = 1/3: Z1 = <g> tau grows linearly but stays far below the blow-up
    threshold over 40 periods; alpha < 0 (eq33): |Z1| grows like tau^0.4. Both are
    "escaping", never "bounded"; the strange attractor of fig22 and fig55's orbit converging
    to its fixed point are bounded."""
    s = sleigh.load("transverse", alpha=[1 / 3, -0.1, 0.5, 0.95], delta=[0.0, 0.3, 0.3, 0.3],
                    mu=[0.25, 0.3, 0.64, 0.1], J=[1 / 16, 0.25, 0.25, 0.25])
    y0 = np.array([[0.0, 0.1], [0.0, 0.3], [0.0, 0.3], [0.0, 1.0]])
    orb = poincare.stroboscopic_map(s, y0, periods=60, rtol=1e-8, atol=1e-10)
    assert not orb.escaped.any() and np.nanmax(np.abs(orb.points)) < 100
    fate, why = poincare.orbit_fates(orb)
    assert fate.tolist() == ["escaping", "escaping", "bounded", "bounded"], why
    assert "grows like tau^" in why[0]
    short = poincare.stroboscopic_map(s, y0, periods=5, rtol=1e-8, atol=1e-10)
    assert set(poincare.orbit_fates(short)[0]) == {"unknown"}


def test_newton_failure_is_not_converged():
    """delta = 0, alpha != 0 has no fixed point (P(y) - y = (2 pi <g>, 0)); a singular
    denominator (mu = 2, J = 1) gives a non-finite monodromy matrix. Neither is converged,
    and no multipliers or exponents are given."""
    s = sleigh.load("transverse", alpha=[1 / 3, 0.5], delta=[0.0, 0.3], mu=[0.25, 2.0],
                    J=[1 / 16, 1.0], allow_unphysical=True)
    pp = poincare.find_periodic_point(s, [[0.0, 0.1], [0.0, 0.3]], maxiter=8)
    assert not pp.converged.any()
    assert np.isnan(pp.multipliers).all() and np.isnan(pp.exponents).all()
    assert [d["stability"] for d in pp.as_dicts()] == ["", ""]


def test_exponents_of_periodic_points_are_log_multipliers_per_time():
    """On the line of fixed points Z2 = 0 (alpha = 0) the exponents are 0 and
    -delta Z1 / sqrt(J (J + mu (1 - mu))), exactly (log of the multiplier over 2 pi)."""
    s = sleigh.load("transverse", **SCATT)
    pp = poincare.find_periodic_point(s, [[0.5, 0.0], [1.0, 0.0]])
    assert pp.time_unit == pytest.approx(TWO_PI)
    expected = -SCATT["delta"] * np.array([0.5, 1.0]) / np.sqrt(
        SCATT["J"] * (SCATT["J"] + SCATT["mu"] * (1 - SCATT["mu"])))
    np.testing.assert_allclose(pp.exponents[:, 1], expected, rtol=1e-7)
    np.testing.assert_allclose(pp.exponents[:, 0], 0.0, atol=1e-8)
    np.testing.assert_allclose(pp.as_dicts()[1]["exponents"], pp.exponents[1])


def _verdict_by_rules(lam, se, drift, tq, t0q, low, res):
    """The rules of poincare.exponent_verdict written as one chain of tests per orbit (the
    kind only), the reference for the batched verdicts."""
    ratio = lam / se if se > 0 else (0.0 if lam == 0 else np.inf * lam)
    small = abs(lam) <= res
    if drift["drifting"]:
        return "quasi-periodic" if small and abs(drift["last"] - drift["first"]) <= res \
            else "unresolved"
    if ratio > tq and lam > low:
        return "chaotic"
    if ratio < -tq:
        return "periodic"
    if abs(ratio) <= t0q or small:
        return "quasi-periodic"
    return "unresolved"


def test_batched_verdicts_follow_the_rules_orbit_by_orbit():
    """exponent_verdicts over 4000 orbits (exponents near the thresholds, zero and NaN
    errors, drifting and not) gives each orbit the kind of the rules applied to it alone,
    and the reason exponent_verdict gives that orbit alone."""
    rng = np.random.default_rng(7)
    m = 4000
    se = np.abs(rng.normal(0.01, 0.01, m))
    se[rng.random(m) < 0.05] = 0.0
    se[rng.random(m) < 0.02] = np.nan
    lam = se * rng.uniform(-4, 4, m)
    lam[rng.random(m) < 0.05] = 0.0
    lam[rng.random(m) < 0.02] = np.nan
    res = rng.uniform(0, 0.02, m)
    low = rng.uniform(0, 0.01, m)
    first = lam + rng.normal(0, 0.02, m)
    drift = {"drifting": rng.random(m) < 0.3, "first": first,
             "last": first + rng.normal(0, 0.02, m), "t": rng.normal(0, 3, m),
             "threshold": 2.5}
    tq, t0q = 2.9, 2.3
    kinds, reasons = poincare.exponent_verdicts(lam, se, drift, tq=tq, t0q=t0q,
                                                min_exponent=low, resolution=res)
    want = [_verdict_by_rules(lam[i], se[i], {k: (v[i] if np.ndim(v) else v)
                                              for k, v in drift.items()}, tq, t0q, low[i],
                              res[i]) for i in range(m)]
    assert list(kinds) == want
    assert len(set(want)) == 4 and len(reasons) == m
    for i in rng.choice(m, 200, replace=False):
        one = poincare.exponent_verdict(float(lam[i]), float(se[i]),
                                        {k: (v[i].item() if np.ndim(v) else v)
                                         for k, v in drift.items()},
                                        tq=tq, t0q=t0q, min_exponent=float(low[i]),
                                        resolution=float(res[i]))
        assert one == (kinds[i], reasons[i])
