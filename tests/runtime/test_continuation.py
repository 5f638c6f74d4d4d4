"""Continuation of periodic points (docs/continuation.md): the generated parameter
derivative against finite differences, located bifurcations against closed forms and the
period map on either side, normal forms of test maps, branch switching and escape."""

import numpy as np
import pytest

import sleigh
from sleigh.analysis import continuation as cont
from sleigh.analysis.poincare import find_periodic_point
from sleigh.core.errors import SleighError
from sleigh.tangent.parametric import ParametricMap

FIG55 = dict(alpha=0.95, delta=0.3, mu=0.1, J=0.25)


# ---------------------------------------------------------------------- dfdp generated
@pytest.mark.parametrize("law,form,values", [
    ("transverse", "dimensionless", FIG55),
    ("transverse", "dimensional", dict(m_s=1, I_s=2, d1=0.3, m_p=0.5, a=0.2, b=0.4, Omega=1.3)),
    ("reaction_wheel", "dimensional", dict(m_s=1.5, b=0.03, I_z=0.00975, J_r=0.001, A=30,
                                           Omega=10, c_s=0.85, c_w=0.5)),
])
def test_generated_parameter_jacobian_is_the_derivative(law, form, values):
    s = sleigh.load(law, form=form, **values)
    rng = np.random.default_rng(1)
    t, y = 0.7, rng.normal(size=s.dimension)
    mod, p = s.functions, s.p
    Fp = mod.parameter_jacobian(t, y, p)
    assert Fp.shape == (s.dimension, len(s.parameters))
    for j in range(len(s.parameters)):
        e = 1e-6 * max(1.0, abs(p[j]))
        up, dn = p.copy(), p.copy()
        up[j] += e
        dn[j] -= e
        fd = (mod.rhs(t, y, up) - mod.rhs(t, y, dn)) / (2 * e)
        assert np.allclose(Fp[:, j], fd, rtol=1e-6, atol=1e-8 * (1 + np.abs(fd).max()))
    # the CasADi module computes the same numbers
    ca_val = np.array(s.casadi.parameter_jacobian()(t, y, p))
    assert np.allclose(ca_val, Fp, rtol=1e-12, atol=1e-14)
    # and the period's gradient
    g = mod.period_gradient(p)
    for j in range(len(s.parameters)):
        e = 1e-6 * max(1.0, abs(p[j]))
        up, dn = p.copy(), p.copy()
        up[j] += e
        dn[j] -= e
        assert g[j] == pytest.approx((mod.period(up) - mod.period(dn)) / (2 * e), abs=1e-7)


def test_map_derivative_in_a_parameter_is_exact_for_the_discrete_map():
    """dP/dp of the RK8 map equals its central difference to the difference's own error,
    also where the period depends on the parameter (Omega, dimensional form)."""
    s = sleigh.load("transverse", form="dimensional", m_s=1, I_s=2, d1=0.3, m_p=0.5, a=0.2,
                    b=0.4, Omega=1.3)
    pm = ParametricMap(s, ("Omega", "b"))
    y, p = np.array([0.5, 0.1]), s.p.copy()
    _, M, Pp = pm.map(y, p, 2)
    for j, i in enumerate(pm.index):
        e = 1e-5
        up, dn = p.copy(), p.copy()
        up[i] += e
        dn[i] -= e
        fd = (pm.map(y, up, 2)[0] - pm.map(y, dn, 2)[0]) / (2 * e)
        assert np.allclose(Pp[:, j], fd, rtol=1e-7, atol=1e-9)
    for j in range(2):
        d = np.zeros(2)
        d[j] = 1e-5
        fd = (pm.map(y + d, p, 2)[0] - pm.map(y - d, p, 2)[0]) / 2e-5
        assert np.allclose(M[:, j], fd, rtol=1e-7, atol=1e-9)


