"""Optimal gaits (sleigh.optimize, docs/optimize.md): the NLP's derivatives against finite
differences, the optimum against a brute-force grid scan of an independent simulator (the
fixed-step RK8 ensemble integrator on the generated numpy code), the re-simulated objective
against IPOPT's, and the refusals."""

from __future__ import annotations

import numpy as np
import pytest

import sleigh
from sleigh.core.errors import ParameterError
from sleigh.integrate.ensemble import solve_ensemble
from sleigh.optimize import GaitProblem, OptimizationFailed, optimize_gait

from .nlp import check_nlp_derivatives

#: the Fedonyuk-Tallapragada sleigh of docs/rotors.md at Omega = 10 (the slow mode of the
#: period map contracts by about exp(-c_s T / m_s) = 0.70 a period, so 120 periods from rest
#: settle it to 1e-18)
FIXED = dict(m_s=1.5, I_z=0.00975, J_r=0.001, Omega=10.0, c_s=0.85, c_w=0.5)
#: the two varied parameters: the distance b of the centre of mass (the speed has an interior
#: maximum in b: it vanishes with b and falls as the inertia M b**2 grows) and the torque
#: amplitude A under the torque bound 45
VARY = {"b": (0.005, 0.05), "A": (20.0, 45.0)}


def cycle_speed(b, A, *, settle=120, steps=64):
    """Mean v1 over the limit cycle for arrays of b, A (same period): the ensemble RK8 run
    from rest for ``settle`` periods, then one period sampled at every step (the periodic
    trapezoidal rule)."""
    b, A = np.broadcast_arrays(np.asarray(b, float), np.asarray(A, float))
    s = sleigh.load("reaction_wheel", form="dimensional", **dict(FIXED, b=b, A=A))
    T = 2 * np.pi / FIXED["Omega"]
    y = solve_ensemble(s, np.zeros(b.shape + (2,)), (0.0, settle * T),
                       steps=settle * steps).y[..., -1, :]
    sol = solve_ensemble(s, y, (settle * T, (settle + 1) * T), steps=steps, save_every=1)
    P = sol.y[..., :-1, 0]
    last = sol.y[..., -1, :]
    assert np.max(np.abs(last - y)) < 1e-9 * (1 + np.max(np.abs(y)))  # settled on the cycle
    return np.mean(P, axis=-1) / FIXED["m_s"]


@pytest.fixture(scope="module")
def optimum():
    return optimize_gait("reaction_wheel", vary=VARY, fixed=FIXED, objective="mean-speed")


def test_nlp_derivatives_match_finite_differences():
    prob = GaitProblem("reaction_wheel", vary=VARY, fixed=FIXED, objective="mean-speed")
    prob.start()
    check_nlp_derivatives(prob, seed=13)


def test_optimum_beats_a_grid_scan_of_the_simulator(optimum):
    assert optimum.status == "solve succeeded"
    nb, na = 13, 5
    bs = np.linspace(*VARY["b"], nb)
    As = np.linspace(*VARY["A"], na)
    B, AA = np.meshgrid(bs, As, indexing="ij")
    U = cycle_speed(B, AA)
    i, j = np.unravel_index(np.argmax(U), U.shape)
    # at least as good as the best grid point (up to the two integrators' error)
    assert optimum.value >= U[i, j] - 1e-8 * U[i, j]
    # and within the grid's resolution of it
    assert abs(optimum.optimum["b"] - bs[i]) <= bs[1] - bs[0]
    assert abs(optimum.optimum["A"] - As[j]) <= As[1] - As[0]
    # the optimum is interior in b and on the torque bound
    assert VARY["b"][0] < optimum.optimum["b"] < VARY["b"][1]
    assert optimum.optimum["A"] == pytest.approx(45.0, abs=1e-6)
    assert "A = 45 (upper bound)" in optimum.active
    # the simulator at the optimum agrees with IPOPT's value
    u_opt = float(cycle_speed(optimum.optimum["b"], optimum.optimum["A"]))
    assert u_opt == pytest.approx(optimum.value, rel=1e-8)


def test_sensitivities_match_finite_differences_of_the_simulator(optimum):
    b, A = optimum.optimum["b"], optimum.optimum["A"]
    hb, hA = 1e-5, 1e-2
    u = cycle_speed(np.array([b + hb, b - hb, b, b]), np.array([A, A, A + hA, A - hA]))
    d_b = (u[0] - u[1]) / (2 * hb)
    d_A = (u[2] - u[3]) / (2 * hA)
    # interior in b: the derivative vanishes there; the central difference's truncation
    # error (h**2/6 times the third derivative) is about 1.4e-4 at h = 1e-5, against
    # |dU/db| of about 100 across the box
    assert abs(d_b) < 1e-3
    assert abs(optimum.sensitivity["b"]) < 1e-6
    assert optimum.sensitivity["A"] == pytest.approx(d_A, rel=1e-5)
    assert optimum.sensitivity["A"] > 0


