"""Verification of claims: every shipped law gives the statuses its file expects, wrong
claims are refuted with a reason, and malformed claims fail with one clear line."""

import dataclasses
import re
from pathlib import Path

import pytest

import derive
from derive.errors import LawError
from derive.verify.claims import read_claims
from derive.verify.decide import verify, verify_law


@pytest.fixture(scope="module")
def transverse():
    law = derive.load_law("transverse")
    return law, derive.derive(law)


def check(law, model, *claims):
    """Verify claims given as dicts against an already derived model."""
    fake = dataclasses.replace(law, claims=tuple(claims))
    return verify(model, read_claims(fake))


def test_transverse_every_claim_as_expected(transverse):
    law, model = transverse
    results = verify(model)
    bad = [(r.id, r.status, r.claim.expected, r.detail[:200]) for r in results if not r.ok]
    assert not bad
    ids = {r.id: r for r in results}
    # the claims the paper makes, each proved or refuted with its reason
    for cid in ("eq04", "Inv01", "sec3.1-integral-Z2", "eq1713", "Omega0", "sec3.3-density",
                "eq2312-F+", "eq32-Z1", "eq32-Z2", "eq31", "eq33", "eq15", "eqN"):
        assert ids[cid].status == "proved", cid
    for cid in ("eq0044-v1", "eq2312-F-", "sec3.1-Phi", "sec4-delta-sign"):
        assert ids[cid].status == "refuted" and ids[cid].detail, cid
    assert "4 claimed cases are the computed ones" in ids["eq31"].detail
    assert "alpha < 0 or alpha >" in ids["eq33"].detail
    assert "filled with fixed points" in ids["sec3.3-density"].detail


def test_misprint_in_eq0044_has_the_numeric_check_from_the_definitions(transverse):
    law, model = transverse
    r, = check(law, model, {
        "id": "v1", "kind": "equation", "lhs": "v1",
        "rhs": "Z1 + mu*sin(tau)*(Z2 - alpha*cos(tau))/(J + mu*(1 - mu)*sin(tau)**2)"})
    assert r.status == "refuted"
    assert "from the definitions" in r.detail
    num = r"(-?[0-9.]+(?:e[-+][0-9]+)?)"
    m = re.search(rf"true v1 = {num}, derived {num}, printed {num}", r.detail)
    true, derived, printed = map(float, m.groups())
    assert abs(true - derived) < 1e-12 * (1 + abs(true))
    assert abs(true - printed) > 1e-6


@pytest.fixture(scope="module")
def longitudinal():
    return verify_law("longitudinal")[2]


@pytest.mark.parametrize("name", ["balanced", "classic", "longitudinal"])
def test_small_laws_as_expected(name, longitudinal):
    results = longitudinal if name == "longitudinal" else verify_law(name)[2]
    assert results and all(r.ok for r in results), [(r.id, r.status) for r in results if not r.ok]


def test_longitudinal_finding(longitudinal):
    ids = {r.id: r for r in longitudinal}
    assert ids["eqVL2-k"].status == "refuted" and "h" in ids["eqVL2-k"].detail
    assert ids["sec2.2-L0-on-line"].status == "proved"
    assert ids["eqVL"].status == "proved"


def test_wrong_claims_are_refuted(transverse):
    law, model = transverse
    wrong = [
        {"id": "Z1-integral", "kind": "first_integral", "expr": "Z1"},
        {"id": "1/Z1-density", "kind": "invariant_measure", "expr": "1/Z1",
         "when": {"alpha": "0"}},
        {"id": "Z2-relation", "kind": "invariant_relation", "expr": "Z2"},
        {"id": "no-shift", "kind": "involution", "map": {"Z2": "-Z2"}},
        {"id": "wrong-mean", "kind": "average", "expr": "dZ1", "when": {"delta": "0"},
         "closed_form": "-alpha*mu**2/J", "assume": ["J > 0", "0 < mu < 1"]},
        {"id": "wrong-equation", "kind": "equation", "lhs": "dZ2", "rhs": "-delta*Z1*Z2"},
        {"id": "wrong-derivative", "kind": "lyapunov", "expr": "Z1**2 + Z2**2",
         "derivative": "0"},
    ]
    results = check(law, model, *wrong)
    assert [r.status for r in results] == ["refuted"] * len(wrong), \
        [(r.id, r.status, r.detail[:100]) for r in results]
    assert "not identically zero" in results[0].detail