@pytest.mark.parametrize("law,form,values,params", [
    ("transverse", "dimensionless", FIG55, ("alpha",)),
    ("transverse", "dimensional", dict(m_s=1, I_s=2, d1=0.3, m_p=0.5, a=0.2, b=0.4, Omega=1.3),
     ("Omega", "b")),
    ("reaction_wheel", "dimensional", dict(m_s=1.5, b=0.03, I_z=0.00975, J_r=0.001, A=30,
                                           Omega=10, c_s=0.85, c_w=0.5), ()),
])
def test_compiled_map_is_the_casadi_map(law, form, values, params):
    """The compiled step (CasADi's C in a loop, built into the cache) gives the numbers of
    CasADi's virtual machine, for 1 and 3 periods, with and without parameters."""
    from sleigh.tangent.toolchain import unavailable_reason

    if unavailable_reason():
        pytest.skip(unavailable_reason())
    s = sleigh.load(law, form=form, **values)
    a = ParametricMap(s, params, backend="compiled")
    b = ParametricMap(s, params, backend="casadi")
    assert (a.backend, b.backend) == ("compiled", "casadi")
    assert a._step is b._step  # built once per law, form and parameters
    y = np.random.default_rng(3).normal(scale=0.3, size=s.dimension)
    for k in (1, 3):
        for u, v in zip(a.map(y, s.p, k), b.map(y, s.p, k), strict=True):
            assert u.shape == v.shape
            assert np.allclose(u, v, rtol=1e-12, atol=1e-13)
    # a state the integration cannot follow gives NaN in both
    huge = np.full(s.dimension, 1e200)
    assert np.isnan(a.map(huge, s.p, 1)[0]).all() and np.isnan(b.map(huge, s.p, 1)[0]).all()


def test_unknown_backend_refused():
    s = sleigh.load("transverse", **FIG55)
    with pytest.raises(SleighError, match="backend: expected auto, compiled or casadi"):
        ParametricMap(s, (), backend="gpu")


def test_a_law_without_a_period_is_refused():
    s = sleigh.load("classic", m_s=1, I_s=0.5, d1=0.2, d2=0)
    with pytest.raises(SleighError, match="no period"):
        cont.continuation(s, "d1", (0.1, 0.3), point=(1, 0))


# ---------------------------------------------------------------------- test maps
def logistic(y, a):
    r, x = a[0], y[0]
    return np.array([r * x * (1 - x)]), np.array([[r * (1 - 2 * x)]]), np.array([[x * (1 - x)]])