def test_optimum_is_checked_to_second_order(optimum):
    """b is free and A on its bound: the reduced Hessian is d2<v1>/db2, negative, and agrees
    with the second difference of the independent simulator; the cycle is stable."""
    assert optimum.optimality == "optimal (second-order condition holds)" and optimum.optimal
    so = optimum.second_order
    assert so["free"] == ["b"] and so["at_bound"] == ["A"] and so["dimension"] == 1
    b, A = optimum.optimum["b"], optimum.optimum["A"]
    hb = 2e-4
    u = cycle_speed(np.array([b - hb, b, b + hb]), np.full(3, A))
    fd = (u[0] - 2 * u[1] + u[2]) / hb ** 2
    assert so["hessian"][0][0] < 0
    assert so["hessian"][0][0] == pytest.approx(fd, rel=1e-3)
    assert max(optimum.multipliers) < 1
    assert len(optimum.values) == len(optimum.starts) > 1
    assert max(v for v in optimum.values if v is not None) == optimum.value


def test_resimulated_objective_agrees(optimum):
    assert optimum.resimulated == pytest.approx(optimum.value, rel=1e-6)
    assert optimum.periodicity_defect < 1e-6


def test_displacement_resimulated_on_a_conservative_law():
    r = optimize_gait("transverse", vary={"alpha": (0.2, 0.8)},
                      fixed=dict(delta=0.3, mu=0.64, J=0.25), objective="displacement",
                      periods=3, y0=[0.0, 0.3])
    assert r.status == "solve succeeded"
    assert r.resimulated == pytest.approx(r.value, rel=1e-6)
    assert r.value > 0
    assert r.optimality and r.multipliers is None


def test_mean_speed_refused_without_dissipation():
    with pytest.raises(ParameterError, match=r"mean-speed needs a stable limit cycle of the "
                       r"speed: transverse has no \[dissipation\]"):
        optimize_gait("transverse", vary={"alpha": (0.2, 0.8)},
                      fixed=dict(delta=0.3, mu=0.64, J=0.25), objective="mean-speed")
    with pytest.raises(ParameterError, match="c_s = c_w = 0 has no resistance"):
        optimize_gait("reaction_wheel", vary={"b": (0.01, 0.05)},
                      fixed=dict(FIXED, A=45, c_s=0.0, c_w=0.0), objective="mean-speed")
    with pytest.raises(ParameterError, match="gamma_s = gamma_w = 0 has no resistance"):
        optimize_gait("reaction_wheel", vary={"epsilon": (1.0, 2.0)}, form="dimensionless",
                      fixed=dict(beta=0.775862, gamma_s=0.0, gamma_w=0.0), objective="mean-speed")


def test_friction_parameters_read_from_the_generated_code():
    from sleigh.optimize.gait import friction_parameters

    dim = sleigh.load("reaction_wheel", form="dimensional", **dict(FIXED, A=45, b=0.15))
    nondim = sleigh.load("reaction_wheel", form="dimensionless", beta=0.7, gamma_s=0.02,
                         gamma_w=0.4, epsilon=1.6)
    assert friction_parameters(dim) == ["c_s", "c_w"]
    assert friction_parameters(nondim) == ["gamma_s", "gamma_w"]
    # what mean-speed uses: the generated module's own DISSIPATIVE / DISSIPATION
    from sleigh.optimize.gait import dissipation_of

    assert dissipation_of(dim) == (True, ["c_s", "c_w"])
    assert dissipation_of(nondim) == (True, ["gamma_s", "gamma_w"])
    from sleigh.core import registry

    for law in ("transverse", "snakeboard_rotor", "deforming_rod"):  # no [dissipation]
        entry = registry.entries()[law]
        form = entry.forms[0]
        names = entry.data["forms"][form]["parameters"]
        mod = entry.module(form)
        s = sleigh.System(entry, form, mod, {n: 0.1 for n in names}, allow_unphysical=True)
        assert friction_parameters(s) == [], law
        assert dissipation_of(s) == (False, []), law


def test_infeasible_limit_fails_without_an_optimum():
    with pytest.raises(OptimizationFailed, match="no optimum reported") as exc:
        optimize_gait("reaction_wheel", vary={"b": (0.01, 0.05)}, fixed=dict(FIXED, A=45),
                      limits={"omega": 1e-3}, max_iter=60)
    assert "\n" not in str(exc.value)


def test_bad_input_is_one_line():
    with pytest.raises(ParameterError, match="objective 'speed'"):
        optimize_gait("reaction_wheel", vary=VARY, fixed=FIXED, objective="speed")
    with pytest.raises(ParameterError, match="vary b: expected finite LO < HI"):
        optimize_gait("reaction_wheel", vary={"b": (0.05, 0.01)}, fixed=dict(FIXED, A=45))
    with pytest.raises(ParameterError, match="periods: mean-speed is the mean over one period"):
        optimize_gait("reaction_wheel", vary=VARY, fixed=FIXED, periods=3)
    with pytest.raises(ParameterError, match="unknown parameter"):
        optimize_gait("reaction_wheel", vary={"Omega_0": (1, 2)}, fixed=FIXED)
    with pytest.raises(ParameterError, match="limits torque"):
        optimize_gait("reaction_wheel", vary=VARY, fixed=FIXED, limits={"torque": 1})
