"""`sleigh derive` as text and LaTeX: each printed equation is the derived one (checked
numerically at random points), sums are free of sin(a)**2 + cos(a)**2 for every angle a,
and every line of --latex is a LaTeX formula that matplotlib's mathtext renders."""

from __future__ import annotations

import random
from pathlib import Path

import pytest
import sympy as sp

import derive
from derive.report.present import collect, format_system, pythagoras, readable, tex_text
from tests.conftest import SHIPPED

from ..runner import run

THREE = Path(__file__).resolve().parent / "laws" / "three_points.toml"
LAWS = [*SHIPPED, str(THREE)]


def _pythagorean_pairs(e) -> list:
    """(angle, sum) for every sum in ``e`` holding c*sin(a)**2 and c*cos(a)**2 with the same
    coefficient c: the identity sin**2 + cos**2 = 1 left unused. (A sum such as
    I*sin(a)**2 + m*l**2*cos(a)**2, the snakeboard's inertia about its turning point, has
    no such pair: either way of writing it keeps one square.)"""
    out = []
    for add in e.atoms(sp.Add):
        sq = {f: set() for f in (sp.sin, sp.cos)}
        for term in add.args:
            for f in sp.Mul.make_args(term):
                if f.is_Pow and f.exp == 2 and isinstance(f.base, (sp.sin, sp.cos)):
                    sq[f.base.func].add((f.base.args[0], sp.cancel(term / f)))
        out += [(a, add) for a, _ in sq[sp.sin] & sq[sp.cos]]
    return out


def _agree(printed, derived, symbols, rng) -> bool:
    for _ in range(3):
        vals = {s: sp.Rational(rng.randint(3, 17), 10) * (1 if s.is_positive or rng.random() < .5 else -1)
                for s in symbols}
        a, b = sp.N(printed.xreplace(vals), 30), sp.N(derived.xreplace(vals), 30)
        if abs(a - b) > sp.Float(1e-20) * max(1, abs(b)):
            return False
    return True


@pytest.mark.parametrize("law", LAWS, ids=lambda s: Path(s).stem)
def test_text_is_the_derivation_in_a_shorter_form(models, law):
    model = models(law) if law in SHIPPED else derive.derive(derive.load_law(law))
    for system in model.forms:
        lines = format_system(model.law, system).splitlines()
        exprs = [*system.rhs, *system.velocities.values(), *system.configuration,
                 system.divergence]
        body = lines[2: 2 + len(exprs)]
        names = {str(s): s for s in (*system.state, system.time, *system.parameters,
                                     *system.configuration_state)}
        rng = random.Random(5)
        for line, expr in zip(body, exprs, strict=True):
            lhs, text = line.split(" = ", 1)
            printed = sp.sympify(text, locals=names)
            assert not _pythagorean_pairs(printed), (lhs, _pythagorean_pairs(printed)[:1])
            assert _agree(printed, expr, sorted(expr.free_symbols | printed.free_symbols,
                                                key=str), rng), lhs
            assert sp.count_ops(printed) <= sp.count_ops(expr), lhs


def test_three_point_law_loses_its_pythagorean_sums(capsys):
    """The law's moment of inertia holds m_3*r**2*(sin(3*Omega*t)**2 + cos(3*Omega*t)**2):
    the derivation keeps it, the text does not."""
    model = derive.derive(derive.load_law(THREE))
    assert any(_pythagorean_pairs(e) for e in model.dimensional.rhs)
    rc, out, _ = run(["derive", str(THREE)], capsys)
    assert rc == 0 and "cos(3*Omega*t)**2" not in out and "m_3*r**2" in out


def test_pythagoras_on_compound_angles():
    A, w, t, x, c = sp.symbols("A Omega t x c", real=True)
    th = A * sp.sin(w * t)
    e = c * sp.sin(th) ** 2 + c * sp.cos(th) ** 2 + x
    assert pythagoras(e) == c + x
    e2 = 2 * sp.sin(3 * w * t) ** 2 + 3 * sp.cos(3 * w * t) ** 2 + x
    out = pythagoras(e2)
    assert sp.expand((out - e2).subs(sp.cos(3 * w * t) ** 2, 1 - sp.sin(3 * w * t) ** 2)) == 0
    assert len(out.args) == 3
    # nested inside products and quotients, and a sum it cannot shorten is kept
    nested = (x + sp.sin(th) ** 2 + sp.cos(th) ** 2) / (1 + sp.sin(w * t) ** 2)
    assert pythagoras(nested) == (x + 1) / (1 + sp.sin(w * t) ** 2)
    assert pythagoras(sp.sin(w * t) ** 2 + x) == sp.sin(w * t) ** 2 + x


