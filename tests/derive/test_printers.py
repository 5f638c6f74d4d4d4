"""The code printers of derive/codegen/printers.py: every function the law grammar allows prints for
numpy and for CasADi, with the backend's own names, and the printed functions agree with
each other and with an mpmath evaluation of the sympy expression, with and without common
subexpressions."""

from __future__ import annotations

import casadi
import numpy as np
import pytest
import sympy as sp

from derive.codegen import printers
from derive.law import grammar as law_grammar

x, y, z = sp.symbols("x y z", real=True)
ARGS = (x, y, z)
# sample domain: x, y in (0.5, 2) (log, sqrt, negative powers), z in (-1, 1)

# one expression per function of the grammar (arguments chosen inside its domain)
GRAMMAR = {
    "sin": sp.sin(x + z), "cos": sp.cos(2 * y), "tan": sp.tan(z / 2), "exp": sp.exp(-z * x),
    "log": sp.log(x * y), "sqrt": sp.sqrt(x + y), "sinh": sp.sinh(z), "cosh": sp.cosh(z - x),
    "tanh": sp.tanh(3 * z), "atan2": sp.atan2(z, x), "Abs": sp.Abs(z - sp.Rational(1, 3)),
}
OTHERS = {
    "pi": sp.pi * x,
    "integer power": x**3 - y**4,
    "negative power": 1 / x**2 + 1 / y,
    "rational power": x**sp.Rational(3, 2) + y**sp.Rational(-1, 2) + x**sp.Rational(2, 3),
    "rational": sp.Rational(2, 7) * y - sp.Rational(5, 3),
    "shared subexpressions": (sp.sin(x) + y)**2 + (sp.sin(x) + y)**3 / sp.cos(z)
                             + sp.log(sp.sin(x) + y + 2) * sp.exp(sp.sin(x) + y),
    "nested": sp.cos(sp.Rational(1, 2) * sp.sin(x * z)) * sp.sqrt(1 + sp.tanh(y)**2),
}


def test_the_table_covers_the_law_grammar():
    assert set(law_grammar.FUNCTIONS) == set(GRAMMAR)
    assert set(law_grammar.CONSTANTS) == {"pi"}


def _source(backend: str, exprs, cse: bool) -> str:
    """A Python function f(x, y, z) -> list of outputs, as the code generator prints it."""
    pr = printers.printer(backend)
    lines, outs = printers.body(exprs, pr, cse=cse)
    return "\n".join(["def f(x, y, z):", *lines, f"    return [{', '.join(outs)}]"]) + "\n"


def _numpy_function(exprs, cse):
    ns = {"numpy": np}
    exec(_source("numpy", exprs, cse), ns)
    return ns["f"]


def _casadi_function(exprs, cse):
    ns = {"casadi": casadi}
    exec(_source("casadi", exprs, cse), ns)
    syms = [casadi.SX.sym(str(s)) for s in ARGS]
    return casadi.Function("f", syms, [casadi.vertcat(*ns["f"](*syms))])


CASES = {**GRAMMAR, **OTHERS}


@pytest.mark.parametrize("name", sorted(CASES))
def test_prints_with_the_backends_own_names(name):
    e = CASES[name]
    npx = printers.printer("numpy").doprint(e)
    cax = printers.printer("casadi").doprint(e)
    assert "casadi" not in npx and "numpy" not in cax and "math." not in npx + cax
    own = {"Abs": ("numpy.abs", "casadi.fabs"), "atan2": ("numpy.arctan2", "casadi.atan2"),
           "pi": ("numpy.pi", "casadi.pi"), "sqrt": ("numpy.sqrt", "casadi.sqrt")}
    if name in own:
        assert own[name][0] in npx and own[name][1] in cax, (npx, cax)
    elif name in GRAMMAR:
        assert f"numpy.{name}(" in npx and f"casadi.{name}(" in cax, (npx, cax)


@pytest.mark.parametrize("cse", [True, False])
def test_numpy_and_casadi_agree_with_mpmath_at_random_points(cse):
    names = sorted(CASES)
    exprs = [CASES[n] for n in names]
    f_np = _numpy_function(exprs, cse)
    f_ca = _casadi_function(exprs, cse)
    ref = sp.lambdify(ARGS, exprs, modules="mpmath")
    rng = np.random.default_rng(2024 + cse)
    pts = np.column_stack([rng.uniform(0.5, 2, 20), rng.uniform(0.5, 2, 20),
                           rng.uniform(-1, 1, 20)])
    got_np = np.array([np.broadcast_to(v, (20,)) for v in f_np(*pts.T)]).T   # vectorised
    for i, p in enumerate(pts):
        want = np.array([float(v) for v in ref(*p)])
        got_ca = np.array(f_ca(*p)).ravel()
        for j, n in enumerate(names):
            assert got_np[i, j] == pytest.approx(want[j], rel=1e-12, abs=1e-12), (n, "numpy")
            assert got_ca[j] == pytest.approx(want[j], rel=1e-12, abs=1e-12), (n, "casadi")


def test_cse_shares_subexpressions():
    e = OTHERS["shared subexpressions"]
    lines, outs = printers.body([e], printers.printer("casadi"), cse=True)
    assert lines and all(line.lstrip().startswith("_c") for line in lines)
    assert printers.body([e], printers.printer("casadi"), cse=False)[0] == []


def test_piecewise_and_min_max_print_without_extra_imports():
    e = sp.Piecewise((x, z > 0), (sp.Min(x, y, 1), True)) + sp.Max(z, 0)
    f_np = _numpy_function([e], True)
    f_ca = _casadi_function([e], True)
    for p in [(0.7, 1.5, 0.3), (1.7, 1.2, -0.4), (0.6, 0.8, -0.9)]:
        want = float(e.subs(dict(zip(ARGS, p, strict=True))))
        assert float(np.asarray(f_np(*p)[0])) == pytest.approx(want)
        assert float(f_ca(*p)) == pytest.approx(want)
    src = _source("numpy", [e], True)
    assert "functools" not in src and "math." not in src


def test_casadi_printer_refuses_what_it_cannot_print():
    with pytest.raises(Exception, match="(?i)not supported|cannot|print"):
        printers.printer("casadi").doprint(sp.besselj(0, x))


def test_a_sum_of_thousands_of_terms_is_printed_in_parts_that_compile():
    """Python's compiler recurses once per operator of a chain: a printed sum of about 3000
    terms does not compile. printers.body splits every sum or product longer than CHUNK into
    parts, each a further subexpression, so the function compiles and gives the value."""
    import numpy as np

    xs = sp.symbols("x0:3000")
    # sp.Add of the list, not sum(): adding one term at a time is quadratic (minutes)
    e = sp.Add(*[(i % 5 + 1) * xs[i] ** (i % 3 + 1) for i in range(3000)])
    assert len(e.args) > 5 * printers.CHUNK
    for backend in ("numpy", "casadi"):
        lines, outs = printers.body([e], printers.printer(backend))
        assert all(line.count(" + ") < 2 * printers.CHUNK for line in lines + outs)
        if backend == "numpy":
            src = ("def f(x):\n" + "\n".join(f"    x{i} = x[{i}]" for i in range(3000)) + "\n"
                   + "\n".join(lines) + f"\n    return {outs[0]}\n")
            scope = {"numpy": np}
            exec(compile(src, "generated", "exec"), scope)
            values = np.linspace(-1, 1, 3000)
            want = sum((i % 5 + 1) * values[i] ** (i % 3 + 1) for i in range(3000))
            assert np.isclose(scope["f"](values), want, rtol=1e-12)
