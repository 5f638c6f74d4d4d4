"""The search rediscovers the paper's invariants from the laws alone."""

import itertools

import pytest
import sympy as sp

import derive
from derive import search
from derive.law.symbols import M, P, t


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
    from derive.verify.decide import Frame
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
    from sleigh import cli  # noqa: F401  (cli first: it registers the commands)
    from sleigh.cli import invariants as cli_invariants

    assert cli_invariants.search_max_terms() == search.MAX_CONDITION_TERMS


# ---------------------------------------------------------------- laws with several angles
def test_swinging_rotor_compound_angle_is_searched():
    """cos(A*sin(Omega*t)) in the positions: a pair (sin, cos) for the compound angle next
    to the law's own; Z1 and Z2 are integrals exactly when delta = 0."""
    model = derive.derive(derive.load_law("swinging_rotor"))
    system = model.dimensionless
    n = names(system)
    found = search.first_integrals(system, degree=1)
    assert {(f.expr, f.conditions) for f in found} == {
        (n["Z1"], ((n["delta"], 0),)), (n["Z2"], ((n["delta"], 0),))}
    sym = {f.detail for f in search.symmetries(system)}
    assert "Z2 -> -Z2, tau -> tau + pi" in sym and "Z1 -> -Z1, tau -> -tau" in sym


def test_time_generators_of_compound_and_commensurate_angles():
    from derive.algebra.timegens import TimeGens

    tau, A = sp.symbols("tau A")
    exprs = [sp.cos(A * sp.sin(tau)) ** 2 * sp.sin(2 * tau), sp.sin(3 * tau) * sp.cos(tau / 2),
             sp.exp(sp.sin(tau))]
    g = TimeGens(exprs, tau)
    linear = [p for p in g.pairs if p.linear]
    assert len(linear) == 1 and linear[0].angle == tau / 2      # the common base angle
    compound = [p for p in g.pairs if not p.linear]
    assert [p.angle for p in compound] == [A * sp.sin(tau)]
    assert sp.simplify(g.from_gens(compound[0].rate) - A * sp.cos(tau)) == 0
    assert [o.func for o in g.opaque] == [sp.exp(sp.sin(tau))]
    for e in exprs:   # written in the generators and back: the same function
        assert sp.simplify(g.from_gens(g.to_gens(e)) - e) == 0


def test_search_refuses_non_periodic_time_in_one_line():
    from derive.algebra.timegens import TimeGens
    from derive.errors import SearchError

    tau = sp.Symbol("tau")
    with pytest.raises(SearchError) as exc:
        TimeGens([tau * sp.sin(tau)], tau).to_gens(tau * sp.sin(tau))
    assert "\n" not in str(exc.value) and "periodic" in str(exc.value)


def test_three_point_law_degree_1_ends_and_says_what_it_left_out():
    model = derive.derive(derive.load_law("three_points"))
    rep = search.search(model, degree=1)
    assert not [f for f in rep.findings if f.kind == "first_integral" and not f.conditions]
    assert rep.notes and all("\n" not in n for n in rep.notes)


# ---------------------------------------------------------------- Darboux duplicates
def test_darboux_polynomial_times_a_function_of_time_is_not_new(transverse):
    from derive.search.darboux import _same_up_to_time

    n = names(transverse)
    tau = transverse.time
    Z2 = n["Z2"]
    assert _same_up_to_time(Z2 * (sp.sin(tau) + 2) ** 2, Z2, transverse)
    assert _same_up_to_time(3 * n["mu"] * Z2, Z2, transverse)
    assert not _same_up_to_time(Z2 * n["Z1"], Z2, transverse)
    assert not _same_up_to_time(Z2 + sp.sin(tau), Z2, transverse)
    rels = [r for r in search.invariant_densities(transverse)[1]]
    for a, b in itertools.combinations(rels, 2):
        assert not (a.conditions == b.conditions and _same_up_to_time(a.expr, b.expr, transverse))