def test_readable_leaves_an_expression_over_the_size_bound_as_derived(monkeypatch):
    """Above present.READABLE_NODES nodes the rewrites are skipped (they compare sizes once
    per angle and per sum: minutes on a law of many harmonics); below it they apply."""
    from derive.report import present

    t, Omega = sp.symbols("t Omega")
    x = sp.Symbol("x")
    e = sum(sp.Symbol(f"b_{j}") * x * sp.sin(j * Omega * t) for j in range(1, 40))
    e += x * sp.sin(Omega * t) ** 2 + x * sp.cos(Omega * t) ** 2
    nodes = sum(1 for _ in sp.preorder_traversal(e))
    monkeypatch.setattr(present, "READABLE_NODES", nodes - 1)
    assert readable(e) == e
    monkeypatch.setattr(present, "READABLE_NODES", nodes + 1)
    shown = readable(e)
    assert sp.expand(shown - e.subs(sp.cos(Omega * t) ** 2, 1 - sp.sin(Omega * t) ** 2)) == 0
    assert sp.cos(Omega * t) not in shown.atoms(sp.cos)


def test_collect_factors_the_coefficients_of_the_variables():
    J, mu, tau, Z = sp.symbols("J mu tau Z", real=True)
    e = J - mu**2 * sp.sin(tau) ** 2 + mu * sp.sin(tau) ** 2
    out = collect(e, {tau, Z})
    assert sp.expand(out - e) == 0
    assert out.count(sp.sin(tau)) == 1
    assert readable(e, {tau}) == out


def test_cli_latex_prints_the_same_lines(capsys):
    rc, out, err = run(["derive", "transverse", "--latex"], capsys)
    assert rc == 0, err
    model = derive.derive(derive.load_law("transverse"))
    assert out.rstrip("\n") == format_system(model.law, model.dimensionless, latex=True)


@pytest.mark.parametrize("law", LAWS, ids=lambda s: Path(s).stem)
def test_latex_is_latex_only_and_renders(models, law):
    mathtext = pytest.importorskip("matplotlib.mathtext")
    parser = mathtext.MathTextParser("path")
    model = models(law) if law in SHIPPED else derive.derive(derive.load_law(law))
    for system in model.forms:
        lines = format_system(model.law, system, latex=True).splitlines()
        assert len(lines) >= 4 + len(system.region)
        for line in lines:
            assert line.strip() == line and line, repr(line)
            bare = line.replace(r"\text{", "\0")
            # nothing outside \text{...} is plain prose: no "v1 =", "physical:", "d x/d t"
            outside = "".join(part.split("}", 1)[-1] for part in bare.split("\0"))
            assert "physical" not in outside and not outside.startswith(("v1 ", "omega ", "div ")), line
            parser.parse(f"${line}$")


def test_tex_text_escapes_specials():
    assert tex_text("a_b 50% {x}") == r"\text{a\_b 50\% \{x\}}"


def test_structure_constants_are_those_of_the_lie_brackets():
    """The constants the derivation uses (computed by X^-1 = X^T) against the brackets
    [X_i, X_j] expressed in the frame by the general inverse and simplify()."""
    from derive.law.symbols import phi
    from derive.mechanics import equations as mechanics
    X = mechanics.frame_fields()
    cols = [X[:, i] for i in range(3)]
    J = [c.jacobian(mechanics.Q) for c in cols]
    c = mechanics.structure_constants()
    for i in range(3):
        for j in range(3):
            coeffs = sp.simplify(X.inv() * (J[j] * cols[i] - J[i] * cols[j]))
            for kk in range(3):
                assert sp.simplify(coeffs[kk] - c[(i, j, kk)]) == 0, (i, j, kk)
    assert any(v != 0 for v in c.values()) and phi not in set().union(*(v.free_symbols for v in c.values()))


def test_reduce_equations_refuses_a_kinetic_energy_that_is_not_quadratic():
    from derive.law.symbols import omega, v1
    from derive.mechanics import equations as mechanics
    T = v1**2 / 2 + omega**2 / 2
    assert mechanics.reduce_equations(T).rhs  # quadratic: reduced
    with pytest.raises(AssertionError, match="not quadratic"):
        mechanics.reduce_equations(T + v1**3)


def test_a_dimensionless_form_is_factored_only_below_the_size_bound(monkeypatch):
    """derive.mechanics.model._factored: sympy's multivariate factorisation of a large
    cancelled right-hand side takes most of a minute (a two-harmonic ellipse, 19135
    operations), so above FACTOR_OPS the cancelled fraction is kept as it is; below, the
    form is factored as before (every shipped law is below)."""
    from derive.mechanics import model

    x, y = sp.symbols("x y")
    e = sp.expand((x + y) ** 2 * (x - 2 * y))
    assert model._factored(e) == sp.factor(e) != e
    monkeypatch.setattr(model, "FACTOR_OPS", 3)
    assert model._factored(e) == e


