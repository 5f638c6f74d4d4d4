"""Lyapunov spectra against the paper (section 4) and against exact results.

Chaotic quantities are checked statistically: our estimate carries a standard error from
block means, and the paper's values are printed with two decimals and no error bar.
"""

from __future__ import annotations

import numpy as np
import pytest

import sleigh
from sleigh.analysis.lyapunov import lyapunov_spectrum
from sleigh.core import registry
from sleigh.integrate import BLOWUP, NAN, OK
from sleigh.tangent import compiled

CHART_B = dict(alpha=0.5, delta=0.3, mu=0.64, J=0.25)  # fig "chart"b and fig22
FIG50 = dict(alpha=0.5, delta=0.3, mu=0.25, J=0.25)    # fig "chart"a and fig50
HAVE_COMPILED = compiled.unavailable_reason() is None
needs_compiled = pytest.mark.skipif(not HAVE_COMPILED, reason=str(compiled.unavailable_reason()))


def test_paper_spectrum_strange_attractor():
    """lambda1 ~ 0.11, lambda2 ~ 0, lambda3 ~ -0.26 from (Z1, Z2) = (0, 0.3) (section 4).

    Tolerance: the paper gives two decimals (rounding: +-0.005) and no error bar; a run of
    the length it would have used (10**3 periods) has a standard error of about 0.004 for
    lambda1 and 0.01 for lambda3 (our block estimates), so we allow 0.015 for the paper's
    value plus three of our standard errors. With 5000 periods ours come out at about
    0.117 +- 0.001 and -0.272 +- 0.004.
    """
    s = sleigh.load("transverse", **CHART_B)
    periods = 5000 if HAVE_COMPILED else 400
    r = lyapunov_spectrum(s, [0.0, 0.3], periods=periods, transient=100, blocks=20)
    assert r.exponents.shape == (3,) and r.stderr.shape == (3,)
    assert r.status == OK
    for lam, err, paper in zip(r.exponents, r.stderr, (0.11, 0.0, -0.26), strict=True):
        assert abs(lam - paper) < 0.015 + 3 * err, (r.exponents, r.stderr)
    assert r.exponents[1] == 0.0 and r.stderr[1] == 0.0  # the exact zero of the time direction
    assert r.exponents[0] > 10 * r.stderr[0]  # chaotic: clearly positive
    # Liouville: the sum equals the time average of the generated divergence
    assert abs(r.sum_error) < 1e-6 * abs(r.divergence_mean)
    assert r.divergence_mean == pytest.approx(r.exponents.sum(), rel=1e-6)


def test_fig50_quasi_periodic_and_chaotic():
    """fig50: from (0, 0.2) quasi-periodic (lambda1 = 0), from (0, 0.4) chaotic (lambda1 > 0),
    in one batched call."""
    s = sleigh.load("transverse", **FIG50)
    periods = 2000 if HAVE_COMPILED else 200
    r = lyapunov_spectrum(s, [[0.0, 0.2], [0.0, 0.4]], periods=periods, transient=100)
    assert r.exponents.shape == (2, 3)
    quasi, chaotic = r.exponents[0], r.exponents[1]
    # on an invariant torus every exponent vanishes; the estimate decays like 1/T
    assert abs(quasi[0]) < 3 * r.stderr[0, 0] + 2e-3, (quasi, r.stderr[0])
    assert abs(quasi[2]) < 3 * r.stderr[0, 2] + 2e-3, (quasi, r.stderr[0])
    if HAVE_COMPILED:
        assert chaotic[0] > 0.01 and chaotic[0] > 5 * r.stderr[1, 0], (chaotic, r.stderr[1])
    np.testing.assert_allclose(r.sum_error, 0.0, atol=1e-9)


def test_balanced_all_exponents_zero():
    """delta = 0: Z2 is a first integral and Z1 a quadrature, so the tangent dynamics grow at
    most linearly: every exponent is zero (the estimate falls like log(T)/T)."""
    s = sleigh.load("transverse", alpha=0.3, delta=0.0, mu=0.3, J=0.25)
    periods = 500 if HAVE_COMPILED else 60
    r = lyapunov_spectrum(s, [0.0, 0.3], periods=periods, transient=0)
    T = periods * 2 * np.pi
    assert np.all(np.abs(r.exponents) < 3 * np.log(T) / T), r.exponents
    assert abs(r.divergence_mean) < 1e-14