# ---------------------------------------------------------------- findings unchanged
#: the findings of the search before the ring of several angles and the modular screening
#: (sleigh invariants LAW --degree 1 --json), as (kind, expression, conditions)
BEFORE = {
    "transverse": {
        ("first_integral", "Z2", ("Eq(delta, 0)",)),
        ("darboux_polynomial", "Z2", ("Eq(alpha, 0)",)),
        ("invariant_density", "1/Z2", ("Eq(alpha, 0)",)),
        ("invariant_density", "1", ("Eq(delta, 0)",)),
        ("symmetry", None, ()),
    },
}


def test_findings_unchanged_on_a_shipped_law():
    model = derive.derive(derive.load_law("transverse"))
    rep = search.search(model, degree=1)
    got = {(f.kind, f.as_dict()["expression"], tuple(f.conditions_text())) for f in rep.findings}
    assert got == BEFORE["transverse"]
    assert sorted(f.detail for f in rep.findings if f.kind == "symmetry") == [
        "Z1 -> -Z1, Z2 -> -Z2, tau -> pi - tau", "Z1 -> -Z1, tau -> -tau",
        "Z2 -> -Z2, tau -> tau + pi"]


def test_modular_rank_is_a_lower_bound_and_full_rank_proves_no_solution():
    from derive.search.coefficients import PRIME, modular_rank

    rows = [{0: 1, 1: 2}, {0: 2, 1: 4}, {1: 1}]
    assert modular_rank(rows)[0] == 2
    assert modular_rank([{0: PRIME}])[0] == 0


def test_one_zero_test_for_both_families():
    """simplify.is_zero (yes/no) is a view of simplify.zero_test, and radicals.is_zero (the
    same test with square roots and parameter charts) returns the same Verdict, which reads
    both ways."""
    from derive.algebra import radicals
    from derive.algebra import zero as simplify

    x, a = sp.symbols("x a", positive=True)
    tau = sp.Symbol("tau")
    zero = sp.sin(a * sp.sin(tau)) ** 2 + sp.cos(a * sp.sin(tau)) ** 2 - 1   # compound angle
    v = simplify.zero_test(zero)
    assert v and tuple(v) == (True, "exact")
    assert simplify.is_zero(zero) is True
    assert not simplify.zero_test(zero + x)
    ok, how = radicals.is_zero(sp.sqrt(x) ** 2 - x)
    assert ok is True and how == "exact"
    ok, how = radicals.is_zero(sp.sqrt(x) - x)
    assert ok is False


def test_a_coefficient_system_without_admissible_zero_is_proved_so():
    """darboux._no_admissible_zero: a proof that the conditions of a Darboux candidate have
    no solution with the positive parameters > 0 (then sympy's solve is not run); False
    whenever an admissible common zero exists, which sympy's solve confirms."""
    from derive.search.darboux import _no_admissible_zero

    m, r = sp.symbols("m r", positive=True)
    a, e = sp.symbols("a e", real=True)
    pos = [a, e, m, r]
    assert _no_admissible_zero([m * r + e**2], pos)                           # one definite
    assert _no_admissible_zero([a * m**3 * r**3, m + r + a * e], pos)         # a = 0, then m + r
    assert _no_admissible_zero([(a - e) * m, a**2 * r + m - e * a * r], pos)  # a = e, then m
    for system in ([a * m, e - a],                    # a = e = 0
                   [a * m, m - r + a],                # a = 0, m = r
                   [a * e - m],                       # m = a*e, a*e > 0
                   [(a - 1) * (a + e), m - r * a]):   # a = 1, m = r
        assert not _no_admissible_zero(sorted(system, key=sp.count_ops), pos), system
        sols = sp.solve(system, [a, e, m, r], dict=True)
        assert sols, system
    assert not _no_admissible_zero([m + 1 / r], pos)                         # not a polynomial


