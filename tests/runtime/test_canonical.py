"""The normal forms that let the compiled kernel compute equal values once
(:mod:`sleigh.tangent.canonical`): equal by the ring's laws is found, what is not equal is
never merged, and on a law with moving points the merged kernel does less and agrees with
the unmerged one."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import sleigh
from sleigh.core import registry
from sleigh.tangent import compiled
from sleigh.tangent.c_emitter import emit_split, instructions
from sleigh.tangent.canonical import equal_forms

from .test_lyapunov import _some_parameters, needs_compiled


def _forms(*exprs):
    """The normal forms of the outputs of a CasADi function of (a, b, c, d)."""
    import casadi as ca

    x = ca.SX.sym("x", 4)
    args = [x[i] for i in range(4)]
    outs = [v for e in exprs for v in e(*args)]
    fn = ca.Function("f", [x], [ca.vertcat(*outs)], {"live_variables": False, "cse": False})
    ins = instructions(fn)
    forms = equal_forms(ins)
    return [forms[i[0]] for op, i, _o, _c in ins if op == "OP_OUTPUT"]


def test_reordered_and_regrouped_values_have_one_form():
    """Sums and products in another order and grouping, a constant factor moved, a division
    as a product with a reciprocal, a difference as a sum with a negation, a square as a
    product: one form each."""
    import casadi as ca

    same = [
        (lambda a, b, c, d: [a + b + c], lambda a, b, c, d: [c + (b + a)]),
        (lambda a, b, c, d: [a * b * c], lambda a, b, c, d: [(c * a) * b]),
        (lambda a, b, c, d: [2 * a * b], lambda a, b, c, d: [a * (b + b)]),
        (lambda a, b, c, d: [a / (b * c)], lambda a, b, c, d: [(a / c) / b]),
        (lambda a, b, c, d: [a - b], lambda a, b, c, d: [-(b - a)]),
        (lambda a, b, c, d: [(a + b) ** 2], lambda a, b, c, d: [(b + a) * (a + b)]),
        (lambda a, b, c, d: [ca.sin(a * b + c)], lambda a, b, c, d: [ca.sin(c + b * a)]),
        (lambda a, b, c, d: [(a * d - b * c) / (c + d)],
         lambda a, b, c, d: [(-(c * b) + d * a) * (1 / (d + c))]),
    ]
    for u, v in same:
        f, g = _forms(u, v)
        assert f == g, (u, v)


def test_values_that_are_not_equal_have_other_forms():
    """Distribution is not applied (so a product of a sum stays apart from its expansion),
    and what is equal only for some inputs (an absolute value, a square root of a square,
    the sine of a negated angle, a difference or a quotient the other way round) is never
    one form."""
    import casadi as ca

    pairs = [
        (lambda a, b, c, d: [a * (b + c)], lambda a, b, c, d: [a * b + a * c]),
        (lambda a, b, c, d: [ca.fabs(a)], lambda a, b, c, d: [a]),
        (lambda a, b, c, d: [ca.sqrt(a * a)], lambda a, b, c, d: [a]),
        (lambda a, b, c, d: [ca.sin(-a)], lambda a, b, c, d: [ca.sin(a)]),
        (lambda a, b, c, d: [a - b], lambda a, b, c, d: [b - a]),
        (lambda a, b, c, d: [a / b], lambda a, b, c, d: [b / a]),
        (lambda a, b, c, d: [a + 1e-300], lambda a, b, c, d: [a]),
    ]
    for u, v in pairs:
        f, g = _forms(u, v)
        assert f != g, (u, v)


_OPS = ("add", "sub", "mul", "div", "neg", "sq", "sin", "cos", "sqrt", "fabs")


def _expression(draw_ops, x):
    """A CasADi expression and the same as a numpy function, from a list of operations on
    a stack seeded with the inputs."""
    import casadi as ca

    stack_c = [x[i] for i in range(4)]
    stack_n = [lambda v, i=i: v[i] for i in range(4)]
    for op, i, j in draw_ops:
        a, b = stack_c[i % len(stack_c)], stack_c[j % len(stack_c)]
        fa, fb = stack_n[i % len(stack_n)], stack_n[j % len(stack_n)]
        c, f = {
            "add": (a + b, lambda v, fa=fa, fb=fb: fa(v) + fb(v)),
            "sub": (a - b, lambda v, fa=fa, fb=fb: fa(v) - fb(v)),
            "mul": (a * b, lambda v, fa=fa, fb=fb: fa(v) * fb(v)),
            "div": (a / (1 + b * b), lambda v, fa=fa, fb=fb: fa(v) / (1 + fb(v) * fb(v))),
            "neg": (-a, lambda v, fa=fa: -fa(v)),
            "sq": (a * a, lambda v, fa=fa: fa(v) * fa(v)),
            "sin": (ca.sin(a), lambda v, fa=fa: np.sin(fa(v))),
            "cos": (ca.cos(a), lambda v, fa=fa: np.cos(fa(v))),
            "sqrt": (ca.sqrt(1 + a * a), lambda v, fa=fa: np.sqrt(1 + fa(v) * fa(v))),
            "fabs": (ca.fabs(a), lambda v, fa=fa: np.abs(fa(v))),
        }[op]
        stack_c.append(c)
        stack_n.append(f)
    return stack_c, stack_n


@settings(max_examples=150, deadline=None)
@given(st.lists(st.tuples(st.sampled_from(_OPS), st.integers(0, 40), st.integers(0, 40)),
                min_size=1, max_size=14))
def test_one_form_means_one_value(ops):
    """Soundness on random expressions: every two values of one normal form are equal at
    random inputs of both signs (to rounding, relative to their size)."""
    import casadi as ca

    x = ca.SX.sym("x", 4)
    cs, ns = _expression(ops, x)
    fn = ca.Function("f", [x], [ca.vertcat(*cs)], {"live_variables": False, "cse": False})
    ins = instructions(fn)
    forms = equal_forms(ins)
    out_form = [forms[i[0]] for op, i, _o, _c in ins if op == "OP_OUTPUT"]
    rng = np.random.default_rng(len(ops))
    v = rng.uniform(-2, 2, (4, 64))
    vals = [np.asarray(f(v), dtype=float) * np.ones(64) for f in ns]
    for a in range(len(cs)):
        for b in range(a):
            if out_form[a] == out_form[b]:
                scale = 1 + np.abs(vals[a]) + np.abs(vals[b])
                with np.errstate(invalid="ignore"):
                    bad = np.abs(vals[a] - vals[b]) > 1e-9 * scale
                assert not np.any(bad & np.isfinite(vals[a] + vals[b])), (ops, a, b)


@needs_compiled
def test_equal_values_of_a_law_with_moving_points_are_made_once():
    """three_points' rhs, Jacobian and divergence each write the determinant of the
    velocities' system their own way: merged, its table has at most two divisions a stage time
    instead of five, fewer entries and operations, and the steps fewer operations; the
    compiled period map built so agrees with the unmerged CasADi step (hoist=False) to
    rounding."""
    from sleigh.tangent.casadi_step import field_function

    entry = registry.find("three_points")
    names = entry.data["forms"]["dimensional"]["parameters"]
    s = sleigh.load("three_points", form="dimensional",
                    **_some_parameters(names, "dimensional"))
    field = field_function(s)
    got, ref = {}, {}
    emit_split(field, (0, 3), name="f", stats=got)
    emit_split(field, (0, 3), name="f", stats=ref, merge=False)
    assert ref["pre"]["div"] >= 5 and got["pre"]["div"] <= 2
    assert got["table"] < ref["table"]
    assert sum(got["pre"].values()) < 0.8 * sum(ref["pre"].values())
    assert sum(got["main"].values()) < sum(ref["main"].values())
    rng = np.random.default_rng(8)
    N = 9
    p = np.broadcast_to(s.p, (N, len(s.parameters))) * rng.uniform(0.9, 1.1, (N, 1))
    h = s.period / 32 * rng.uniform(0.9, 1.1, N)
    args = (rng.normal(scale=0.5, size=(N, 2)), np.broadcast_to(np.eye(2), (N, 2, 2)).copy(),
            rng.uniform(0, 5, N), p, h, 3, 1e8, -1)
    a = compiled.CompiledPeriodMap(s, steps=32).advance(*args)
    b = compiled.CompiledPeriodMap(s, steps=32, hoist=False).advance(*args)
    for k in (0, 1, 3):
        assert np.max(np.abs(a[k] - b[k]) / np.maximum(1.0, np.abs(b[k]))) < 1e-12, k


if __name__ == "__main__":  # pragma: no cover
    pytest.main([__file__])