def test_tangent_time_direction():
    """With the full (n+1)-dimensional tangent dynamics (df/dt by central differences in the
    numpy backend) the zero exponent comes out numerically and the others match."""
    s = sleigh.load("transverse", **CHART_B)
    kw = dict(periods=16, transient=4, blocks=4, steps_per_period=32, backend="numpy")
    exact = lyapunov_spectrum(s, [0.0, 0.3], **kw)
    tang = lyapunov_spectrum(s, [0.0, 0.3], time_direction="tangent", **kw)
    assert abs(tang.exponents[1]) < 0.02
    np.testing.assert_allclose(tang.exponents[[0, 2]], exact.exponents[[0, 2]], atol=2e-3)
    assert tang.divergence_mean == pytest.approx(exact.divergence_mean, rel=1e-12)
    assert abs(tang.sum_error) < 1e-8


@needs_compiled
@pytest.mark.parametrize("direction", ["exact", "tangent"])
def test_compiled_agrees_with_numpy(direction):
    """The compiled period map (C, SIMD lanes, hoisted time terms) and the numpy path give
    the same spectra on a batch with batched parameters (not a multiple of the lane width)."""
    s = sleigh.load("transverse", alpha=0.5, delta=0.3, mu=np.array([0.25, 0.64])[:, None],
                    J=0.25)
    y0 = np.stack([np.zeros(5), np.linspace(-0.4, 0.4, 5)], axis=-1)
    kw = dict(periods=6, transient=2, blocks=3, steps_per_period=40, time_direction=direction)
    a = lyapunov_spectrum(s, y0, backend="numpy", **kw)
    b = lyapunov_spectrum(s, y0, backend="compiled", **kw)
    assert a.backend == "numpy" and b.backend == "compiled"
    assert a.exponents.shape == (2, 5, 3) and b.blocks.shape == (2, 5, 3, 3)
    np.testing.assert_allclose(b.exponents, a.exponents, rtol=0, atol=1e-9)
    np.testing.assert_allclose(b.stderr, a.stderr, rtol=0, atol=1e-8)
    np.testing.assert_allclose(b.divergence_mean, a.divergence_mean, rtol=0, atol=1e-10)
    np.testing.assert_allclose(b.y_final, a.y_final, rtol=0, atol=1e-9)


def _some_parameters(system_names, form):
    """Values inside the physical region of every shipped law (a modest sleigh)."""
    dimensionless = {"alpha": 0.3, "delta": 0.2, "mu": 0.3, "J": 0.5, "eta": 0.1,
                     "eps1": 0.1, "eps2": 0.1}
    dimensional = {"m_s": 1.0, "I_s": 1.0, "d1": 0.1, "d2": 0.05, "m_p": 0.3, "a": 0.2,
                   "b": 0.3, "h": 0.1, "Omega": 1.5, "e1": 0.1, "e2": 0.05, "r": 0.2,
                   "m_1": 0.2, "a_1": 0.1, "b_1": 0.2, "m_2": 0.1, "a_2": -0.1, "h_2": 0.1,
                   "b_2": 0.15}
    table = dimensionless if form == "dimensionless" else dimensional
    return {n: table.get(n, 0.2) for n in system_names}


@needs_compiled
def test_every_shipped_law_both_backends():
    """Every generated law and form: the compiled map is built (all operations supported),
    agrees with numpy, and Liouville holds."""
    for law in sleigh.laws():
        entry = registry.find(law)
        for form in entry.forms:
            names = entry.data["forms"][form]["parameters"]
            try:
                s = sleigh.load(law, form=form, **_some_parameters(names, form))
            except sleigh.ParameterError:
                s = sleigh.load(law, form=form, allow_unphysical=True,
                                **_some_parameters(names, form))
            per = None if s.period is not None else 1.0
            kw = dict(periods=3, transient=1, blocks=3, steps_per_period=32, period=per)
            y0 = np.full(s.dimension, 0.1)
            a = lyapunov_spectrum(s, y0, backend="numpy", **kw)
            b = lyapunov_spectrum(s, y0, backend="compiled", **kw)
            assert a.status == OK, (law, form, a.message)
            np.testing.assert_allclose(b.exponents, a.exponents, atol=1e-8, err_msg=law)
            assert abs(a.sum_error) < 1e-8 * max(1.0, abs(a.divergence_mean)), (law, form)