# ---------------------------------------------------------------- large laws
def test_full_rank_at_a_point_proves_no_integral_and_never_hides_one(transverse):
    """integrals._full_rank_at_a_point builds the system at an integer point of the
    parameters: full rank there is a proof that no integral exists for generic parameters
    (transverse: Z2 only when delta = 0), and where one exists (the classic sleigh's
    energy) the rank is not full, so the search goes on to find it."""
    from derive.search.coefficients import _Ring
    from derive.search.integrals import _full_rank_at_a_point

    assert _full_rank_at_a_point(transverse, _Ring(transverse), 1, 2)
    classic = derive.derive(derive.load_law("classic")).dimensional
    assert not _full_rank_at_a_point(classic, _Ring(classic), 2, 2)
    leaf = search.first_integrals(classic, degree=2, depth=0)
    assert [f.conditions for f in leaf] == [()]


def test_rational_conditions_are_substituted_in_the_sparse_rings(transverse, monkeypatch):
    """The entries of a branch under a rational condition (mu = delta/(delta - 2)) are the
    same field elements whether substituted in sympy's sparse rings or as expressions."""
    from derive.search import integrals
    from derive.search.coefficients import _Field, _Ring

    n = names(transverse)
    ring = _Ring(transverse)
    cols, _labels = integrals._integral_system(ring, 2, 2)
    sub = {n["mu"]: n["delta"] / (n["delta"] - 2)}
    fld = _Field(tuple(p for p in ring.params if p not in sub))
    entries = integrals._Entries(ring.params)
    fast = entries._compose_rational(cols, sub, fld)

    def refuse(*_a):
        raise ZeroDivisionError

    monkeypatch.setattr(integrals._Entries, "_compose_rational", refuse)
    slow = entries.convert(cols, sub, fld)
    assert any(fast) and fast == slow


def test_density_coefficients_come_from_the_sparse_ring(transverse):
    """_Ring.coeffs_field of a PolyElement equals the field elements of the expression
    path (coeffs, then _Field.of)."""
    from derive.search.coefficients import _Field, _Ring

    ring = _Ring(transverse)
    fld = _Field(ring.params)
    p = ring.Qp * ring.poly(ring.S) - ring.Q_div()
    fast = ring.coeffs_field(p, fld)
    slow = {k: fld.of(v) for k, v in ring.coeffs(p.as_expr()).items()}
    assert fast and fast == slow


def test_a_divergence_with_a_denominator_of_its_own_is_part_of_Q(transverse):
    """The common denominator Q holds the divergence's denominator where the right-hand
    side does not (it used to end the density search with 'a denominator does not divide
    the common denominator')."""
    import dataclasses

    from derive.search.coefficients import _Ring

    n = names(transverse)
    extra = dataclasses.replace(transverse,
                                divergence=transverse.divergence + 1 / (n["mu"] + 7))
    ring = _Ring(extra)
    back = ring.from_sc(ring.Q_div().as_expr()) / ring.from_sc(ring.Q)
    assert sp.cancel(sp.expand_trig(back - extra.divergence)) == 0
    assert search.invariant_densities(extra) is not None


def test_the_symmetry_screen_keeps_symmetries_and_rejects_the_rest(transverse):
    """symmetries._Screen: the compiled right-hand side at a random point and its image
    keeps Z1 -> -Z1, tau -> -tau (a symmetry, (3.5)) and rejects Z1 -> -Z1 alone."""
    import random

    from derive.search.symmetries import _Screen

    n = names(transverse)
    tau = transverse.time
    syms = sorted(set(transverse.state) | {tau} | set(transverse.parameters), key=str)
    screen = _Screen(transverse, syms, random.Random(5))
    assert screen.fn is not None
    assert not screen.rejects((-1, 1), -1, {n["Z1"]: -n["Z1"], n["Z2"]: n["Z2"], tau: -tau})
    assert screen.rejects((-1, 1), 1, {n["Z1"]: -n["Z1"], n["Z2"]: n["Z2"], tau: tau})


def test_products_are_reduced_on_the_way_to_the_same_normal_form(transverse):
    """_Ring._reduced (C**2 -> 1 - S**2 after every product) gives the normal form that
    reducing the full expansion once gives."""
    from derive.search.coefficients import _Ring

    ring = _Ring(transverse)
    S, C = ring.S, ring.C
    Z1, Z2 = transverse.state
    e = ((C**3 + 2 * S * C + Z1) ** 3 * (C**2 - S + Z2) * (S**2 * C + 3)
         + (C + Z1 * Z2) ** 2 * C**5)
    fast = ring._reduced(e)
    assert fast == ring.reduce_p(ring.poly(sp.expand(e)))
    assert max(m[ring.R.gens.index(ring.R(C))] for m in fast.keys()) == 1