def test_fraction_terms_counts_the_multiplied_out_fraction():
    """derive.algebra.zero.fraction_terms: the terms of numerator and denominator of
    together(e) multiplied out (here coprime, so those of the cancelled fraction), with a
    function application one generator; None for a floating-point coefficient."""
    from derive.algebra.zero import fraction_terms

    x, y = sp.symbols("x y")
    e = (x + y) ** 3 / (x - sp.sin(y)) + 1 / (x + 2)
    num, den = sp.fraction(sp.cancel(e))
    expected = len(sp.Add.make_args(sp.expand(num))) + len(sp.Add.make_args(sp.expand(den)))
    assert fraction_terms(e) == expected == 14
    assert fraction_terms(sp.Float(0.5) * x) is None


def _written_and_normal(monkeypatch, tmp_path, name):
    """The dimensionless form of the shipped law ``name`` (a copy, so derived afresh) as
    derived, and with every output kept as written (FRACTION_TERMS 0)."""
    from derive.mechanics import model

    copy = tmp_path / f"{name}.toml"
    copy.write_text(Path(derive.load_law(name).path).read_text())
    law = derive.load_law(copy)
    normal = derive.derive(law).dimensionless
    monkeypatch.setattr(model, "FRACTION_TERMS", 0)
    return normal, derive.derive(law).dimensionless


def test_a_large_dimensionless_form_is_kept_as_written_and_is_the_same_function(monkeypatch,
                                                                                tmp_path):
    """derive.mechanics.model._in_new_parameters: above FRACTION_TERMS the outputs are the
    written chain-rule form with the scales set (b = Omega = 1, the total mass 1), not the
    multiplied-out fraction. Forced on the shipped rotor law, each output (right-hand
    side, velocities, configuration, divergence) is exactly the cancelled one."""
    from derive.algebra.zero import zero_test

    normal, written = _written_and_normal(monkeypatch, tmp_path, "rotor")
    pairs = [*zip(normal.rhs, written.rhs, strict=True),
             *zip(normal.configuration, written.configuration, strict=True),
             (normal.velocities["omega"], written.velocities["omega"]),
             (normal.divergence, written.divergence)]
    allowed = {*written.state, written.time, *written.parameters, *written.configuration_state}
    assert written.rhs != normal.rhs          # another form ...
    for a, b in pairs:                        # ... of the same functions
        assert b.free_symbols <= allowed
        assert zero_test(a - b).value is True


def test_a_written_dimensionless_form_still_refuses_a_scale_it_depends_on(tmp_path, monkeypatch):
    """The written path shows independence of the scales by exact evaluation; a law whose
    dimensionless parameters miss I_s is refused there as on the normal path, naming I_s."""
    from derive.mechanics import model
    from tests.derive.test_law_errors import _bad

    f = tmp_path / "survivor.toml"
    f.write_text(_bad(', J = "(I_s + m_p*a**2)/(m*b**2)"', ""))
    monkeypatch.setattr(model, "FRACTION_TERMS", 0)
    with pytest.raises(derive.DerivationError, match=r"still depends on I_s"):
        derive.derive(derive.load_law(f))


def test_a_long_coefficient_of_T_is_kept_as_written_and_gives_the_same_system(monkeypatch,
                                                                               tmp_path):
    """derive.mechanics.equations._multiplied_out: the square of a long sum (a point on 30
    harmonics) stays a square rather than its 465 products; a short one is expanded as
    before. Forced on a copy of the shipped rotor law (EXPANSION_TERMS 0), the derived
    right-hand side is exactly the expanded derivation's."""
    from derive.algebra.zero import zero_test
    from derive.law.symbols import t
    from derive.mechanics import equations

    b = sp.Symbol("b")
    long_sum = sp.Add(*(b / j * sp.sin(j * t) for j in range(1, 31)))
    assert equations._multiplied_out(long_sum**2) == long_sum**2
    assert equations._multiplied_out((b + t) ** 2) == b**2 + 2 * b * t + t**2
    law = derive.load_law("rotor")
    copy = tmp_path / "rotor.toml"
    copy.write_text(Path(law.path).read_text())
    expanded = derive.derive(derive.load_law(copy)).dimensional
    monkeypatch.setattr(equations, "EXPANSION_TERMS", 0)
    kept = derive.derive(derive.load_law(copy)).dimensional
    assert kept.rhs != expanded.rhs
    for a, c in zip(expanded.rhs, kept.rhs, strict=True):
        assert zero_test(a - c).value is True