def test_batch_shapes_and_failures():
    s = sleigh.load("transverse", **FIG50)
    y0 = np.array([[0.0, 0.2], [np.nan, 0.0], [0.0, 0.3]])
    r = lyapunov_spectrum(s, y0, periods=4, transient=1, blocks=2, backend="numpy")
    assert list(r.status) == [OK, NAN, OK]
    assert np.isnan(r.exponents[1]).all() and np.isfinite(r.exponents[[0, 2]]).all()
    assert "NaN" in r.message[1]
    # blow-up threshold: the accelerating regime alpha < 0 (eq33) passes |Z1| = 1
    acc = sleigh.load("transverse", alpha=-0.1, delta=0.3, mu=0.3, J=0.25)
    r = lyapunov_spectrum(acc, [0.0, 0.0], periods=30, transient=0, blocks=2, blowup=1.0)
    assert r.status == BLOWUP and np.isnan(r.exponents).all()
    assert "blow-up" in r.message
    d = r.to_dict()
    assert d["status"] == "blowup"


def test_singular_parameters_give_nan():
    s = sleigh.load("transverse", alpha=0.5, delta=0.3, mu=0.5, J=0.0, allow_unphysical=True)
    for backend in ["numpy"] + (["compiled"] if HAVE_COMPILED else []):
        r = lyapunov_spectrum(s, [0.0, 0.3], periods=2, transient=0, blocks=2, backend=backend)
        assert r.status == NAN, backend


def test_fallback_without_compiler(monkeypatch):
    monkeypatch.setenv("SLEIGH_NO_COMPILE", "1")
    s = sleigh.load("transverse", **FIG50)
    r = lyapunov_spectrum(s, [0.0, 0.2], periods=2, transient=0, blocks=2)
    assert r.backend == "numpy"
    with pytest.raises(sleigh.SleighError, match="not available"):
        lyapunov_spectrum(s, [0.0, 0.2], periods=2, blocks=2, backend="compiled")


def test_argument_errors():
    s = sleigh.load("transverse", **FIG50)
    with pytest.raises(sleigh.SleighError, match="blocks"):
        lyapunov_spectrum(s, [0.0, 0.2], periods=3, blocks=10)
    with pytest.raises(sleigh.SleighError, match="backend"):
        lyapunov_spectrum(s, [0.0, 0.2], periods=3, blocks=2, backend="gpu")
    with pytest.raises(sleigh.SleighError, match="initial state"):
        lyapunov_spectrum(s, [0.0], periods=3, blocks=2)


@needs_compiled
def test_compiled_interleaved_groups_agree():
    """Two interleaved groups of lanes per call (groups=2) give the same period map."""
    s = sleigh.load("transverse", **CHART_B)
    rng = np.random.default_rng(5)
    N = 21
    y = rng.normal(scale=0.3, size=(N, 2))
    args = (y, np.broadcast_to(np.eye(2), (N, 2, 2)).copy(), np.zeros(N),
            np.broadcast_to(s.p, (N, 4)).copy(), np.full(N, 2 * np.pi / 32), 3, 1e8)
    a = compiled.CompiledPeriodMap(s, steps=32, groups=1).advance(*args, block=1)
    b = compiled.CompiledPeriodMap(s, steps=32, groups=2).advance(*args, block=1)
    for u, v in zip(a, b, strict=True):
        np.testing.assert_array_equal(u, v)


def test_multiples_of_one_angle_are_found_as_one_family():
    """sin(k u) and cos(k u) for integer k (written u + u, 3 * u, -u, ...) are one family of
    the angle u; a non-integer multiple, a product of two variables and a lone sine of
    another angle are not; nor is a family of one."""
    import casadi as ca

    from sleigh.tangent.c_emitter import _angle_multiples, instructions

    t, q = ca.SX.sym("t"), ca.SX.sym("q")
    outs = [ca.sin(t), ca.cos(t + t), ca.sin(3 * t), ca.cos(-t), ca.sin(2.5 * t),
            ca.sin(t * q), ca.cos(q), ca.sin(-(2 * t + 2 * t))]
    fn = ca.Function("f", [t, q], [ca.vertcat(*outs)], {"live_variables": False})
    families = _angle_multiples(instructions(fn))
    assert len(families) == 1
    (family,) = families.values()
    assert sorted(family.values()) == [("cos", 1), ("cos", 2), ("sin", -4), ("sin", 1),
                                       ("sin", 3)]


