"""The search rediscovers the paper's invariants from the laws alone."""

import pytest
import sympy as sp

import derive
from derive import search
from derive.law import M, P, t


@pytest.fixture(scope="module")
def transverse():
    return derive.derive(derive.load_law("transverse")).dimensionless


def names(system):
    return {str(s): s for s in (*system.state, *system.parameters)}


def test_transverse_integral_Z2_exactly_when_delta_is_zero(transverse):
    found = search.first_integrals(transverse, degree=2)
    n = names(transverse)
    assert len(found) == 1
    f = found[0]
    assert f.expr == n["Z2"]
    assert f.conditions == ((n["delta"], 0),)
    assert f.conditions_text() == ["Eq(delta, 0)"]
    assert sp.sympify(f.conditions_text()[0]) == sp.Eq(sp.Symbol("delta"), 0)


def test_transverse_density_one_over_Z2_exactly_when_alpha_is_zero(transverse):
    dens, rels = search.invariant_densities(transverse)
    n = names(transverse)
    darboux = [(r.expr, dict(r.conditions)) for r in rels]
    assert (n["Z2"], {n["alpha"]: 0}) in darboux
    nontrivial = [d for d in dens if d.expr != 1]
    assert [(d.expr, dict(d.conditions)) for d in nontrivial] == [(1 / n["Z2"], {n["alpha"]: 0})]
    # for generic parameters nothing: no density of this type without a condition
    assert all(d.conditions for d in dens)
    # for delta = 0 the flow preserves volume and Z2 is an integral
    assert any(d.expr == 1 and dict(d.conditions) == {n["delta"]: 0} for d in dens)


def test_transverse_symmetries(transverse):
    found = {f.detail for f in search.symmetries(transverse)}
    assert "Z1 -> -Z1, tau -> -tau" in found                # Inv01 (3.5)
    assert "Z2 -> -Z2, tau -> tau + pi" in found            # section 3.3, for every alpha


def test_classic_energy():
    model = derive.derive(derive.load_law("classic"))
    found = search.first_integrals(model.dimensional, degree=2)
    generic = [f for f in found if not f.conditions]
    assert len(generic) == 1
    from derive.invariants import Frame
    T = Frame(model, "dimensional").T_state
    ratio = sp.cancel(generic[0].expr / T)
    assert ratio.free_symbols.isdisjoint({P, M})


def test_balanced_integral_eqL():
    model = derive.derive(derive.load_law("balanced"))
    found = search.first_integrals(model.dimensional, degree=1)
    assert len(found) == 1 and not found[0].conditions
    L = model.c2 * P + M
    ratio = sp.cancel(found[0].expr / L)
    assert not ratio.has(P, M, t)
    rep = search.search(model, degree=1, forms=["dimensionless"])
    assert any(f.kind == "first_integral" and str(f.expr) == "Z2" for f in rep.findings)


def test_findings_as_json_strings_parse():
    model = derive.derive(derive.load_law("classic"))
    rep = search.search(model, degree=2)
    for f in rep.findings:
        d = f.as_dict()
        if d["expression"] is not None:
            sp.sympify(d["expression"])
        for c in d["conditions"]:
            assert isinstance(sp.sympify(c), sp.Eq)


def test_conditions_with_long_factors_are_pruned_and_said(transverse):
    """max_terms bounds the factors branched on; what is left out is reported, not lost
    silently (with max_terms = 0 the condition delta = 0 is not explored)."""
    pruned = set()
    assert search.first_integrals(transverse, degree=1, max_terms=0, pruned=pruned) == []
    assert pruned
    assert search.first_integrals(transverse, degree=1)[0].conditions == \
        ((names(transverse)["delta"], 0),)


def test_cli_default_max_terms_is_the_search_default():
    from sleigh import cli, cli_invariants  # noqa: F401  (cli first: it registers the commands)

    assert cli_invariants.search_max_terms() == search.MAX_CONDITION_TERMS
