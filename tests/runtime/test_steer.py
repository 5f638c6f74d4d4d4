"""Manoeuvres (sleigh.optimize_steer, docs/optimize.md) and actuator limits: the NLP's
derivatives against finite differences; the least-effort schedule against a schedule known
to reach the same target (it must not cost more); the target and the end condition
checked by the adaptive integrator, independently of the optimiser's RK8 model."""

from __future__ import annotations

import numpy as np
import pytest

import sleigh
from sleigh.core.errors import ParameterError
from sleigh.optimize import OptimizationFailed, SteerProblem, optimize_gait, optimize_steer
from sleigh.optimize.steer import resimulate, state_from_velocities

from .nlp import check_nlp_derivatives

#: the slider law of docs/optimize.md: a quarter of the platform's mass slides across the
#: knife edge 0.3 ahead of R; c1 = 0.06 > 0, so the free sleigh straightens out
FIXED = dict(m_s=1.0, I_s=0.1, d1=0.0, m_p=0.25, a=0.3, Omega=2 * np.pi)
VARY = {"h": (-0.3, 0.3), "b": (-0.3, 0.3)}


def _start():
    s = sleigh.load("slider", **FIXED, h=0.0, b=0.0)
    return state_from_velocities(s, {"v1": 1.0, "omega": 0.5})


def test_start_from_velocities():
    s = sleigh.load("slider", **FIXED, h=0.0, b=0.0)
    y0 = state_from_velocities(s, {"v1": 0.7, "omega": -0.2})
    np.testing.assert_allclose(s.velocities(0.0, y0), [0.7, -0.2], rtol=1e-14)


def test_nlp_derivatives_match_finite_differences():
    prob = SteerProblem("slider", vary=VARY, fixed=FIXED, y0=_start(), to=(2.0, 1.0, 0.5),
                        periods=2, end={"omega": 0.0}, intervals=4)
    prob.start(np.array([0.1, -0.05]))
    check_nlp_derivatives(prob, seed=5)


@pytest.fixture(scope="module")
def known():
    """A schedule of 4 periods and the pose it reaches (adaptive integrator)."""
    schedule = [{"h": 0.15, "b": 0.02}, {"h": 0.05, "b": 0.0}, {"h": -0.1, "b": 0.03},
                {"h": 0.2, "b": -0.02}]
    t, y, q, effort, _, _ = resimulate("slider", schedule, FIXED, _start(), form="dimensional")
    return schedule, (q[-1, 1], q[-1, 2], q[-1, 0]), effort


def test_least_effort_is_no_worse_than_a_known_schedule(known):
    schedule, target, effort = known
    r = optimize_steer("slider", vary=VARY, fixed=FIXED, y0=_start(), to=target, periods=4)
    assert r.status == "solve succeeded"
    assert r.effort <= effort * (1 + 1e-9)
    # the target, and the effort, by the adaptive integrator period by period
    assert r.miss < 1e-6
    assert r.resimulated_effort == pytest.approx(r.effort, rel=1e-6)
    assert len(r.schedule) == 4
    assert all(VARY[k][0] - 1e-9 <= w[k] <= VARY[k][1] + 1e-9 for w in r.schedule for k in w)


def test_circle_to_straight_line():
    """docs/optimize.md: from the circle of radius 2 onto a straight line through a given
    point and heading; omega = 0 at the end, and the free sleigh then keeps its line."""
    r = optimize_steer("slider", vary=VARY, fixed=FIXED, start={"v1": 1.0, "omega": 0.5},
                       to=(4.0, 2.7, 0.97), end={"omega": 0.0}, periods=6)
    assert r.miss < 1e-6 and abs(r.end_velocities["omega"]) < 1e-6
    assert r.start_velocities == pytest.approx({"v1": 1.0, "omega": 0.5}, rel=1e-12)
    # afterwards, with the slider at rest (h = b = 0), the sleigh goes straight
    _, _, q, _, _, _ = resimulate("slider", [{"h": 0.0, "b": 0.0}] * 2, FIXED,
                                  r.trajectory["y"][-1], form="dimensional")
    assert abs(q[-1, 0]) < 1e-6      # the heading does not change (q starts at 0)
    assert r.largest_jump < 1e-12    # the stroke starts and ends at rest


def test_unreachable_target_fails_without_a_schedule():
    with pytest.raises(OptimizationFailed, match="no schedule reported") as exc:
        optimize_steer("slider", vary={"h": (-0.01, 0.01), "b": (-0.01, 0.01)}, fixed=FIXED,
                       to=(0.0, 3.0, 3.0), periods=2, max_iter=80)
    assert "\n" not in str(exc.value)


def test_bad_input():
    with pytest.raises(ParameterError, match="to: expected three finite numbers"):
        optimize_steer("slider", vary=VARY, fixed=FIXED, to=(1.0, 2.0), periods=2)
    with pytest.raises(ParameterError, match="end speed: expected one of v1, omega, curvature"):
        optimize_steer("slider", vary=VARY, fixed=FIXED, to=(1, 0, 0), periods=2,
                       end={"speed": 1})
    with pytest.raises(ParameterError, match=r"classic \(dimensional\) has no excitation period"):
        optimize_steer("classic", vary={"d1": (0.1, 0.2)}, fixed=dict(m_s=1, I_s=1, d2=0),
                       to=(1, 0, 0), periods=1)
    with pytest.raises(ParameterError, match="the dimensionless form generates no actuators"):
        optimize_steer("transverse", vary={"alpha": (0.1, 0.2)},
                       fixed=dict(delta=0.3, mu=0.5, J=0.3), to=(1, 0, 0), periods=1,
                       form="dimensionless")
    with pytest.raises(ParameterError, match="limits slider.torque: expected one of"):
        optimize_steer("slider", vary=VARY, fixed=FIXED, to=(1, 0, 0), periods=2,
                       limits={"slider.torque": 1})


