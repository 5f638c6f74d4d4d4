"""The one zero test of derive (derive/algebra/zero.py) on compound angles."""

from pathlib import Path

import sympy as sp

import derive
from derive.algebra.zero import zero_test
from derive.law.symbols import omega, t, v1, v2

LAWS = Path(__file__).resolve().parent / "laws"


def test_a_compound_angle_is_one_pair_of_symbols():
    x = sp.Symbol("x", real=True)
    u = 2 * sp.sin(3 * x)
    zero = sp.sin(u) ** 2 + sp.cos(u) ** 2 - 1 + sp.diff(sp.sin(u), x) - 6 * sp.cos(3 * x) * sp.cos(u)
    assert zero_test(zero).value is True
    assert zero_test(zero + sp.sin(u) * sp.sin(x)).value is False


def test_eq001_of_a_law_with_a_nested_angle_is_zero():
    """sin(2*sin(3*Omega*t)) in a position: expanding the compound angle gave angles that
    depend on each other (sin(Omega*t), sin(Omega*t)**3, 8*sin(Omega*t)**3 - 6*sin(Omega*t)),
    and the omega-gradient of T minus eq001 (1.4) was called nonzero."""
    mo = derive.derive(derive.load_law(LAWS / "four_points_nested.toml"))
    printed = (mo.m * (v1**2 + v2**2) / 2 + mo.m * omega * (mo.c1 * v2 - mo.c2 * v1)
               + mo.I * omega**2 / 2 + mo.m * (v1 * sp.diff(mo.c1, t) + v2 * sp.diff(mo.c2, t))
               + mo.k * omega)
    gap = mo.T - printed
    for w in (v1, v2, omega):
        assert zero_test(sp.diff(gap, w)).value is True
    assert zero_test(sp.diff(gap + omega * sp.sin(2 * sp.sin(3 * t)) / 10**6, omega)).value is False


def test_field_element_is_the_field_rebuild_of_the_expression():
    """derive.algebra.radicals.field_element (one cancellation over the least common denominator)
    gives the same numerator and denominator as sympy's node-by-node rebuild, with nested
    fractions too, and refuses what is not a rational function of the field's symbols."""
    import pytest

    from derive.algebra.radicals import field_element

    x, y, a = sp.symbols("x y a")
    K = sp.QQ.frac_field(x, y, a)
    cases = [x / y + 1 / (2 * y) + a, (x**2 - 1) / (x - 1), x / (y * (1 + 1 / x)) + 3,
             sp.Rational(2, 3) * x / (4 * y) - x / (6 * y), (a * x - y) / (x**2 - y**2) + 1 / (x + y),
             sp.Integer(5)]
    for e in cases:
        got, want = field_element(K.field, e), K.from_sympy(e)
        assert (got.numer, got.denom) == (want.numer, want.denom), e
    assert field_element(K.field, x / y - x / y) == K.zero
    with pytest.raises(ValueError):
        field_element(K.field, sp.sqrt(x) + 1 / y)
