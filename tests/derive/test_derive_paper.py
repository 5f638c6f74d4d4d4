"""The derivation against the paper's printed equations (the oracle), for every shipped law
and for random laws."""

from __future__ import annotations

import pytest
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import derive
from derive.algebra.zero import is_zero, rational_zero
from derive.law.symbols import M, P, omega, phi, t, v1, v2

from .. import paper
from ..conftest import SHIPPED

#: the shipped laws on the paper's one knife edge (v2 = 0): eq02, eq03 and eq004 are printed
#: for it; a law's [[edges]] (a slip, several edges) have their own claims and the Kane
#: cross-check (tests/derive/test_edges.py)
PAPER_EDGE = tuple(n for n in SHIPPED if not derive.load_law(n).edges)


@pytest.mark.parametrize("name", SHIPPED)
def test_mass_geometry_is_eq001(models, name):
    model = models(name)
    for ours, printed in zip((model.m, model.c1, model.c2, model.I, model.k),
                             paper.eq001(model.law), strict=True):
        assert is_zero(ours - printed)


@pytest.mark.parametrize("name", SHIPPED)
def test_kinetic_energy_has_the_papers_form(models, name):
    """The paper's T leaves out the kinetic energy of the relative motion of the points,
    sum m_i |drho_i/dt|^2 / 2: a function of time alone, which does not enter the
    equations of motion. Up to that term the two agree."""
    model = models(name)
    relative = paper.relative_kinetic_energy(model.law)
    assert is_zero(model.T - paper.kinetic_energy(model.law, v1, v2, omega) - relative)


@pytest.mark.parametrize("name", PAPER_EDGE)
def test_momenta_are_eq02(models, name):
    model = models(name)
    P_, M_ = paper.eq02(model.law, v1, omega)
    assert is_zero(model.momenta["P"] - P_)
    assert is_zero(model.momenta["M"] - M_)


@pytest.mark.parametrize("name", PAPER_EDGE)
def test_reduced_system_is_eq03_with_eq004(models, name):
    model = models(name)
    sys = model.dimensional
    printed = paper.eq03(model.law, P, M, phi)
    v1_, om_ = paper.eq004(model.law, P, M)
    assert is_zero(sys.velocities["v1"] - v1_)
    assert is_zero(sys.velocities["omega"] - om_)
    assert is_zero(sys.rhs[0] - printed[0])
    assert is_zero(sys.rhs[1] - printed[1])
    for ours, theirs in zip(sys.configuration, printed[2:], strict=True):
        assert is_zero(ours - theirs)


def test_a_wrong_equation_is_detected(models):
    """The zero test can fail: eq03 with the sign of dM/dt flipped is not our system."""
    model = models("transverse")
    printed = paper.eq03(model.law, P, M, phi)
    assert not is_zero(model.dimensional.rhs[1] + printed[1])
    assert not is_zero(model.dimensional.rhs[0] - 2 * printed[0])


def test_transverse_dimensionless_is_eq04(models):
    red = models("transverse").dimensionless
    assert [str(s) for s in red.state] == ["Z1", "Z2"]
    assert str(red.time) == "tau"
    alpha, delta, mu, J = red.parameters
    Z1, Z2 = red.state
    printed = paper.eq04(Z1, Z2, red.time, alpha, delta, mu, J)
    for ours, theirs in zip(red.rhs, printed, strict=True):
        assert sp.simplify(ours - theirs) == 0
        assert is_zero(ours - theirs)
    assert red.period == 2 * sp.pi


def test_transverse_velocities_and_the_misprint_in_eq0044(models):
    """omega~ is as printed in eq0044 (3.3); v1~ is printed with (Z2 - alpha cos tau) but
    the derivation gives (Z2 - alpha mu cos tau). A numeric check from the definitions
    (v1 = dx/dt along the knife edge, with P, M at a random state) settles it for the
    derivation: see test_misprint_settled_numerically."""
    red = models("transverse").dimensionless
    alpha, delta, mu, J = red.parameters
    Z1, Z2 = red.state
    w, v_printed = paper.eq0044(Z1, Z2, red.time, alpha, delta, mu, J)
    _, v_fixed = paper.eq0044(Z1, Z2, red.time, alpha, delta, mu, J, as_printed=False)
    assert is_zero(red.velocities["omega"] - w)
    assert is_zero(red.velocities["v1"] - v_fixed)
    assert not is_zero(red.velocities["v1"] - v_printed)