def test_actuator_limit_holds_on_the_resimulated_optimum():
    """A bound on the reaction wheel's motor torque |J_r (omega' + theta'')| (not the model's
    drive amplitude A): the re-simulated cycle keeps it, and it is active."""
    fixed = dict(m_s=1.5, I_z=0.00975, J_r=0.001, Omega=10.0, c_s=0.85, c_w=0.5)
    r = optimize_gait("reaction_wheel", vary={"b": (0.005, 0.05), "A": (20.0, 60.0)},
                      fixed=fixed, limits={"wheel.torque": 45.0})
    s = sleigh.load("reaction_wheel", form=r.form, **fixed, **r.optimum)
    from sleigh.optimize.actuators import largest

    top = largest(s, {"wheel.torque": 45.0}, r.trajectory["t"], r.trajectory["y"])
    # enforced at the 64 RK steps of a period; between them the peak of a smooth torque
    # overshoots by about (h^2/8) |torque''| / torque, h = T/64: 1e-4 here (measured 5e-5)
    assert top["wheel.torque"] <= 45.0 * (1 + 1e-4)
    assert top["wheel.torque"] >= 45.0 * (1 - 1e-4)
    assert "max |wheel.torque| = 45 (limit)" in r.active
    assert r.resimulated == pytest.approx(r.value, rel=1e-6)


def test_no_gait_steers_at_c1_zero():
    """slider.toml's claim no-steering-at-c1-zero (M + c2 P conserved at c1 = 0) says every
    period ends with the start's omega and, from omega = 0, the start's heading: checked by
    the adaptive integrator on random gaits, independently of the symbolic proof."""
    fixed = dict(FIXED, d1=-FIXED["m_p"] * FIXED["a"] / FIXED["m_s"])
    s = sleigh.load("slider", **fixed, h=0.0, b=0.0)
    y0 = state_from_velocities(s, {"v1": 1.0, "omega": 0.0})
    rng = np.random.default_rng(11)
    schedule = [{"h": float(rng.uniform(-0.3, 0.3)), "b": float(rng.uniform(-0.3, 0.3))}
                for _ in range(3)]
    _, y, q, _, _, s_end = resimulate("slider", schedule, fixed, y0, form="dimensional")
    assert abs(q[-1, 0]) < 1e-9
    assert abs(s_end.velocities(0.0, y[-1])[1]) < 1e-9
    # and with c1 != 0 the same gaits do turn the sleigh
    _, _, q, _, _, _ = resimulate("slider", schedule, FIXED, y0, form="dimensional")
    assert abs(q[-1, 0]) > 1e-3


def test_actuator_limit_holds_on_a_manoeuvre(known):
    """A bound on the slider's |rho''| below what the free optimum uses: the re-simulated
    manoeuvre keeps it (to the sampling margin of docs/optimize.md) and it is active."""
    from sleigh.optimize.actuators import largest

    _, target, _ = known
    free = optimize_steer("slider", vary=VARY, fixed=FIXED, y0=_start(), to=target, periods=4)

    def peak(r):
        s = sleigh.load("slider", **FIXED, **r.schedule[0])
        out, start = 0.0, 0.0
        t, y = r.trajectory["t"], r.trajectory["y"]
        for w in r.schedule:
            s = s.with_parameters(**w)
            T = float(s.period)
            sel = (t >= start - 1e-12) & (t <= start + T + 1e-12)
            out = max(out, largest(s, {"slider.acceleration": 1.0}, t[sel] - start,
                                   y[sel])["slider.acceleration"])
            start += T
        return out

    bound = 0.95 * peak(free)
    r = optimize_steer("slider", vary=VARY, fixed=FIXED, y0=_start(), to=target, periods=4,
                       limits={"slider.acceleration": bound})
    # held at the 32 RK steps of a period: between steps h = T/32 the peak of a quantity of
    # angular frequency at most 2 Omega (rho2'' of this stroke) overshoots by at most
    # (2 Omega h)^2 / 8 = 0.019 relative (measured: 6e-4)
    assert peak(r) <= bound * (1 + 0.019)
    assert f"max |slider.acceleration| = {bound:g} (limit)" in r.active
    # no comparison of the efforts: both are local optima (here the limited one came out
    # lower, 9.51 against 11.12, docs/optimize.md)
    assert r.miss < 1e-6 and free.miss < 1e-6


def test_several_starts_keep_the_least_effort(known):
    _, target, _ = known
    r = optimize_steer("slider", vary=VARY, fixed=FIXED, y0=_start(), to=target, periods=4,
                       starts=3, seed=1)
    done = [e for e in r.efforts if e is not None]
    assert len(r.efforts) == 3 and done
    assert r.effort == min(done)
    assert r.efforts[0] is None or r.effort <= r.efforts[0]   # the middle of the box first
    assert r.resimulated_effort == pytest.approx(r.effort, rel=1e-6) and r.miss < 1e-6
    assert r.total_iterations >= r.iterations
    with pytest.raises(ParameterError, match="starts: expected a whole number >= 1"):
        optimize_steer("slider", vary=VARY, fixed=FIXED, to=target, periods=4, starts=0)
