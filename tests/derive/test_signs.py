"""The sign engine: charts, positivity, regions with Abs, and the cases of one parameter."""

import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from derive.algebra import signs
from derive.errors import LawError
from derive.law.relations import parse_relations

Z1, Z2, tau = sp.symbols("Z1 Z2 tau", real=True)
alpha, delta, mu, J = sp.symbols("alpha delta mu J", real=True)
D = J + mu * (1 - mu) * sp.sin(tau) ** 2
SCOPE = {"Z1": Z1, "Z2": Z2, "tau": tau, "alpha": alpha, "delta": delta, "mu": mu, "J": J}
PARAMS = (alpha, delta, mu, J)
STATE = (Z1, Z2)


def rel(text):
    return parse_relations(text, SCOPE, where="test")


ASSUME = rel(["delta > 0", "J > 0", "0 < mu < 1"])
#: eq31 (4.3), the derivative of F0 = Z1**2 + Z2**2/(alpha*delta)
DF0 = (-2 * Z1 * (Z2 - alpha * mu * sp.cos(tau)) ** 2
       * (J - alpha * delta + mu * (1 - mu) * sp.sin(tau) ** 2) / (alpha * D**2))


def test_parse_relations_chain_and_errors():
    r = rel("0 < mu < 1")
    assert [str(x) for x in r] == ["0 < mu", "mu < 1"]
    with pytest.raises(LawError, match="expected a relation"):
        rel("mu + 1")
    with pytest.raises(LawError, match="undeclared symbol"):
        rel("nu > 0")


def test_chart_positivity():
    ch = signs.chart_assumptions(ASSUME, [delta, mu, J])
    assert signs.sign_of(D, ch, tau) == signs.POSITIVE
    assert signs.sign_of(-D, ch, tau) == signs.NEGATIVE
    assert signs.sign_of(mu * (1 - mu), ch) == signs.POSITIVE
    assert signs.sign_of(sp.cos(tau), ch, tau) == signs.INDEFINITE
    assert signs.sign_of(J - delta, ch) == signs.UNDECIDED


def test_the_four_alpha_cases_after_eq31():
    cases = signs.sign_cases(DF0, time=tau, state=STATE, params=PARAMS, split=alpha,
                             state_cases=[rel("Z1 > 0"), rel("Z1 < 0")], assumptions=ASSUME)
    K = J + mu * (1 - mu)
    assert len(cases) == 4
    lows = [c.lower for c in cases]
    assert lows[0] is None and cases[-1].upper is None
    assert [sp.cancel(a - b) for a, b in zip(lows[1:], [0, J / delta, K / delta], strict=True)] == [0, 0, 0]
    got = [(c.signs["Z1 > 0"].sign, c.signs["Z1 < 0"].sign) for c in cases]
    assert got == [("positive", "negative"), ("negative", "positive"),
                   ("indefinite", "indefinite"), ("positive", "negative")]


def test_acceleration_condition_eq33_is_where_F0_grows():
    cases = signs.sign_cases(DF0, time=tau, state=STATE, params=PARAMS, split=alpha,
                             state_cases=[rel("Z1 > 0")], assumptions=ASSUME)
    grow = [(c.lower, c.upper) for c in cases if c.signs["Z1 > 0"].sign == "positive"]
    assert grow[0] == (None, 0)
    assert sp.cancel(grow[1][0] - (J + mu * (1 - mu)) / delta) == 0 and grow[1][1] is None


def test_wrong_sign_region_is_not_confirmed():
    # for alpha < 0 and Z1 > 0 the derivative of F0 is positive, not negative
    s = signs.region_sign(DF0, time=tau, state=STATE, params=PARAMS,
                          relations=rel("Z1 > 0"), assumptions=ASSUME + rel("alpha < 0"))
    assert s.sign == signs.POSITIVE
    assert s.zero_sets  # vanishes on Z2 = alpha*mu*cos(tau)


def test_abs_region_eq32():
    f1 = (Z2 - alpha * mu * sp.cos(tau)) * (delta * (Z2 - alpha * mu * sp.cos(tau))
                                           + mu * sp.cos(tau) * D) / D**2
    region = rel(["Abs(Z2) > mu*Abs(alpha)",
                  "Abs(Z2) > mu*Abs(alpha - (J + mu*(1 - mu))/delta)"])
    s = signs.region_sign(f1, time=tau, state=STATE, params=PARAMS, relations=region,
                          assumptions=ASSUME, split=alpha)
    assert s.sign == signs.POSITIVE
    # with the first bound only, the sign is not definite (the engine does not claim it)
    s2 = signs.region_sign(f1, time=tau, state=STATE, params=PARAMS, relations=region[:1],
                           assumptions=ASSUME, split=alpha)
    assert s2.sign != signs.POSITIVE


@settings(max_examples=25, deadline=None)
@given(st.lists(st.integers(1, 9), min_size=3, max_size=3), st.integers(-5, 5))
def test_positive_combinations_are_positive(coeffs, shift):
    # a*J + b*delta + c*mu*(1 - mu) + (shift*cos)**2 > 0 under the assumptions
    a, b, c = coeffs
    e = a * J + b * delta + c * mu * (1 - mu) + (shift * sp.cos(tau)) ** 2
    ch = signs.chart_assumptions(ASSUME, [delta, mu, J])
    assert signs.sign_of(e, ch, tau) == signs.POSITIVE
    assert signs.sign_of(-e, ch, tau) == signs.NEGATIVE


def test_order_values():
    ch = signs.chart_assumptions(ASSUME, [delta, mu, J])
    vals = [(J + mu * (1 - mu)) / delta, sp.Integer(0), J / delta]
    assert signs.order_values(vals, ch) == [0, J / delta, (J + mu * (1 - mu)) / delta]
    with pytest.raises(signs.Undecided):
        signs.order_values([J, delta], ch)


def test_definite_polynomial_needs_one_sign_and_a_strict_monomial():
    m, r = sp.symbols("m r", positive=True)
    a = sp.Symbol("a", real=True)
    z = sp.Symbol("z")  # no assumption: z**2 may be negative
    assert signs.definite_polynomial(m * r + a**2, {m, r}) == 1
    assert signs.definite_polynomial(-m * a**2 - 3 * r, {m, r}) == -1
    assert signs.definite_polynomial(sp.Integer(5), {m}) == 1
    assert signs.definite_polynomial(a**2, {m, r}) is None          # zero at a = 0
    assert signs.definite_polynomial(m - r, {m, r}) is None         # both signs
    assert signs.definite_polynomial(m + a, {m, r}) is None         # an odd power of a
    assert signs.definite_polynomial(m + z**2, {m}) is None         # z not known real
    assert signs.definite_polynomial(m + 1 / r, {m, r}) is None     # not a polynomial
    assert signs.definite_polynomial(sp.Integer(0), {m}) is None
