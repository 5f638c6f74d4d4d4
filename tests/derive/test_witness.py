"""A false claim is refuted by a witness: an admissible exact point where its residual,
evaluated in interval arithmetic with the true functions of time, provably is not 0
(derive.algebra.zero.Witness). A "not zero" without such a point is never a refutation, so
angles that depend on each other in a way the normal form misses cannot refute a true
claim. A budget (``timeout``) ends in "unknown", never in a wrong verdict."""

from __future__ import annotations

from pathlib import Path

import mpmath
import sympy as sp

import derive
from derive.algebra.zero import find_witness, interval_value, witness_at
from derive.law.symbols import M, P, t
from derive.verify.decide import PROVED, REFUTED, UNKNOWN, verify_law

LAWS = Path(__file__).resolve().parent / "laws"
ROD = LAWS / "spinning_rod_friction.toml"


def _by_id(results):
    return {r.id: r for r in results}


def _point(w) -> dict:
    """The witness point of a Result's meta, as sympy symbols to exact rationals."""
    return {sp.Symbol(k): sp.Rational(v) for k, v in w["point"].items()}


def test_false_claims_are_refuted_by_witnesses_within_a_budget():
    law, _model, results = verify_law(ROD, timeout=300)
    got = _by_id(results)
    assert {i: r.status for i, r in got.items()} == {
        "divergence": PROVED, "divergence-wrong": REFUTED, "omega": PROVED,
        "omega-wrong": REFUTED}
    model = derive.derive(law)
    sys_ = model.form("dimensional")
    byname = {p.name: p for p in law.parameters}
    m, c1, c2, inertia = model.m, model.c1, model.c2, model.I
    c1_t = sp.diff(c1, t)
    residuals = {
        "divergence-wrong": sys_.divergence
        + (2 * inertia * byname["c_s"].symbol / m + byname["c_w"].symbol
           + c1 * (P - m * c1_t)) / (inertia - m * c2**2),
        "omega-wrong": sys_.velocities["omega"] - (c2 * P + M - m * c2 * c1_t) / (inertia - m * c2**2),
    }
    for cid, residual in residuals.items():
        r = got[cid]
        w = r.meta["witness"]
        assert r.as_dict()["witness"] == w and "witness: at " in r.detail
        names = {str(s): s for s in (*residual.free_symbols, *sys_.parameters)}
        pt = {names[str(s)]: v for s, v in _point(w).items() if str(s) in names}
        assert residual.free_symbols <= set(pt)           # every symbol has its value
        assert set(sys_.parameters) <= set(pt)            # a whole admissible point
        # admissible: each declared sign holds, the physical region holds
        for s, v in pt.items():
            p = byname.get(str(s))
            if p is not None and p.symbol is not None and p.symbol.is_positive:
                assert v > 0
            if p is not None and p.symbol is not None and p.symbol.is_nonnegative:
                assert v >= 0
        for cond in sys_.region:
            assert sp.sympify(cond.expr).xreplace(pt) > 0
        # the residual re-evaluated there (plain sympy, 50 digits) is in the interval, not 0
        value = sp.N(residual.xreplace(pt), 50)
        lo, hi = (mpmath.mpf(x) for x in w["value"])
        assert value != 0 and (lo > 0 or hi < 0)
        assert abs(float(value) - float((lo + hi) / 2)) <= 1e-9 * max(1.0, abs(float(value)))


def test_dependent_angles_never_refute_a_true_claim(tmp_path):
    """c1 written with the half angle (cos(Omega*t) = 1 - 2*sin(Omega*t/2)**2), and
    cos(2*h*sin(Omega*t)) = 1 - 2*sin(h*sin(Omega*t))**2: true claims whose angles the
    normal form treats as independent. They used to be refuted. The half angle is now
    proved: the modular evaluation writes sin(Omega*t) and sin(Omega*t/2) as multiples of
    one base angle (derive.algebra.zero.modular_zero). The compound angle has no witness at
    any admissible point, so it is not refuted (not checkable), and a false one still is."""
    law = ROD.read_text().replace('name = "spinning_rod_friction"', 'name = "dependent"')
    law += '''
[[claims]]
id = "c1-half-angle"
kind = "equation"
form = "dimensional"
expected = "proved"
lhs = "c1"
rhs = "(a*m_r + d1*m_s + h*m_r*(1 - 2*sin(Omega*t/2)**2))/m"

[[claims]]
id = "c1-compound"
kind = "equation"
form = "dimensional"
expected = "not_checkable"
lhs = "c1*cos(2*h*sin(Omega*t))"
rhs = "c1*(1 - 2*sin(h*sin(Omega*t))**2)"

[[claims]]
id = "c1-half-angle-wrong"
kind = "equation"
form = "dimensional"
expected = "refuted"
lhs = "c1"
rhs = "(a*m_r + d1*m_s + h*m_r*(1 - sin(Omega*t/2)**2))/m"
'''
    p = tmp_path / "dependent.toml"
    p.write_text(law)
    got = _by_id(verify_law(p)[2])
    for cid in ("c1-half-angle", "c1-compound"):
        assert got[cid].status != REFUTED, got[cid].detail
        assert "witness" not in got[cid].meta
    assert got["c1-half-angle"].status == PROVED, got["c1-half-angle"].detail
    assert got["c1-half-angle-wrong"].status == REFUTED
    assert "witness" in got["c1-half-angle-wrong"].meta


def test_a_witness_is_rigorous_on_identities_of_dependent_angles():
    W = sp.Symbol("W", positive=True)
    x = sp.Symbol("x", real=True)
    for zero in (sp.sin(2 * W * x) - 2 * sp.sin(W * x) * sp.cos(W * x),
                 sp.sin(W * x) - 2 * sp.sin(W * x / 2) * sp.cos(W * x / 2),
                 sp.cos(2 * W * sp.sin(x)) - 1 + 2 * sp.sin(W * sp.sin(x)) ** 2,
                 sp.exp(W) * sp.exp(-W) - 1, sp.sqrt(W) ** 2 - W):
        assert find_witness(zero, tries=6) is None
    w = find_witness(sp.sin(W * x) - sp.sin(W * x / 2) * sp.cos(W * x / 2))
    assert w is not None and set(w.point) == {W, x}
    assert (w.lo > 0 or w.hi < 0) and w.lo <= w.hi


def test_interval_value_contains_the_exact_value_and_refuses_what_it_cannot_bound():
    x = sp.Symbol("x", real=True)
    e = sp.sin(x) ** 2 / (1 + x**2) - sp.Rational(1, 7)
    pt = {x: sp.Rational(3, 5)}
    val = interval_value(e, pt)
    exact = sp.N(e.xreplace(pt), 70)
    lo, hi = (mpmath.mpf(v) for v in val._mpi_)
    assert lo <= mpmath.mpf(str(exact)) <= hi and hi - lo < mpmath.mpf(10) ** -50
    assert interval_value(sp.atan(x), pt) is None          # no rigorous interval here
    assert interval_value(sp.log(x - 1), pt) is None       # undefined at the point
    assert witness_at(1 / (x - sp.Rational(3, 5)), pt) is None  # a pole is no witness


def test_a_tiny_budget_gives_unknown_never_a_verdict():
    law, model, results = verify_law(ROD, timeout=0.01)
    assert model is None
    assert [r.status for r in results] == [UNKNOWN] * 4
    assert all(r.detail == "unknown within the budget (0.01 s)" for r in results)
    assert not any(r.ok for r in results)