def test_logistic_cascade_flips_normal_form_and_branch_switching():
    """Flips at r = 3 and 1 + sqrt(6) (closed forms), then 3.544090 and 3.564407
    (the known cascade); every one supercritical; the first coefficient is c = 9 exactly
    (B(q,q) = f'' = -6, (I - A)^-1 = 1/2: c = (1/2)(-6)(1/2)(-6))."""
    brs = cont.continue_map(logistic, 1, [0.6], 2.8, (2.5, 3.569), switch=3, hmax=0.01,
                            max_steps=400)
    flips = sorted(s.value for b in brs for s in b.special if s.label == "PD")
    assert flips[0] == pytest.approx(3.0, abs=1e-9)
    assert flips[1] == pytest.approx(1 + np.sqrt(6), abs=1e-9)
    assert flips[2] == pytest.approx(3.544090, abs=1e-6)
    assert flips[3] == pytest.approx(3.564407, abs=1e-6)
    assert [b.iterate for b in brs] == [1, 2, 4, 8]
    first = [s for s in brs[0].special if s.label == "PD"][0]
    assert first.coefficient == pytest.approx(9.0, rel=1e-4)
    assert all(s.criticality == "supercritical" for b in brs for s in b.special
               if s.label == "PD")
    # the switched branch is of period 2, not the fixed point again
    b2 = brs[1]
    x = b2.points[len(b2.values) // 2, 0]
    r = b2.values[len(b2.values) // 2]
    assert abs(r * x * (1 - x) - x) > 1e-3
    # Feigenbaum's ratio, as a sanity check only
    d = np.diff(flips)
    assert 4.0 < d[0] / d[1] < 5.2 and 4.4 < d[1] / d[2] < 4.9


def cubic_flip(sign):
    def fun(y, a):
        x = y[0]
        return (np.array([-(1 + a[0]) * x + sign * x**3]),
                np.array([[-(1 + a[0]) + 3 * sign * x**2]]), np.array([[-x]]))
    return fun


@pytest.mark.parametrize("sign,crit", [(1.0, "supercritical"), (-1.0, "subcritical")])
def test_flip_normal_form_sign(sign, crit):
    brs = cont.continue_map(cubic_flip(sign), 1, [0.0], -0.5, (-0.5, 0.5), direction="up")
    (pd,) = [s for s in brs[0].special if s.label == "PD"]
    assert pd.value == pytest.approx(0.0, abs=1e-10)
    assert pd.coefficient == pytest.approx(sign, rel=1e-4)
    assert pd.criticality == crit


def ns_map(d, theta=0.7):
    """z -> e^(i theta) (1 + a) z (1 + d |z|^2) in real coordinates (z = y1 + i y2): a
    Neimark-Sacker point at a = 0. Kuznetsov's coefficient is taken in the coordinate zeta
    of y = zeta q + conj(zeta q) with |q| = 1, where |y|^2 = 2 |zeta|^2: it is 2 d."""
    c, s = np.cos(theta), np.sin(theta)
    R = np.array([[c, -s], [s, c]])

    def fun(y, a):
        r2 = y @ y
        g = (1 + a[0]) * (1 + d * r2)
        P = g * (R @ y)
        dg = (1 + a[0]) * d * 2 * y
        M = g * R + np.outer(R @ y, dg)
        Pa = ((1 + d * r2) * (R @ y))[:, None]
        return P, M, Pa
    return fun


@pytest.mark.parametrize("d", [-0.5, 0.3])
def test_neimark_sacker_located_with_its_coefficient(d):
    brs = cont.continue_map(ns_map(d), 2, [0.0, 0.0], -0.3, (-0.3, 0.3), direction="up")
    (ns,) = [s for s in brs[0].special if s.label == "NS"]
    assert ns.value == pytest.approx(0.0, abs=1e-10)
    assert ns.coefficient == pytest.approx(2 * d, rel=1e-3)
    assert ns.criticality == ("supercritical" if d < 0 else "subcritical")


def test_fold_of_a_test_map():
    """x -> x + a - x^2: fixed points x = +-sqrt(a), a fold at a = 0 (coefficient -1)."""
    def fun(y, a):
        x = y[0]
        return np.array([x + a[0] - x**2]), np.array([[1 - 2 * x]]), np.array([[1.0]])
    brs = cont.continue_map(fun, 1, [0.5], 0.25, (-1, 1))
    (lp,) = [s for s in brs[0].special if s.label == "LP"]
    assert lp.value == pytest.approx(0.0, abs=1e-10)
    assert lp.coefficient == pytest.approx(-1.0, rel=1e-4)
    b = brs[0]
    near = np.abs(b.values - 0.25) < 0.05
    assert set(b.stability[near & (b.points[:, 0] > 0)]) == {"stable"}      # 1 - 2x ~ 0
    assert set(b.stability[near & (b.points[:, 0] < 0)]) == {"unstable"}    # 1 - 2x ~ 2


def test_escape_value_of_a_closed_form():
    """P(y) = y/2 + 1/(2 (1 - a)): the fixed point y = 1/(1 - a) goes to infinity as
    a -> 1."""
    def fun(y, a):
        return (y / 2 + 1 / (2 * (1 - a[0])), np.array([[0.5]]),
                np.array([[1 / (2 * (1 - a[0])**2)]]))
    brs = cont.continue_map(fun, 1, [2.0], 0.5, (0, 2), direction="up", threshold=1e4)
    (esc,) = [s for s in brs[0].special if s.label == "escape"]
    assert esc.value == pytest.approx(1.0, abs=1e-5)
    assert brs[0].stop.startswith("escape")


# ---------------------------------------------------------------------- the paper's law
@pytest.fixture(scope="module")
def fig55():
    s = sleigh.load("transverse", **FIG55)
    return s, cont.continuation(s, "alpha", (0.5, 2.0), point=(0.768, 0.0377))


def test_fig55_branch_fold_and_escape(fig55):
    s, res = fig55
    main = res.branches[0]
    # the start is fig55's stable point (multipliers 0.9936 and 0.0071)
    i = int(np.argmin(np.abs(main.values - 0.95)))
    assert main.points[i] == pytest.approx([0.768, 0.0377], abs=2e-3)
    assert main.stability[i] == "stable"
    assert np.all(main.residuals < 1e-8)
    (lp,) = [p for p in main.special if p.label == "LP"]
    (esc,) = [p for p in main.special if p.label == "escape"]
    assert 0.85 < lp.value < 0.95 and 1.0 < esc.value < 1.1
    # either side of the fold, by the adaptive period map (an independent integrator):
    # above it the stable point of the branch
    j = int(np.argmin(np.where(main.points[:, 0] > 0, np.abs(main.values - lp.value - 2e-3),
                               np.inf)))
    above = find_periodic_point(s.with_parameters(alpha=lp.value + 2e-3), main.points[j],
                                method="DOP853", max_distance=0.5)
    below = find_periodic_point(s.with_parameters(alpha=lp.value - 2e-3), lp.point,
                                method="DOP853", max_distance=0.5)
    assert bool(above.converged) and above.point[0] > 1e-3 and above.stability == "stable"
    # below it only the point on the line of symmetry Z1 = 0 (of Z1 -> -Z1, tau -> -tau)
    # is left, with its multipliers on the unit circle: the fold of the branch is also its
    # branch point with the symmetric points (LP and BP at one value)
    assert not bool(below.converged) or (abs(below.point[0]) < 1e-6
                                         and below.stability == "neutral")
    (bp,) = [p for p in main.special if p.label == "BP"]
    assert bp.value == pytest.approx(lp.value, abs=1e-6)
    # the escape: from the last point of the branch (Z1 ~ 50) the orbit falls back towards
    # the fixed point below the estimate and grows above it, period after period
    from sleigh.analysis.poincare import stroboscopic_map
    y = main.points[-1]
    lo = stroboscopic_map(s.with_parameters(alpha=esc.value - 0.01), y, periods=40)
    hi = stroboscopic_map(s.with_parameters(alpha=esc.value + 0.01), y, periods=40)
    assert np.all(np.diff(lo.points[5:, 0]) < 0)
    assert np.all(np.diff(hi.points[5:, 0]) > 0)


def test_dissipative_limit_cycle_continued_in_omega():
    s = sleigh.load("reaction_wheel", form="dimensional", m_s=1.5, b=0.03, I_z=0.00975,
                    J_r=0.001, A=30, Omega=10, c_s=0.85, c_w=0.5)
    res = cont.continuation(s, "Omega", (5, 20), y0=(0, 0))
    b = res.branches[0]
    assert b.values.min() == pytest.approx(5) and b.values.max() == pytest.approx(20)
    assert set(b.stability) == {"stable"}
    i = int(np.argmin(np.abs(b.values - 10)))
    pp = find_periodic_point(s.with_parameters(Omega=float(b.values[i])), b.points[i],
                             method="DOP853")
    assert np.allclose(pp.point, b.points[i], rtol=1e-7, atol=1e-9)


@pytest.mark.parametrize("kw,match", [
    (dict(param="beta", bounds=(0, 1)), "not a parameter"),
    (dict(param="alpha", bounds=(1, 0.5)), "LO < HI"),
    (dict(param="alpha", bounds=(1.0, 2.0)), "outside the bounds"),
    (dict(param="alpha", bounds=(0.5, 2.0), point=(1, 2, 3)), "expected 2 components"),
    (dict(param="alpha", bounds=(0.5, 2.0), iterate=0), "positive whole"),
])
def test_bad_arguments_one_line(kw, match):
    s = sleigh.load("transverse", **FIG55)
    with pytest.raises(SleighError, match=match):
        cont.continuation(s, kw.pop("param"), kw.pop("bounds"), **kw)


def test_switching_keeps_up_with_crowding_flips():
    """Deeper in the logistic cascade the flips are 1e-4 apart and less: each doubled branch
    is entered where it is still stable, so no flip is skipped (r_5 = 3.568759,
    r_6 = 3.569692, the known cascade)."""
    brs = cont.continue_map(logistic, 1, [0.6], 2.8, (2.5, 3.5699), switch=5, hmax=0.01,
                            max_steps=400)
    flips = sorted(s.value for b in brs for s in b.special if s.label == "PD")
    assert [b.iterate for b in brs] == [1, 2, 4, 8, 16, 32]
    assert flips[4] == pytest.approx(3.568759, abs=2e-6)
    assert flips[5] == pytest.approx(3.569692, abs=2e-6)


def rotation(y, a):
    """A rotation by ``a`` about the fixed point 0: its multipliers exp(+-ia) stay on the
    unit circle."""
    c, s = np.cos(a[0]), np.sin(a[0])
    R = np.array([[c, -s], [s, c]])
    return R @ y, R, (np.array([[-s, -c], [c, -s]]) @ y).reshape(2, 1)


def test_no_neimark_sacker_on_the_unit_circle():
    """Along a branch of elliptic points (a conservative or reversible law's symmetric
    points) det(M) - 1 is zero but for rounding: its sign changes are not bifurcations."""
    a = np.linspace(0.5, 2.5, 200)
    dets = np.array([np.linalg.det(rotation(np.zeros(2), [x])[1]) - 1 for x in a])
    assert np.any(dets > 0) and np.any(dets < 0)  # the rounding the test guards against
    (b,) = cont.continue_map(rotation, 2, [0.0, 0.0], 0.5, (0.5, 2.5), hmax=0.01,
                             max_steps=400)
    assert b.values.max() == pytest.approx(2.5)
    assert set(b.stability) == {"neutral"}
    assert [s for s in b.special if s.label == "NS"] == []