@needs_compiled
def test_harmonics_of_one_frequency_share_one_reduction():
    """three_points moves its points at Omega, 2 Omega and 3 Omega: its table makes one sine
    and cosine pair a stage time and the harmonics by rotation, and its period maps agree
    with the numpy backend's (numpy's own sin and cos of each harmonic) to rounding; at
    phases beyond 1e6 (libm for both of the pair) to the rounding of the angle there."""
    from sleigh.tangent.numpy_map import NumpyPeriodMap

    entry = registry.find("three_points")
    names = entry.data["forms"]["dimensional"]["parameters"]
    s = sleigh.load("three_points", form="dimensional",
                    **_some_parameters(names, "dimensional"))
    pre = compiled.kernel_stats(s)["pre"]
    # one pair for each of the 11 stage times a step in the table (the 12th stage, at the
    # step's end, reads the next step's first)
    assert pre.get("sincos") == 11 and "sin" not in pre and "cos" not in pre
    rng = np.random.default_rng(3)
    N = 11
    y0 = rng.normal(scale=0.5, size=(N, 2))
    p = np.broadcast_to(s.p, (N, len(s.parameters))) * rng.uniform(0.9, 1.1, (N, 1))
    h = np.full(N, s.period / 32)
    Q = np.broadcast_to(np.eye(2), (N, 2, 2)).copy()
    for t0, tol in ((rng.uniform(0, 50, N), 1e-11), (3e6 + rng.uniform(0, 1, N), 1e-6)):
        args = (y0, Q, t0, p, h, 2, 1e8, -1)
        got = compiled.CompiledPeriodMap(s, steps=32).advance(*args)
        ref = NumpyPeriodMap(s, steps=32).advance(*args)
        for k in (0, 1, 3):  # state, tangent product, divergence integral
            err = np.max(np.abs(got[k] - ref[k]) / np.maximum(1.0, np.abs(ref[k])))
            assert err < tol, (k, err)


@needs_compiled
@pytest.mark.parametrize("law,form,direction", [("transverse", "dimensionless", "exact"),
                                                ("transverse", "dimensionless", "tangent"),
                                                ("reaction_wheel", "dimensionless", "exact")])
def test_stage_kernel_is_the_casadi_step(law, form, direction):
    """The kernel's own RK8 tableau around the hoisted field (``emit_rk``) computes what the
    whole CasADi step (``hoist=False``: nothing hoisted, the tableau inside CasADi's graph)
    does, to rounding: the product of five period maps' tangent matrices (no
    re-orthonormalisation, which would amplify rounding on a contracting map), the state and
    the divergence integral, on random states and parameters, with steps that do not make up
    the law's period (each map runs from t0 to t0 + 32 h, the end of its last step read from
    the table's end entries); and the flow kernel's states and configuration the same way.
    A wrong coefficient, stage time or table entry of the kernel moves them by far more than
    1e-12."""
    entry = registry.find(law)
    names = entry.data["forms"][form]["parameters"]
    s = sleigh.load(law, form=form, **_some_parameters(names, form))
    n, m = s.dimension, s.dimension + (direction == "tangent")
    rng = np.random.default_rng(5)
    N = 3 * compiled.LANES * compiled.GROUPS + 1  # not a whole number of blocks
    p = np.broadcast_to(s.p, (N, len(s.parameters))) * rng.uniform(0.9, 1.1, (N, 1))
    y0 = rng.normal(scale=0.5, size=(N, n))
    h = s.period / 32 * rng.uniform(0.8, 1.2, N)
    args = (y0, np.broadcast_to(np.eye(m), (N, m, m)).copy(), rng.uniform(0, 1, N), p, h, 5,
            1e8, -1)
    got = compiled.CompiledPeriodMap(s, steps=32, time_direction=direction).advance(*args)
    ref = compiled.CompiledPeriodMap(s, steps=32, time_direction=direction,
                                     hoist=False).advance(*args)
    for k in (0, 1, 3):  # state, tangent product, divergence integral
        scale = np.maximum(1.0, np.abs(ref[k]))
        assert np.max(np.abs(got[k] - ref[k]) / scale) < 1e-12, k
    q0 = rng.normal(size=(N, len(s.configuration_names)))
    flow = compiled.CompiledFlow(s, configuration=True).run(y0, q0, 0.0, p, h, 3, 32, 8, 1e8)
    flat = compiled.CompiledFlow(s, configuration=True, hoist=False).run(y0, q0, 0.0, p, h, 3,
                                                                         32, 8, 1e8)
    assert np.max(np.abs(flow[0] - flat[0]) / np.maximum(1.0, np.abs(flat[0]))) < 1e-12


