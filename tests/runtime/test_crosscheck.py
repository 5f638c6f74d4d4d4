"""Numeric cross-checks on the generated claim functions (numpy and scipy only)."""

import types

import numpy as np
import pytest

from sleigh.analysis import crosscheck
from sleigh.core import registry


@pytest.fixture(scope="module")
def mod():
    """The dynamics and the claims module of transverse (dimensionless) as one namespace."""
    return crosscheck.claims_namespace(registry.find("transverse"), "dimensionless")


def test_claims_live_in_their_own_modules():
    entry = registry.find("transverse")
    dyn = entry.module("dimensionless")
    claims = entry.module("dimensionless", "claims_numpy")
    assert not hasattr(dyn, "CLAIMS") and not any(n.startswith("claim_") for n in vars(dyn))
    assert "Inv01" in claims.CLAIMS and claims.CLAIM_STATUS["Inv01"] == "proved"
    cas = entry.module("dimensionless", "claims_casadi")
    assert cas.CLAIMS == claims.CLAIMS and cas.CLAIM_STATUS == claims.CLAIM_STATUS


@pytest.mark.parametrize("cid", ["sec3.1-integral-Z2", "Inv01", "sec3.3-half-period",
                                 "sec3.3-density", "eq2312-F+", "eq31"])
def test_transverse_claims_pass(cid):
    checks = crosscheck.crosscheck("transverse", ids={cid})
    assert checks and all(c.ok for c in checks), [c.as_dict() for c in checks]


def test_generated_claim_functions_broadcast(mod):
    assert "Inv01" in mod.CLAIMS and mod.CLAIM_STATUS["eq0044-v1"] == "refuted"
    F = getattr(mod, mod.CLAIMS["eq2312-F+"]["functions"]["value"])
    y = np.random.default_rng(0).normal(size=(4, 2))
    p = np.array([0.0, 0.3, 0.6, 0.7])
    assert F(0.0, y, p).shape == (4,)
    assert F(0.0, y, p, k_plus=2.0).shape == (4,)


def fake_module(mod, value):
    """The generated transverse module with one made-up claim."""
    ns = types.SimpleNamespace(rhs=mod.rhs, region=mod.region, period=mod.period,
                               STATE=mod.STATE, PARAMETERS=mod.PARAMETERS, claim_fake=value)
    return ns


def test_wrong_integral_drifts(mod):
    fake = fake_module(mod, lambda t, y, p: np.asarray(y)[..., 0])        # Z1 is no integral
    entry = {"kind": "first_integral", "functions": {"value": "claim_fake"}, "when": {}}
    c = crosscheck._first_integral("Z1", fake, entry, np.random.default_rng(1))
    assert c.ok is False and "drift" in c.detail


def test_wrong_density_fails_liouville(mod):
    fake = fake_module(mod, lambda t, y, p: 1.0 / np.asarray(y)[..., 0])  # 1/Z1 is no density
    entry = {"kind": "invariant_measure", "functions": {"value": "claim_fake"},
             "when": {"alpha": 0.0}}
    c = crosscheck._density("1/Z1", fake, entry, np.random.default_rng(2))
    assert c.ok is False


def test_wrong_involution_does_not_come_back(mod):
    def wrong(t, y, p):                                                  # Z2 -> -Z2 alone
        y = np.asarray(y, dtype=float)
        return np.concatenate([[t], [y[0], -y[1]], p])

    fake = fake_module(mod, wrong)
    entry = {"kind": "involution", "functions": {"map": "claim_fake"}, "when": {}}
    c = crosscheck._involution("bad", fake, entry, np.random.default_rng(3))
    assert c.ok is False


def test_invariant_relation_sigma_s_holds():
    checks = crosscheck.crosscheck("transverse", ids={"sec3.3-Sigma-s"})
    assert checks and all(c.ok for c in checks), [c.as_dict() for c in checks]


def test_wrong_invariant_relation_is_left(mod):
    # omega~ = 0, i.e. Z2 = alpha*mu*cos(tau), is invariant only for alpha = 0 (eqVL)
    def omega_zero(t, y, p):
        return np.asarray(y)[..., 1] - np.asarray(p)[..., 0] * np.asarray(p)[..., 2] * np.cos(t)

    fake = fake_module(mod, omega_zero)
    entry = {"kind": "invariant_relation", "functions": {"value": "claim_fake"}, "when": {}}
    c = crosscheck._invariant_relation("omega=0", fake, entry, np.random.default_rng(4))
    assert c.ok is False and "distance" in c.detail
    entry["when"] = {"alpha": 0.0}
    c = crosscheck._invariant_relation("omega=0", fake, entry, np.random.default_rng(4))
    assert c.ok is True, c.detail


def test_claims_numpy_and_casadi_modules_agree():
    """Every generated claim function: the CasADi module gives the numpy module's values."""
    entry = registry.find("transverse")
    npm = entry.module("dimensionless", "claims_numpy")
    cam = entry.module("dimensionless", "claims_casadi")
    rng = np.random.default_rng(3)
    compared = 0
    for cid, c in npm.CLAIMS.items():
        for name in c["functions"].values():
            t, y, p = rng.uniform(0, 6), rng.uniform(-1, 1, 2), rng.uniform(0.2, 0.6, 4)
            q = rng.uniform(-1, 1, 3)
            args = (t, y, q, p) if c["takes_q"] and "q" in getattr(cam, name)().name_in() \
                else (t, y, p)
            sym = list(c["symbols"].values())
            want = np.ravel(getattr(npm, name)(*args))
            got = np.ravel(np.array(getattr(cam, name)()(*args, *sym)))
            np.testing.assert_allclose(got, want, rtol=1e-11, atol=1e-11, err_msg=f"{cid} {name}")
            compared += 1
    assert compared > 20
