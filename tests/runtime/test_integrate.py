"""Integrators on the generated code: scipy solve_ivp, CasADi CVODES, the fixed-step ensemble.

They must agree with each other on a regular (quasi-periodic) orbit, where errors do not grow
exponentially, and report blow-up and NaN for each trajectory.
"""

from __future__ import annotations

import numpy as np
import pytest

import sleigh
from sleigh.integrate import (
    BLOWUP,
    FAILED,
    NAN,
    OK,
    extended_casadi,
    extended_jacobian,
    extended_rhs,
    solve,
    solve_casadi,
    time_derivative,
)
from sleigh.integrate.ensemble import solve_ensemble

TWO_PI = 2 * np.pi
FIG50 = dict(alpha=0.5, delta=0.3, mu=0.25, J=0.25)  # quasi-periodic orbit from (0, 0.2)


@pytest.fixture(scope="module")
def quasi():
    return sleigh.load("transverse", **FIG50)


def test_extended_form(quasi):
    rng = np.random.default_rng(3)
    x = np.column_stack([rng.normal(size=(5, 2)), rng.uniform(0, 7, size=5)])
    F = extended_rhs(quasi)(0.0, x)
    assert F.shape == (5, 3)
    np.testing.assert_array_equal(F[:, 2], 1.0)
    np.testing.assert_allclose(F[:, :2], quasi.rhs(x[:, 2], x[:, :2]), rtol=0, atol=0)
    DF = extended_jacobian(quasi)(0.0, x)
    assert DF.shape == (5, 3, 3)
    np.testing.assert_array_equal(DF[:, 2], 0.0)
    np.testing.assert_allclose(DF[:, :2, :2], quasi.jacobian(x[:, 2], x[:, :2]))
    # the time column (central difference) against CasADi's exact AD of the same rhs
    import casadi

    ode = extended_casadi(quasi)
    xs = casadi.SX.sym("x", 3)
    jac = casadi.Function("j", [xs], [casadi.jacobian(ode(xs, quasi.p), xs)])
    for k in range(5):
        exact = np.array(jac(x[k]))
        np.testing.assert_allclose(DF[k], exact, rtol=1e-8, atol=1e-9)
        np.testing.assert_allclose(time_derivative(quasi, x[k, 2], x[k, :2]), exact[:2, 2],
                                   rtol=1e-8, atol=1e-9)


def test_integrators_agree(quasi):
    """solve_ivp DOP853, CVODES, solve_ivp Radau (generated Jacobian) and the RK8 ensemble
    agree to 1e-8 relative over three periods of the quasi-periodic orbit of fig50."""
    grid = np.linspace(0, 3 * TWO_PI, 13)
    y0 = [0.0, 0.2]
    ref = solve(quasi, y0, (0, grid[-1]), t_eval=grid, rtol=1e-12, atol=1e-14)
    cv = solve_casadi(quasi, y0, grid, rtol=1e-12, atol=1e-14)
    radau = solve(quasi, y0, (0, grid[-1]), t_eval=grid, method="Radau", rtol=1e-11,
                  atol=1e-13)
    ens = solve_ensemble(quasi, y0, (0, grid[-1]), steps_per_period=64, save_every=16)
    for sol in (ref, cv, radau, ens):
        assert sol.success, sol.message
        assert sol.y.shape == (13, 2)
    np.testing.assert_allclose(ens.t, grid, rtol=1e-14, atol=1e-14)
    scale = np.abs(ref.y).max()
    for sol in (cv, radau, ens):
        assert np.abs(sol.y - ref.y).max() < 1e-8 * scale, sol.method