@needs_compiled
def test_compiled_thread_count_is_honoured():
    """Maps of one law share the loaded library, but each keeps its own thread count: a map
    built for one thread after one for two runs on one thread, with the same result."""
    s = sleigh.load("transverse", **CHART_B)
    two = compiled.CompiledPeriodMap(s, steps=32, threads=2)
    one = compiled.CompiledPeriodMap(s, steps=32, threads=1)
    assert two.library == one.library and (two.threads, one.threads) == (2, 1)
    rng = np.random.default_rng(6)
    N = 4 * compiled.LANES * compiled.GROUPS
    args = (rng.normal(scale=0.3, size=(N, 2)), np.broadcast_to(np.eye(2), (N, 2, 2)).copy(),
            np.zeros(N), np.broadcast_to(s.p, (N, 4)).copy(), np.full(N, 2 * np.pi / 32), 2, 1e8)
    for u, v in zip(two.advance(*args), one.advance(*args), strict=True):
        np.testing.assert_array_equal(u, v)


# ---------------------------------------------------------------------- convergence
FIG55 = dict(alpha=0.95, delta=0.3, mu=0.1, J=0.25)


def test_drift_test_on_synthetic_block_means():
    """Independent normal block means: a drift is flagged at the nominal rate of 1% (2000
    series; more than 2% would be 4.5 standard deviations of the binomial count above it);
    a steady trend of one standard deviation per block always; a constant series (the exact
    zero of the time direction) and NaN rows never; fewer than 4 blocks are not tested."""
    from sleigh.analysis.stats import drift_test

    rng = np.random.default_rng(11)
    noise = rng.normal(size=(2000, 10))
    d = drift_test(noise, axis=1)
    assert d["tested"] and d["threshold"] == pytest.approx(3.355, abs=1e-3)
    assert d["drifting"].mean() <= 0.02, d["drifting"].mean()
    assert d["drifting"].mean() > 0.0  # it can fire
    trend = noise + np.arange(10)
    assert drift_test(trend, axis=1)["drifting"].all()
    flat = drift_test(np.zeros((3, 10)))
    assert not flat["drifting"].any() and np.all(flat["t"] == 0)
    assert not drift_test(np.full(10, np.nan))["drifting"]
    short = drift_test(np.arange(3.0))
    assert not short["tested"] and not short["drifting"]


@pytest.mark.parametrize("K", [4, 10, 17])
def test_block_statistics_of_a_series_are_those_of_its_row(K):
    """The drift test and the standard error of one series give the bits of its row in a
    batch, whichever axis holds the blocks (a chart's cell or a trajectory of an ensemble
    judged alone or with the others), NaN rows included; the standard error is numpy's."""
    from sleigh.analysis.stats import block_stderr, drift_row, drift_test

    rng = np.random.default_rng(K)
    B = rng.normal(size=(6, K)) + np.linspace(0, 1, K) * rng.normal(size=(6, 1))
    B[2] = np.nan
    rows, cols = drift_test(B, axis=1), drift_test(np.ascontiguousarray(B.T), axis=0)
    se_rows, se_cols = block_stderr(B, axis=1), block_stderr(B.T, axis=0)
    for i in range(6):
        one = drift_test(B[i])
        for d in (rows, cols):
            got = drift_row(d, i)
            for key in ("slope", "t", "first", "last", "drifting"):
                np.testing.assert_array_equal(got[key], one[key], err_msg=key)
        se = block_stderr(B[i])
        np.testing.assert_array_equal([se_rows[i], se_cols[i]], [se, se])
        np.testing.assert_allclose(se, np.std(B[i], ddof=1) / np.sqrt(K), rtol=1e-13)


