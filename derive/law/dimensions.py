"""Physical dimensions of a law's parameters, and the check that every expression of the
law is consistent with them (docs/laws.md, "Dimensions").

A parameter may state its dimension, ``dim = "M L^2 T^-1"``: a product of the base
dimensions M (mass), L (length) and T (time) with integer powers, or ``"1"`` for a
dimensionless one. When one parameter states it, every parameter must, and every
expression of the law is checked: the terms of a sum have one dimension, the argument of
``sin cos tan exp log sinh cosh tanh`` is dimensionless, an exponent is a dimensionless
number, and each key has the dimension its meaning gives it (a position is a length, a
mass a mass, ...). Time ``t`` has dimension T. The number 0 has every dimension; any
other number is dimensionless.

The check walks the text of each expression (already checked by derive.law.grammar, so only
numbers, names, ``+ - * / **`` and the whitelisted calls occur), not the sympy
expression built from it, so what is checked is what the user wrote.
"""

from __future__ import annotations

import ast
import re
from fractions import Fraction

import sympy as sp

from derive.algebra.functions import TABLE
from derive.errors import LawError
from derive.law.grammar import CONSTANTS, FUNCTIONS
from derive.law.names import path_text

#: a dimension: the powers of (M, L, T)
Dim = tuple[Fraction, Fraction, Fraction]
_BASES = "MLT"
ONE: Dim = (Fraction(0), Fraction(0), Fraction(0))
#: the dimension of the number 0 (it has every dimension)
ANY = None


def dim(m=0, l=0, t=0) -> Dim:  # noqa: E741 - the base dimension L
    return (Fraction(m), Fraction(l), Fraction(t))


MASS, LENGTH, TIME = dim(m=1), dim(l=1), dim(t=1)
INERTIA = dim(m=1, l=2)
#: the dimensions of the reserved names (docs/laws.md, "Reserved names")
RESERVED_DIMS: dict[str, Dim] = {
    "t": TIME, "m": MASS, "c1": LENGTH, "c2": LENGTH, "I": INERTIA,
    "k": dim(m=1, l=2, t=-1), "P": dim(m=1, l=1, t=-1), "M": dim(m=1, l=2, t=-1),
    "v1": dim(l=1, t=-1), "omega": dim(t=-1), "x": LENGTH, "y": LENGTH, "phi": ONE,
}
#: what each key of a law means, as a dimension
FRICTION_ALONG = dim(m=1, t=-1)        # the force -c_s v1
FRICTION_TURNING = dim(m=1, l=2, t=-1)  # the torque -c_w omega

_FACTOR = re.compile(r"([MLT])(?:\^([+-]?\d+))?")
_EXAMPLE = '"L", "M L^2", "T^-1", "M L^2 T^-1" or "1"'


def parse_dim(text: object) -> Dim:
    """The dimension written ``text`` (``"M L^2 T^-1"``, ``"L/T"``, ``"1"``); ValueError
    saying what was expected otherwise."""
    if not isinstance(text, str) or not text.strip():
        raise ValueError(f"expected a dimension such as {_EXAMPLE}, got {text!r}")
    s = text.replace("**", "^")
    parts = s.split("/")
    if len(parts) > 2:
        raise ValueError(f"expected at most one '/' in a dimension, got {text!r}")
    powers = [Fraction(0)] * 3
    for sign, part in zip((1, -1)[: len(parts)], parts, strict=True):
        tokens = [tok for tok in re.split(r"[\s*]+", part.strip()) if tok]
        if not tokens:
            raise ValueError(f"expected a dimension such as {_EXAMPLE}, got {text!r}")
        for tok in tokens:
            if tok == "1":
                continue
            hit = _FACTOR.fullmatch(tok)
            if not hit:
                raise ValueError(f"expected a product of M, L and T with integer powers, such "
                                 f"as {_EXAMPLE}, got {text!r}")
            powers[_BASES.index(hit.group(1))] += sign * int(hit.group(2) or 1)
    return tuple(powers)


def show_dim(d: Dim | None) -> str:
    """``M L^2 T^-1``; ``1`` for a dimensionless quantity."""
    if d is ANY:
        return "any dimension (zero)"
    out = []
    for base, p in zip(_BASES, d, strict=True):
        if p == 1:
            out.append(base)
        elif p:
            out.append(f"{base}^{p}")
    return " ".join(out) or "1"


