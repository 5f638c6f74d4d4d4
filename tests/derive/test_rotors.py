"""Rotors, rigid bodies and viscous friction (docs/rotors.md), against independent models.

The oracle for reaction_wheel is the Fedonyuk-Tallapragada model of the dissipative
Chaplygin sleigh, typed in here: u' = b w^2 - (c_s/M) u, w' = -(c_w w + A sin(Omega t) +
M b u w)/(I_z + M b^2). The oracle for a rigid body is the same body made of point masses.
"""

from __future__ import annotations

import pytest
import sympy as sp

import derive
from derive.algebra.zero import is_zero
from derive.law.symbols import M, P, omega, t, v1


def _symbols(law):
    return {str(s): s for s in law.symbols}


def _in_u_omega(model):
    """(du/dt, domega/dt) of the dimensional system in u = v1 and omega, by the chain rule
    from (P, M), with P, M put back as the momenta of (u, omega)."""
    sys = model.dimensional
    u, w = sp.symbols("u w", real=True)
    back = {P: model.momenta["P"].subs({v1: u, omega: w}),
            M: model.momenta["M"].subs({v1: u, omega: w})}
    out = []
    for name in ("v1", "omega"):
        f = sys.velocities[name]
        d = sp.diff(f, P) * sys.rhs[0] + sp.diff(f, M) * sys.rhs[1] + sp.diff(f, t)
        out.append(d.subs(back))
    return u, w, out


def ft_model(s, u, w):
    """The published model (the torque's sign: +A sin, as printed)."""
    Ms, b, I_z, A, Om, c_s, c_w = (s[n] for n in ("m_s", "b", "I_z", "A", "Omega", "c_s", "c_w"))
    return (b * w**2 - c_s / Ms * u,
            -(c_w * w + A * sp.sin(Om * t) + Ms * b * u * w) / (I_z + Ms * b**2))


def test_reaction_wheel_is_the_fedonyuk_tallapragada_model(models):
    model = models("reaction_wheel")
    s = _symbols(model.law)
    u, w, ours = _in_u_omega(model)
    theirs = ft_model(s, u, w)
    for a, b in zip(ours, theirs, strict=True):
        assert sp.simplify(a - b) == 0
    # and the test can fail: the other sign of the torque, or no resistance, is not ours
    flipped = theirs[1] + 2 * s["A"] * sp.sin(s["Omega"] * t) / (s["I_z"] + s["m_s"] * s["b"] ** 2)
    assert sp.simplify(ours[1] - flipped) != 0
    assert sp.simplify(ours[0] - s["b"] * w**2) != 0


def test_the_rotor_inertia_is_compensated_in_the_platform(models):
    """J_r enters only the platform's inertia and the rotor's angle, and drops out of the
    equations; the rotor's own k = J_r theta' is what drives the platform."""
    model = models("reaction_wheel")
    s = _symbols(model.law)
    J_r = s["J_r"]
    assert all(J_r not in e.free_symbols for e in model.dimensional.rhs)
    assert J_r not in model.I.free_symbols
    assert is_zero(model.k + s["A"] / s["Omega"] * sp.cos(s["Omega"] * t))
    assert is_zero(model.I - (s["I_z"] + s["m_s"] * s["b"] ** 2))


def test_reaction_wheel_dimensionless_form(models):
    red = models("reaction_wheel").dimensionless
    beta, gamma_s, gamma_w, eps = red.parameters
    Z1, Z2 = red.state
    tau = red.time
    expect = (Z2**2 - gamma_s * Z1, -gamma_w * Z2 - eps * sp.sin(tau) - beta * Z1 * Z2)
    for a, b in zip(red.rhs, expect, strict=True):
        assert sp.simplify(a - b) == 0
    assert sp.simplify(red.divergence - (-beta * Z1 - gamma_s - gamma_w)) == 0
    assert red.period == 2 * sp.pi


def test_friction_enters_the_divergence(models):
    """div = div(conservative) - c_s/m - c_w/I for reaction_wheel: the Rayleigh forces -c_s v1
    and -c_w omega, with v1 = P/m and omega = (M - k)/I, contract the (P, M) plane."""
    model = models("reaction_wheel")
    s = _symbols(model.law)
    free = model.dimensional.divergence.subs({s["c_s"]: 0, s["c_w"]: 0})
    assert is_zero(model.dimensional.divergence - free + s["c_s"] / model.m + s["c_w"] / model.I)
    assert not is_zero(free)     # the conservative part: -b P / I