@pytest.mark.parametrize("law,params,y0", [
    ("transverse", dict(alpha=0.5, delta=0.3, mu=0.64, J=0.25), [[0.0, 0.3], [0.1, 0.5]]),
    ("snakeboard", dict(J=1.0, j=0.2, A=0.5, B=0.7, theta=0.3), [[0.3], [1.0]])])
def test_a_trajectory_alone_gets_the_bits_of_its_row(law, params, y0):
    """Exponents, errors, block estimates and drift statistics of one trajectory equal its
    row of a batch bit for bit (the kernel's lanes are independent and every sum over the
    blocks runs in the same order), on two states and on one (the snakeboard's momentum)."""
    s = sleigh.load(law, **params)
    kw = dict(periods=40, transient=5, steps_per_period=48, check_steps=False)
    both = lyapunov_spectrum(s, np.array(y0), **kw)
    for i, y in enumerate(y0):
        one = lyapunov_spectrum(s, np.array(y), **kw)
        for key in ("exponents", "stderr", "blocks", "drift_t", "divergence_mean"):
            np.testing.assert_array_equal(getattr(one, key), getattr(both, key)[i], err_msg=key)
        assert one.message == both.message[i]


def test_stiff_fixed_point_of_fig55_is_not_converged():
    """fig55 from (0, 1): the orbit creeps onto the stable fixed point (0.768, 0.0377),
    multipliers 0.9936 and 0.0071, so lambda3 moves from -1.7 to -0.8 over the run. The
    result says "not converged" and what to do; the multipliers of the point found by Newton
    from the final state give the exponents the spectrum tends to, log|m| / (2 pi)."""
    from sleigh.analysis.poincare import find_periodic_point

    s = sleigh.load("transverse", **FIG55)
    periods = 1000 if HAVE_COMPILED else 200
    r = lyapunov_spectrum(s, [0.0, 1.0], periods=periods, transient=100)
    assert r.status == OK and not r.converged
    assert r.status_name == "not converged" and r.to_dict()["status"] == "not converged"
    assert "transient" in r.message and "--find-periodic" in r.message
    assert "lambda3" in r.message and abs(r.drift_t[2]) > 3.36
    pp = find_periodic_point(s, r.y_final)
    assert pp.converged and pp.stability == "stable"
    np.testing.assert_allclose(np.abs(pp.multipliers), [0.99360, 0.00707], atol=5e-5)
    np.testing.assert_allclose(pp.exponents, np.log(np.abs(pp.multipliers)) / (2 * np.pi))
    assert abs(r.exponents[2] - pp.exponents[1]) > 0.05  # the windowed estimate is off
    if HAVE_COMPILED:
        # once on the point the spectrum is the exact one, and converged
        late = lyapunov_spectrum(s, [0.0, 1.0], periods=1000, transient=5000)
        assert late.converged and late.message == "ok"
        np.testing.assert_allclose(late.exponents[1:], pp.exponents, atol=1e-6)


def test_accelerating_law_is_not_converged():
    """alpha < 0 (eq33): |Z1| grows without bound and lambda3 falls steadily with time;
    the standard error of the block means alone would call it a result."""
    s = sleigh.load("transverse", alpha=-0.1, delta=0.3, mu=0.3, J=0.25)
    periods = 1000 if HAVE_COMPILED else 200
    r = lyapunov_spectrum(s, [0.0, 0.0], periods=periods, transient=100)
    assert r.status == OK and not r.converged
    assert r.blocks[-1, 2] < r.blocks[0, 2] - 5 * r.stderr[2]
    assert "not converged" in r.message and r.to_dict()["converged"] is False


@needs_compiled
def test_converged_on_the_strange_attractor_statistically():
    """400 trajectories on the strange attractor of section 4: the block means of a
    chaotic orbit are nearly independent, so drift is flagged at about the nominal rate,
    1% for each of the two estimated exponents (measured: 2%). More than 5% (20 of 400)
    would be 4 standard deviations of the binomial count above 2%."""
    s = sleigh.load("transverse", **CHART_B)
    rng = np.random.default_rng(1)
    y0 = np.c_[rng.uniform(-0.05, 0.05, 400), 0.3 + rng.uniform(-0.05, 0.05, 400)]
    r = lyapunov_spectrum(s, y0, periods=200, transient=100)
    assert np.all(r.status == OK)
    assert (~r.converged).sum() <= 20, (~r.converged).sum()
    assert set(r.to_dict()["status"]) <= {"ok", "not converged"}