def _named(d: Dim) -> str:
    names = {MASS: "a mass", LENGTH: "a length", TIME: "a time", INERTIA: "a moment of inertia",
             ONE: "dimensionless"}
    return f"{names[d]} ({show_dim(d)})" if d in names else show_dim(d)


def _text(node: ast.AST, source: str, limit: int = 50) -> str:
    s = ast.get_source_segment(source, node) or ast.unparse(node)
    s = s if len(s) <= limit else s[: limit - 3] + "..."
    return repr(s)


class _Walk:
    """The dimension of an expression, from its checked syntax tree. Each node gives
    ``(dimension, value)``: the value is the sympy number of a constant subtree (for
    exponents), else None."""

    def __init__(self, dims: dict[str, Dim], where: str, source: str):
        self.dims, self.where, self.source = dims, where, source

    def text(self, node: ast.AST) -> str:
        return _text(node, self.source)

    def fail(self, what: str) -> LawError:
        return LawError(f"{self.where}: {what} (see docs/laws.md, Dimensions)")

    def walk(self, node: ast.AST):
        if isinstance(node, ast.Constant):
            value = sp.Rational(repr(node.value)) if isinstance(node.value, float) \
                else sp.Integer(node.value)
            return (ANY if value == 0 else ONE), value
        if isinstance(node, ast.Name):
            if node.id in CONSTANTS:
                return ONE, CONSTANTS[node.id]
            if node.id not in self.dims:
                raise self.fail(f"no dimension for {node.id!r}")
            return self.dims[node.id], None
        if isinstance(node, ast.UnaryOp):
            d, v = self.walk(node.operand)
            return d, (None if v is None else (-v if isinstance(node.op, ast.USub) else v))
        if isinstance(node, ast.BinOp):
            if isinstance(node.op, (ast.Add, ast.Sub)):
                return self.sum([node.left, node.right], "the terms of a sum")
            (da, va), (db, vb) = self.walk(node.left), self.walk(node.right)
            value = None
            if isinstance(node.op, ast.Pow):
                return self.power(node, da, va, db, vb)
            if va is not None and vb is not None:
                value = va * vb if isinstance(node.op, ast.Mult) else (va / vb if vb != 0 else None)
            if da is ANY:
                return ANY, value
            if db is ANY:
                return (ANY if isinstance(node.op, ast.Mult) else da), value
            sign = 1 if isinstance(node.op, ast.Mult) else -1
            return tuple(a + sign * b for a, b in zip(da, db, strict=True)), value
        if isinstance(node, ast.Call):
            name = node.func.id
            argument = TABLE[name].argument          # derive.algebra.functions
            if argument == "ratio":
                self.sum(node.args, f"the two arguments of {name}")
                return ONE, None
            d, v = self.walk(node.args[0])
            value = None if v is None else FUNCTIONS[name](v)
            if argument == "same":
                return d, value
            if argument == "half":
                return (ANY if d is ANY else tuple(p / 2 for p in d)), value
            if d not in (ANY, ONE):
                raise self.fail(f"the argument of {name} must be dimensionless, but "
                                f"{self.text(node.args[0])} is {show_dim(d)}")
            return ONE, value
        raise self.fail(f"{type(node).__name__} has no dimension")   # excluded by derive.law.grammar

    def sum(self, nodes, what: str):
        """Terms (of a left-nested chain of + and -) that must share one dimension."""
        terms = []
        stack = list(nodes)
        while stack:
            n = stack.pop(0)
            if isinstance(n, ast.BinOp) and isinstance(n.op, (ast.Add, ast.Sub)) and \
                    what == "the terms of a sum":
                stack[:0] = [n.left, n.right]
            else:
                terms.append(n)
        found, first, value = ANY, None, sp.Integer(0)
        for n in terms:
            d, v = self.walk(n)
            value = None if (value is None or v is None) else value + v
            if d is ANY:
                continue
            if found is ANY:
                found, first = d, n
            elif d != found:
                raise self.fail(f"{what} must have one dimension, but {self.text(first)} is "
                                f"{show_dim(found)} and {self.text(n)} is {show_dim(d)}")
        return found, (value if what == "the terms of a sum" else None)

    def power(self, node, da, va, db, vb):
        if db not in (ANY, ONE):
            raise self.fail(f"an exponent must be dimensionless, but {self.text(node.right)} is "
                            f"{show_dim(db)}")
        value = va**vb if va is not None and vb is not None else None
        if da is ANY or da == ONE:
            return da, value
        if vb is None or not vb.is_Rational:
            raise self.fail(f"{self.text(node.left)} has dimension {show_dim(da)}, so its exponent "
                            f"must be a rational number, not {self.text(node.right)}")
        q = Fraction(int(vb.p), int(vb.q))
        return tuple(p * q for p in da), value


