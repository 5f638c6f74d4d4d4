"""The generated ``actuators`` functions (derive.mechanics.equations.actuators, docs/optimize.md)
against finite differences of the law's prescribed motions and of the platform's omega
along the motion."""

from __future__ import annotations

import numpy as np
import pytest

import sleigh

H = 1e-5


def _columns(system):
    return {n: i for i, n in enumerate(system.casadi.ACTUATORS)}


def _load(law, form="dimensional", **given):
    """``law`` at parameter values drawn in [0.5, 1.5] (the kinematics need no physical
    region), those ``given`` put in."""
    from sleigh.core import registry

    names = registry.entries().get(law).data["forms"][form]["parameters"]
    rng = np.random.default_rng(7)
    values = {n: float(rng.uniform(0.5, 1.5)) for n in names}
    values.update(given)
    return sleigh.load(law, form=form, allow_unphysical=True, **values)


@pytest.mark.parametrize("law", ["three_points", "swinging_rotor", "deforming_rod"])
def test_relative_velocity_and_acceleration_are_the_derivatives_of_the_position(law):
    s = _load(law)
    fn = s.functions.actuators
    col = _columns(s)
    names = sorted({n.split(".")[0] for n in col})
    assert names, f"{law}: no actuators"
    y = np.array([0.3, -0.2])
    rng = np.random.default_rng(1)
    def at(tt, q):
        return float(fn(tt, y, s.p)[col[q]])

    def rate_of(q, tt):
        return (at(tt + H, q) - at(tt - H, q)) / (2 * H)

    pairs = []
    for part in names:
        pairs += [(f"{part}.drho{j}", f"{part}.rho{j}", 1e-7) for j in (1, 2)]
        pairs += [(f"{part}.ddrho{j}", f"{part}.drho{j}", 1e-6) for j in (1, 2)]
        if f"{part}.angle" in col:
            pairs += [(f"{part}.rate", f"{part}.angle", 1e-7),
                      (f"{part}.angular_acceleration", f"{part}.rate", 1e-6)]
    for t in rng.uniform(0, 5, 4):
        for derivative, of, tol in pairs:
            assert at(t, derivative) == pytest.approx(rate_of(of, t), abs=tol), derivative


def test_point_positions_are_the_law_files():
    s = _load("transverse")
    col = _columns(s)
    p = dict(zip(s.parameters, s.p, strict=True))
    t = 0.7
    out = s.functions.actuators(t, np.zeros(2), s.p)
    assert out[col["p1.rho2"]] == pytest.approx(p["b"] * np.sin(p["Omega"] * t), rel=1e-14)
    assert out[col["p1.ddrho2"]] == pytest.approx(-p["b"] * p["Omega"] ** 2
                                                  * np.sin(p["Omega"] * t), rel=1e-13)
    assert out[col["p1.mass"]] == p["m_p"]


def test_rotor_torque_is_its_spin_rate_of_change_times_inertia():
    """torque = J_r (omega' + theta''): omega' by a central difference of the generated
    omega along the generated right-hand side."""
    s = _load("reaction_wheel", I_z=0.00975, J_r=0.001)
    col = _columns(s)
    p = dict(zip(s.parameters, s.p, strict=True))
    for t, y in ((0.3, np.array([0.2, 0.05])), (1.1, np.array([-0.4, 0.3]))):
        f = s.rhs(t, y)
        w = lambda tt, yy: s.velocities(tt, yy)[1]                   # noqa: E731
        w_dot = (w(t + H, y + H * f) - w(t - H, y - H * f)) / (2 * H)
        theta_dd = p["A"] / p["J_r"] * np.sin(p["Omega"] * t)          # the law's angle''
        out = s.functions.actuators(t, y, s.p)
        assert out[col["wheel.angular_acceleration"]] == pytest.approx(theta_dd, rel=1e-12)
        assert out[col["wheel.torque"]] == pytest.approx(p["J_r"] * (w_dot + theta_dd),
                                                         rel=1e-7)


def test_a_law_without_moving_parts_has_no_actuators():
    s = _load("classic")
    assert s.casadi.ACTUATORS == ()
    assert not hasattr(s.functions, "actuators")


def test_duplicated_part_names_are_refused(tmp_path):
    from derive.errors import LawError
    from derive.law.format import load_law

    src = (tmp_path / "dup.toml")
    src.write_text(
        '[law]\nname = "dup"\nsummary = "two points of one name"\n\n'
        '[parameters]\nm_s = { positive = true }\nI_s = { positive = true }\n\n'
        '[platform]\nmass = "m_s"\ninertia = "I_s"\ncom = ["0", "0"]\n\n'
        '[[points]]\nname = "a"\nmass = "1"\nrho = ["0", "1"]\n\n'
        '[[points]]\nname = "a"\nmass = "1"\nrho = ["1", "0"]\n')
    with pytest.raises(LawError, match=r"\[\[points\]\]\[1\] name: duplicated name 'a'"):
        load_law(str(src))
