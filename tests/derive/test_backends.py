"""The backends of the generated code (docs/backends.md) and the one table of functions
(derive.algebra.functions): one list of specifications, one object per backend, the same
names bound by every backend, a body shared by two functions emitted once, the CasADi
modules' own period() and region(), and every stage asking the same table."""

from __future__ import annotations

import ast

import numpy as np
import pytest
import sympy as sp

import derive
from derive.algebra import functions
from derive.codegen import backends, claims, modules, printers
from derive.law import grammar
from sleigh.core.registry import entries, shipped_folder

SHIPPED = derive.shipped_laws()


def _module_text(law, form, key):
    entry = entries(shipped_folder())[law]
    return (shipped_folder() / entry.data["forms"][form][key]).read_text()


def _bound(text: str) -> dict[str, set[str]]:
    """function -> the law names it binds from its arguments (``name = _y[...]``)."""
    out = {}
    for node in ast.parse(text).body:
        if not isinstance(node, ast.FunctionDef):
            continue
        name = node.name[len("_build_"):] if node.name.startswith("_build_") else node.name
        got = {s.targets[0].id for s in node.body
               if isinstance(s, ast.Assign) and isinstance(s.targets[0], ast.Name)
               and isinstance(s.value, ast.Subscript) and isinstance(s.value.value, ast.Name)
               and s.value.value.id in ("_t", "_y", "_q", "_p")}
        got |= {s.targets[0].id for s in node.body if isinstance(s, ast.Assign)
                and isinstance(s.targets[0], ast.Name) and isinstance(s.value, ast.Name)
                and s.value.id == "_t"}
        if got:
            out[name] = out.get(name, set()) | got
    return out


# ------------------------------------------------------------------ the one table
def test_the_grammar_the_dimensions_and_the_printers_read_one_table():
    assert set(grammar.FUNCTIONS) == {f.name for f in functions.LAW}
    assert grammar.FUNCTIONS["atan2"] is sp.atan2 and grammar._ARITY["atan2"] == 2
    for name, f in functions.BY_CLASS.items():
        assert printers.CasadiPrinter().known_functions[name] == "casadi." + f.casadi
        assert printers.NumpyPrinter().known_functions[name] == "numpy." + f.numpy
    from derive.algebra import radicals
    assert radicals.OPAQUE == functions.OPAQUE


@pytest.mark.parametrize("backend", ["numpy", "casadi"])
def test_a_function_outside_the_table_is_refused_by_both_printers(backend):
    x = sp.Symbol("x")
    pr = printers.printer(backend)
    assert "sin" in pr.doprint(sp.sin(x))
    with pytest.raises(printers.UnknownFunction, match="asin is not in the table"):
        pr.doprint(sp.asin(x) + 1)


def test_every_law_function_has_an_interval_or_is_opaque_without_one():
    """A witness is found through every function the table gives an interval version;
    one without (sqrt is a power, atan2 is refused) is evaluated otherwise or not at all."""
    from mpmath import iv

    iv.dps = 30
    for f in functions.LAW:
        if f.interval is None:
            continue
        a = iv.mpf(["0.3", "0.31"])
        got = f.interval(iv, a)
        want = f.math(0.305)
        assert got.a <= want <= got.b, f.name


# ------------------------------------------------------------------ the specifications
def test_the_dynamics_specifications_are_the_same_for_every_backend():
    from tests.conftest import model_of

    system = model_of("transverse").dimensional
    specs = modules.dynamics_specs(system)
    assert [s.name for s in specs] == ["rhs", "jacobian", "parameter_jacobian", "velocities",
                                      "divergence", "actuators", "configuration", "period",
                                      "period_gradient", "region"]
    assert {s.name: s.arguments for s in specs}["period"] == ("p",)
    assert {s.name: s.arguments for s in specs}["period_gradient"] == ("p",)
    assert {s.name: s.shape for s in specs}["jacobian"] == (2, 2)
    assert {s.name: s.shape for s in specs}["parameter_jacobian"] == (2, len(system.parameters))
    for name in backends.BACKENDS:
        text = modules.module(backends.backend(name), '"""h"""', [], specs, system)
        defined = {n.name for n in ast.parse(text).body if isinstance(n, ast.FunctionDef)}
        assert {s.name for s in specs} <= defined, name


@pytest.mark.parametrize("law", SHIPPED)
def test_both_backends_bind_the_same_names_in_every_function(law):
    """The numpy and the CasADi modules of a form unpack their arguments alike (the whole
    configuration too, in the dynamics and in the claims modules)."""
    entry = entries(shipped_folder())[law]
    for form in entry.forms:
        for kind in ("", "claims_"):
            a = _bound(_module_text(law, form, f"{kind}numpy"))
            b = _bound(_module_text(law, form, f"{kind}casadi"))
            assert a == b, (law, form, kind)
        conf = _bound(_module_text(law, form, "numpy")).get("configuration")
        if conf is not None:
            assert set(entry.data["forms"][form]["configuration"]) <= conf


def test_a_body_shared_by_two_claims_is_emitted_once_and_gives_the_same_values():
    from tests.conftest import model_of, results_of

    system = model_of("transverse").dimensionless
    specs = claims.specs(system, results_of("transverse"))
    keys = [s.body_key() for s in specs]
    assert len(set(keys)) < len(keys), "transverse has claims with one body (eq31, eq33)"
    text = _module_text("transverse", "dimensionless", "claims_numpy")
    first = {}
    for s in specs:
        first.setdefault(s.body_key(), s.name)
    aliases = {s.name: first[s.body_key()] for s in specs if first[s.body_key()] != s.name}
    for name, of in aliases.items():
        assert f"    return {of}(" in text.split(f"def {name}(")[1].split("\ndef ")[0], name
    # the same values from both, in both backends
    entry = entries(shipped_folder())["transverse"]
    mod_np = entry.module("dimensionless", "claims_numpy")
    mod_ca = entry.module("dimensionless", "claims_casadi")
    rng = np.random.default_rng(3)
    y, p = rng.uniform(0.2, 0.8, 2), np.array([0.5, 0.3, 0.64, 0.25])
    for name, of in aliases.items():
        spec = next(s for s in specs if s.name == name)
        args = (0.4, y, [0.1, 0.2, 0.3], p) if "q" in spec.arguments else (0.4, y, p)
        extra = [v for _, v in spec.keywords]          # a claim's symbols, at their defaults
        assert np.allclose(getattr(mod_np, name)(*args), getattr(mod_np, of)(*args))
        assert np.allclose(np.array(getattr(mod_ca, name)()(*args, *extra)),
                           np.array(getattr(mod_ca, of)()(*args, *extra)))


@pytest.mark.parametrize("law", SHIPPED)
def test_the_casadi_period_and_region_are_the_numpy_ones(law):
    entry = entries(shipped_folder())[law]
    rng = np.random.default_rng(7)
    for form in entry.forms:
        mnp, mca = entry.module(form, "numpy"), entry.module(form, "casadi")
        p = rng.uniform(0.3, 0.9, len(mnp.PARAMETERS))
        assert np.allclose(np.array(mca.region()(p)).ravel(), mnp.region(p))
        if mnp.period(p) is None:
            assert mca.period() is None
        else:
            assert np.isclose(float(mca.period()(p)), float(mnp.period(p)))


def test_backends_doc_names_every_backend_and_piece():
    from tests.runtime.test_layers import REPO

    text = (REPO / "docs" / "backends.md").read_text()
    for name in backends.BACKENDS:
        assert f"`{name}`" in text or name in text
    for piece in ("access", "helpers", "function", "alias", "Spec", "BACKENDS"):
        assert piece in text, piece