def test_rayleigh_forces():
    from derive.mechanics import equations as mechanics

    law = derive.load_law("reaction_wheel")
    R = mechanics.rayleigh_function(law)
    s = _symbols(law)
    from derive.law.symbols import v2
    assert mechanics.generalised_forces(R) == (-s["c_s"] * v1, 0, -s["c_w"] * omega)
    assert R.subs({v2: 1}) == R      # a force along the edge does no work across it


DUMBBELL = """\
[law]
name = "dumbbell"
summary = "swinging_rotor's two points as one rigid body"
period = "2*pi/Omega"

[parameters]
m_s   = { positive = true }
I_s   = { positive = true }
d1    = { real = true }
d2    = { value = 0 }
m_p   = { positive = true }
r     = { positive = true }
A     = { positive = true }
Omega = { positive = true }

[[BODY]]
"""


@pytest.mark.parametrize("table,body", [
    ("bodies", 'mass = "2*m_p"\ninertia = "2*m_p*r**2"\nposition = ["d1", "0"]\n'
               'angle = "A*sin(Omega*t)"\n'),
    ("rotors", 'mass = "2*m_p"\ninertia = "2*m_p*r**2"\ncenter = ["d1", "0"]\n'
               'angle = "A*sin(Omega*t)"\n'),
])
def test_a_rigid_body_moves_as_its_points(models, tmp_path, table, body):
    """swinging_rotor carries two points m_p at d +- r (cos theta, sin theta); as a rigid body
    (mass 2 m_p at d, inertia 2 m_p r^2, angle theta) the equations are the same."""
    path = tmp_path / "dumbbell.toml"
    path.write_text(DUMBBELL.replace("BODY", table) + body)
    ours = derive.derive(derive.load_law(path))
    points = models("swinging_rotor")
    rename = {a: b for a in ours.law.symbols for b in points.law.symbols if str(a) == str(b)}
    for a, b in zip(ours.dimensional.rhs, points.dimensional.rhs, strict=True):
        assert is_zero(a.xreplace(rename) - b)
    for name in ("m", "c1", "c2", "I", "k"):
        assert is_zero(getattr(ours, name).xreplace(rename) - getattr(points, name))
    # the body's own spin matters: without its inertia the equations differ
    path.write_text((DUMBBELL.replace("BODY", table) + body).replace('inertia = "2*m_p*r**2"',
                                                                     'inertia = "m_p*r**2"'))
    half = derive.derive(derive.load_law(path))
    assert not is_zero(half.dimensional.rhs[1].xreplace(rename) - points.dimensional.rhs[1])


def test_snakeboard_rotor_adds_its_momentum_to_k(models):
    model = models("snakeboard_rotor")
    base = models("transverse")
    s = _symbols(model.law)
    rename = {a: s[str(a)] for a in base.law.symbols}
    assert is_zero(model.I - base.I.xreplace(rename) - s["J_r"])
    assert is_zero(model.k - base.k.xreplace(rename)
                   + s["J_r"] * s["theta0"] * s["Omega"] * sp.sin(s["Omega"] * t))


def test_deforming_rod_is_its_centre_of_mass_plus_its_spin(models):
    """Remark 1: the rod's I and k are those of a point at its centre of mass plus I_r and
    I_r theta'."""
    model = models("deforming_rod")
    s = _symbols(model.law)
    th = s["A"] * sp.sin(s["Omega"] * t)
    r1, r2 = s["a"] + s["l"] * sp.cos(th), s["l"] * sp.sin(th)
    point_k = s["m_r"] * (r1 * sp.diff(r2, t) - r2 * sp.diff(r1, t))
    assert is_zero(model.k - point_k - s["I_r"] * sp.diff(th, t))
    assert is_zero(model.I - s["I_s"] - s["m_r"] * (r1**2 + r2**2) - s["I_r"])


@pytest.mark.parametrize("name", ["reaction_wheel", "snakeboard_rotor", "deforming_rod"])
def test_new_laws_prove_their_claims(models, name):
    from derive.verify import decide as invariants

    results = invariants.verify(models(name))
    expected = {c["id"]: c.get("expected", "proved") for c in models(name).law.claims}
    assert {r.id: r.status for r in results} == expected
    assert {"eq001", "eq02", "eq004"} <= set(expected)