def test_a_rational_substitution_vanishes_exactly_where_the_expression_does():
    """coefficients.RationalSubstitution: the numerator of a polynomial under p = n/d is 0
    exactly when the substituted expression cancels to 0."""
    from derive.search.coefficients import RationalSubstitution, _Field

    a, b, c = sp.symbols("a b c")
    sub = {a: b / (c - 1)}
    fld = _Field((b, c))
    rs = RationalSubstitution((a, b, c), sub, (b, c), fld.K.field.ring, [fld.of(sub[a])])
    R = sp.polys.rings.ring((a, b, c), sp.QQ)[0]
    for e in (a * (c - 1) - b, a**2 * (c - 1) ** 2 - b**2, a * c - a - b + b * c,
              3 * a**3 * (c - 1) ** 2 - 3 * a * b**2 + c, sp.Integer(0) * a + b):
        terms = dict(R.from_expr(sp.expand(e)).items())
        num, top = rs.numerator(terms)
        exact = sp.cancel(e.xreplace(sub))
        assert (not num) == (exact == 0), e
        if num:
            assert sp.cancel(num.as_expr() / rs.dpow(top).as_expr() - exact) == 0


def test_a_written_fraction_is_read_off_and_nested_ones_go_through_together():
    """coefficients._as_fraction: a product of polynomials and inverse powers is split as
    it stands; anything with an inverse inside a factor is left to together; both give the
    same rational function."""
    from derive.search.coefficients import _as_fraction

    x, y, a = sp.symbols("x y a")
    flat = sp.Mul(x + y, sp.Pow(a**2 + 1, -2), sp.Rational(1, 3), evaluate=False)
    num, den = _as_fraction(flat)
    assert den == (a**2 + 1) ** 2 and sp.expand(num - (x + y) / 3) == 0
    nested = (x + 1 / y) / (a + 1)
    num, den = _as_fraction(nested)
    assert not num.has(1 / y) and sp.cancel(num / den - nested) == 0


def _same_fractions(a, b) -> bool:
    """Whether two rings of one system hold the same f_i = N_i/Q and divergence."""
    return (all(a.reduce_p(n * b.Qp - m * a.Qp) == 0 for n, m in zip(a.Np, b.Np, strict=True))
            and a.reduce_p(a.Q_div() * b.Qp - b.Q_div() * a.Qp) == 0)


def test_a_large_right_hand_side_is_made_a_fraction_from_its_tree(monkeypatch, tmp_path):
    """coefficients._Ring._written_fraction (used above WRITTEN_NODES): the fraction built
    in the ring from the written tree is the one sympy's together gives. Forced on the
    shipped rotor law, whose dimensional right-hand side is a sum of nested fractions,
    and on the written dimensionless form of it (derive.mechanics.model.FRACTION_TERMS 0)."""
    from derive.mechanics import model as model_module
    from derive.search import coefficients

    law = derive.load_law("rotor")
    model = derive.derive(law)
    copy = tmp_path / "rotor.toml"          # a copy: derived afresh, not the session's model
    copy.write_text(law.path.read_text())
    monkeypatch.setattr(model_module, "FRACTION_TERMS", 0)
    written = derive.derive(derive.load_law(copy)).dimensionless
    assert written.rhs != model.dimensionless.rhs
    dimensional = model.dimensional
    for system in (dimensional, written):
        monkeypatch.setattr(coefficients, "WRITTEN_NODES", 10**9)
        together = coefficients._Ring(system)
        monkeypatch.setattr(coefficients, "WRITTEN_NODES", 0)
        tree = coefficients._Ring(system)
        assert _same_fractions(tree, together)
    x = sp.Symbol("x")
    with pytest.raises(derive.errors.SearchError, match="not a rational function"):
        tree._written_fraction(sp.sqrt(1 / (x + 1)))