def test_wrong_sign_region_and_cases_are_refuted(transverse):
    law, model = transverse
    F0 = "Z1**2 + Z2**2/(alpha*delta)"
    assume = ["delta > 0", "J > 0", "0 < mu < 1"]
    r1, r2, r3 = check(
        law, model,
        {"id": "sign", "kind": "lyapunov", "expr": F0, "assume": assume,
         "regions": [{"state": "Z1 > 0", "params": "alpha < 0", "sign": "negative"}]},
        {"id": "cases", "kind": "lyapunov", "expr": F0, "assume": assume,
         "cases": {"parameter": "alpha", "splits": ["Z1 > 0"], "expected": [
             {"from": "-oo", "to": "0", "Z1 > 0": "positive"},
             {"from": "0", "to": "oo", "Z1 > 0": "negative"}]}},
        {"id": "grows", "kind": "lyapunov", "expr": F0, "assume": assume,
         "grows_on": {"state": "Z1 > 0", "parameter": "alpha",
                      "intervals": [["-oo", "0"]]}},
    )
    assert r1.status == "refuted" and "positive" in r1.detail
    assert r2.status == "refuted" and "intervals computed" in r2.detail
    assert r3.status == "refuted"


def test_specialisation_when_matters(transverse):
    law, model = transverse
    a, b = check(law, model,
                 {"id": "a", "kind": "invariant_measure", "expr": "1/Z2", "when": {"alpha": "0"}},
                 {"id": "b", "kind": "invariant_measure", "expr": "1/Z2",
                  "when": {"alpha": "1/2"}})
    assert a.status == "proved" and b.status == "refuted"


def write_law(tmp_path: Path, claim: str) -> Path:
    src = (derive.law_path("classic").read_text().split("# ----")[0]) + claim
    p = tmp_path / "mylaw.toml"
    p.write_text(src)
    return p


@pytest.mark.parametrize("claim, key", [
    ('[[claims]]\nid = "x"\nkind = "first_integral"\nform = "dimensional"\nexpr = "P"\n'
     'colour = "red"\n', "unknown key(s) colour"),
    ('[[claims]]\nid = "x"\nkind = "first_integral"\nform = "dimensional"\n', "missing key 'expr'"),
    ('[[claims]]\nid = "x"\nkind = "first_integral"\nform = "dimensional"\nexpr = "P"\n'
     'expected = "maybe"\n', "expected"),
    ('[[claims]]\nid = "x"\nkind = "lyapunov"\nform = "dimensional"\nexpr = "P"\n'
     'regions = [{ state = "P > 0", sign = "up" }]\n', "regions[0].sign"),
    ('[[claims]]\nid = "x"\nkind = "first_integral"\nform = "dimensional"\nexpr = "Q + 1"\n',
     "expr: undeclared symbol 'Q'"),
    ('[[claims]]\nid = "x"\nkind = "first_integral"\nform = "dimensional"\nexpr = "P"\n'
     'when = { nope = "0" }\n', "when.nope"),
    ('[[claims]]\nid = "x"\nkind = "lyapunov"\nform = "dimensional"\nexpr = "P"\n'
     'regions = [{ state = "P + 1", sign = "positive" }]\n', "expected a relation"),
])
def test_malformed_claim_names_file_and_key(tmp_path, claim, key):
    p = write_law(tmp_path, claim)
    with pytest.raises(LawError) as exc:
        verify_law(str(p))
    msg = str(exc.value)
    assert str(p) in msg and "[[claims]][0] (x)" in msg and key in msg
    assert "\n" not in msg


def test_two_points_eq03_by_exact_evaluation():
    """Two points on two frequencies: eq03 is decided through exact rational evaluation
    (the numerator is too large to expand), and a printed dM with one sign changed is
    refuted by the same test."""
    law = derive.load_law("two_masses")
    model = derive.derive(law)
    eq03 = next(c for c in law.claims if c["id"] == "eq03")
    wrong = {**eq03, "id": "eq03-wrong", "expected": "refuted",
             "rhs": [eq03["rhs"][0], "-m*v1*(c1*omega - c2_t)", *eq03["rhs"][2:]]}
    good, bad = check(law, model, eq03, wrong)
    assert good.status == "proved" and "dM = printed (exact evaluation)" in good.detail
    assert bad.status == "refuted" and "dM: derived" in bad.detail