def test_misprint_settled_numerically(models):
    """Pick dimensional values, choose v1, omega, compute P, M from eq02 (the definitions),
    map to Z1, Z2, and compare v1/(b Omega) with both versions of v1~."""
    model = models("transverse")
    law = model.law
    vals = {s: sp.Rational(v) for s, v in zip(law.symbols, ["2", "3/2", "1/5", "1/2", "3/10",
                                                             "2/5", "7/5"], strict=True)}
    names = {str(s): s for s in law.symbols}
    tt, V1, OM = sp.Rational(1, 3), sp.Rational(7, 10), sp.Rational(-2, 5)
    P_, M_ = (e.subs({v1: V1, omega: OM}) for e in (model.momenta["P"], model.momenta["M"]))
    m_, c2_ = model.m, model.c2
    b, Om = names["b"], names["Omega"]
    Z1v = (P_ / (m_ * b * Om)).subs(t, tt).subs(vals)
    Z2v = ((c2_ * P_ + M_) / (m_ * b**2 * Om)).subs(t, tt).subs(vals)
    red = model.dimensionless
    sub = {s: e.subs(vals) for s, e in zip(red.parameters, (
        names["a"] / b, model.c1 / b, names["m_p"] / m_,
        (names["I_s"] + names["m_p"] * names["a"] ** 2) / (m_ * b**2)), strict=True)}
    alpha, delta, mu, J = red.parameters
    Z1, Z2 = red.state
    tau = (Om * tt).subs(vals)
    truth = (V1 / (b * Om)).subs(vals)
    for printed, expect in ((True, False), (False, True)):
        _, v = paper.eq0044(Z1, Z2, red.time, alpha, delta, mu, J, as_printed=printed)
        value = v.subs({Z1: Z1v, Z2: Z2v, red.time: tau, **sub})
        assert bool(abs(sp.N(value - truth, 30)) < 1e-25) is expect


def test_classic_conserves_kinetic_energy(models):
    model = models("classic")
    sys = model.dimensional
    T = model.T.subs({v2: 0}).subs({v1: sys.velocities["v1"], omega: sys.velocities["omega"]})
    dT = sp.diff(T, P) * sys.rhs[0] + sp.diff(T, M) * sys.rhs[1] + sp.diff(T, t)
    assert is_zero(dT)
    # and an expression that is not conserved is caught
    assert not is_zero(sp.diff(P**2, P) * sys.rhs[0])


def test_balanced_has_c1_identically_zero(models):
    assert is_zero(models("balanced").c1)
    assert not is_zero(sp.diff(models("balanced").c2, t))


def test_longitudinal_has_constant_c2(models):
    assert sp.diff(models("longitudinal").c2, t) == 0


def test_divergence(models):
    red = models("transverse").dimensionless
    alpha, delta, mu, J = red.parameters
    Z1, _ = red.state
    assert is_zero(red.divergence + delta * Z1 / (J + mu * (1 - mu) * sp.sin(red.time) ** 2))


# ------------------------------------------------------------------ random laws
def _trig_poly(draw, coef, h):
    terms = [str(draw(coef))]
    for k in range(1, h + 1):
        a, b = draw(coef), draw(coef)
        if a:
            terms.append(f"({a})*sin({k}*Omega*t)")
        if b:
            terms.append(f"({b})*cos({k}*Omega*t)")
    return " + ".join(terms)


@st.composite
def random_laws(draw):
    coef = st.fractions(min_value=-2, max_value=2, max_denominator=5).map(str)
    n = draw(st.integers(1, 3))
    lines = ['[law]', 'name = "random"', 'summary = "random trigonometric law"',
             'period = "2*pi/Omega"', '', '[parameters]',
             'm_s = { positive = true }', 'I_s = { positive = true }',
             'd1 = { real = true }', 'd2 = { real = true }', 'Omega = { positive = true }']
    lines += [f"m_{i} = {{ positive = true }}" for i in range(n)]
    for i in range(n):
        r1 = _trig_poly(draw, coef, draw(st.integers(1, 2)))
        r2 = _trig_poly(draw, coef, draw(st.integers(0, 2)))
        lines += ["", "[[points]]", f'mass = "m_{i}"', f'rho = ["{r1}", "{r2}"]']
    return "\n".join(lines) + "\n"


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(text=random_laws())
def test_random_laws_agree_with_eq03(tmp_path_factory, text):
    path = tmp_path_factory.mktemp("law") / "random.toml"
    path.write_text(text)
    law = derive.load_law(path)
    model = derive.derive(law)
    sys = model.dimensional
    printed = paper.eq03(law, P, M, phi)
    for ours, theirs in zip((*sys.rhs, *sys.configuration), printed, strict=True):
        assert rational_zero(ours - theirs)
        assert not rational_zero(ours - 2 * theirs) or theirs == 0