def test_batched_parameters_and_states():
    s = sleigh.load("transverse", alpha=0.5, delta=0.3, mu=np.array([[0.25], [0.64]]), J=0.25)
    y0 = np.array([[0.0, 0.2], [0.1, 0.3], [0.0, -0.1]])
    grid = np.linspace(0, TWO_PI, 3)
    a = solve(s, y0, (0, TWO_PI), t_eval=grid)
    b = solve_casadi(s, y0, grid)
    c = solve_ensemble(s, y0, (0, TWO_PI), steps=64, save_every=32)
    for sol in (a, b, c):
        assert sol.y.shape == (2, 3, 3, 2)
        assert sol.status.shape == (2, 3)
        assert sol.success
    one = sleigh.load("transverse", alpha=0.5, delta=0.3, mu=0.64, J=0.25)
    single = solve(one, y0[1], (0, TWO_PI), t_eval=grid)
    np.testing.assert_allclose(a.y[1, 1], single.y, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(b.y, a.y, rtol=0, atol=1e-7)
    np.testing.assert_allclose(c.y, a.y, rtol=0, atol=1e-7)


def test_blowup_reported_per_trajectory():
    """alpha < 0 accelerates (eq33): Z1 passes 1 within 20 periods; alpha = 0.5 stays bounded."""
    s = sleigh.load("transverse", alpha=np.array([-0.1, 0.5]), delta=0.3, mu=0.3, J=0.25)
    T = 20 * TWO_PI
    grid = np.linspace(0, T, 21)
    sols = [solve(s, [0.0, 0.0], (0, T), t_eval=grid, blowup=1.0),
            solve_casadi(s, [0.0, 0.0], grid, blowup=1.0),
            solve_ensemble(s, [0.0, 0.0], (0, T), steps_per_period=32, save_every=32,
                           blowup=1.0)]
    for sol in sols:
        assert list(sol.status) == [BLOWUP, OK], sol.method
        assert "blow-up" in sol.message[0]
        assert sol.message[1] == "ok"
        assert 0 < sol.t_final[0] < T and sol.t_final[1] == pytest.approx(T)
        assert np.isnan(sol.y[0, -1]).all() and np.isfinite(sol.y[1]).all()
        assert not sol.success
        assert sol.summary() == {"ok": 1, "blowup": 1}


def test_nan_reported():
    """J = 0 (unphysical) makes the denominator of eq04 vanish at tau = 0: NaN, not silence."""
    s = sleigh.load("transverse", alpha=0.5, delta=0.3, mu=0.5, J=0.0, allow_unphysical=True)
    grid = np.linspace(0, 1.0, 5)
    a = solve(s, [0.0, 0.3], (0, 1.0), t_eval=grid)
    assert a.status == NAN and "NaN" in a.message
    b = solve_casadi(s, [0.0, 0.3], grid)
    assert b.status in (NAN, FAILED) and b.message != "ok"
    assert np.isnan(b.y[1:]).all()
    c = solve_ensemble(s, np.array([[0.0, 0.3]]), (0, 1.0), steps=8)
    assert c.status[0] == NAN
    good = sleigh.load("transverse", **FIG50)
    d = solve_ensemble(good, np.array([[0.0, 0.2], [np.nan, 0.0]]), (0, 1.0), steps=8)
    assert list(d.status) == [OK, NAN]
    e = solve(good, [np.nan, 0.0], (0, 1.0))
    assert e.status == NAN
    f = solve_casadi(good, [np.nan, 0.0], grid)
    assert f.status == NAN


def test_bad_initial_state(quasi):
    with pytest.raises(sleigh.SleighError, match="initial state"):
        solve(quasi, [0.0, 0.1, 0.2], (0, 1))
    with pytest.raises(sleigh.SleighError, match="t_grid"):
        solve_casadi(quasi, [0.0, 0.1], [0.0])


def test_configuration_alongside():
    """(phi, X, Y) integrated with the reduced state: the three integrators agree, and for
    the balanced case the mean rotation is that of the paper (eq1712: dphi/dtau is
    (C0 - alpha mu cos tau) / (J (1 + B**2 sin**2 tau)), whose mean is
    C0 / (J sqrt(1 + B**2)))."""
    s = sleigh.load("transverse", alpha=0.3, delta=0.0, mu=0.3, J=0.25)
    grid = np.linspace(0, 2 * TWO_PI, 9)
    a = solve(s, [0.0, 0.3], (0, grid[-1]), t_eval=grid, configuration=True, rtol=1e-12,
              atol=1e-14)
    b = solve_casadi(s, [0.0, 0.3], grid, configuration=True, rtol=1e-12, atol=1e-14)
    c = solve_ensemble(s, [0.0, 0.3], (0, grid[-1]), steps_per_period=64, save_every=16,
                       configuration=True)
    for sol in (a, b, c):
        assert sol.success and sol.q.shape == (9, 3) and sol.y.shape == (9, 2)
        np.testing.assert_allclose(sol.q, a.q, atol=1e-8)
    B2 = 0.3 * 0.7 / 0.25
    mean_rate = 0.3 / (0.25 * np.sqrt(1 + B2))
    assert a.q[-1, 0] == pytest.approx(mean_rate * grid[-1], rel=1e-9)


def test_one_status_vocabulary():
    """One enumeration of outcomes with names, shared by integrators and results; arrays of
    statuses compare with its members."""
    from sleigh.integrate import BLOWUP, NAN, OK, STATUS_NAMES, Status, check_finite

    assert [s.label for s in Status] == ["ok", "blowup", "nan", "failed"]
    assert OK is Status.OK and set(STATUS_NAMES) == set(Status)
    st = check_finite(np.array([[0.0, 1.0], [np.nan, 0.0], [1e9, 0.0]]), 1e8)
    assert list(st) == [OK, NAN, BLOWUP] and st.dtype.kind == "i"