def dimension_of(text: object, dims: dict[str, Dim], where: str) -> Dim | None:
    """The dimension of a law expression (a string or a TOML number already accepted by
    derive.law.grammar.parse_expr); ``where`` starts the one-line LawError of an inconsistency."""
    if isinstance(text, (int, float)):
        return ANY if text == 0 else ONE
    tree = ast.parse(text.strip(), mode="eval").body
    return _Walk(dims, where, text.strip()).walk(tree)[0]


def check(text: object, expected: Dim, dims: dict[str, Dim], where: str) -> None:
    """Refuse ``text`` unless it is consistent and has the dimension ``expected``."""
    d = dimension_of(text, dims, where)
    if d is not ANY and d != expected:
        shown = text if isinstance(text, (int, float)) else text.strip()
        shown = shown if len(str(shown)) <= 50 else str(shown)[:47] + "..."
        raise LawError(f"{where}: expected {_named(expected)}, but {str(shown)!r} is "
                       f"{show_dim(d)} (see docs/laws.md, Dimensions)")


def check_law(path, data: dict, dims: dict[str, Dim]) -> None:
    """Check every expression of a law's raw tables (already read and parsed by
    derive.law.format) against the parameters' dimensions ``dims`` (t and the reserved names are
    added here)."""
    scope = dict(dims, t=TIME)
    reserved = dict(RESERVED_DIMS, **dims)

    def at(where: str) -> str:
        return f"{path_text(path)}: {where}"

    head = data.get("law", {})
    if "period" in head:
        check(head["period"], TIME, scope, at("[law] period"))
    platform = data.get("platform", {})
    for key, default, expected in (("mass", "m_s", MASS), ("inertia", "I_s", INERTIA)):
        label = f"[platform] {key}" + ("" if key in platform else f" (default {default})")
        check(platform.get(key, default), expected, scope, at(label))
    for i, e in enumerate(platform.get("com", ["d1", "d2"])):
        label = f"[platform] com[{i}]" + ("" if "com" in platform else " (default)")
        check(e, LENGTH, scope, at(label))
    for i, p in enumerate(data.get("points", [])):
        check(p["mass"], MASS, scope, at(f"[[points]][{i}] mass"))
        for j, e in enumerate(p["rho"]):
            check(e, LENGTH, scope, at(f"[[points]][{i}] rho[{j}]"))
    for key, where_pos in (("rotors", "center"), ("bodies", "position")):
        for i, b in enumerate(data.get(key, [])):
            w = f"[[{key}]][{i}]"
            check(b.get("mass", "0"), MASS, scope, at(f"{w} mass"))
            check(b["inertia"], INERTIA, scope, at(f"{w} inertia"))
            check(b["angle"], ONE, scope, at(f"{w} angle"))
            for j, e in enumerate(b.get(where_pos, ["0", "0"])):
                check(e, LENGTH, scope, at(f"{w} {where_pos}[{j}]"))
    dissipation = data.get("dissipation", {})
    for key, expected in (("along", FRICTION_ALONG), ("turning", FRICTION_TURNING)):
        if key in dissipation:
            check(dissipation[key], expected, scope, at(f"[dissipation] {key}"))
    dimless = data.get("dimensionless", {})
    for key in ("time", "state", "parameters", "position"):
        for name, e in (dimless.get(key) or {}).items():
            check(e, ONE, reserved, at(f"[dimensionless] {key}.{name}"))


__all__ = ["ANY", "Dim", "ONE", "RESERVED_DIMS", "check", "check_law", "dimension_of",
           "parse_dim", "show_dim"]
