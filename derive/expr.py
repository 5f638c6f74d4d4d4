"""A whitelisting parser from law-file strings to sympy expressions.

Law files are data. Their expressions are parsed with :mod:`ast` and every node is checked
against a short whitelist (numbers, ``+ - * / **``, parentheses, declared symbols, reserved
names and a fixed set of functions) before a sympy expression is built from it node by node.
Nothing is ever passed to ``eval``, ``exec``, ``sympify`` or ``parse_expr``.
"""

from __future__ import annotations

import ast
from collections.abc import Mapping

import sympy as sp

from .errors import LawError

#: functions a law may call, with the sympy function each one builds
FUNCTIONS = {
    "sin": sp.sin,
    "cos": sp.cos,
    "tan": sp.tan,
    "exp": sp.exp,
    "log": sp.log,
    "sqrt": sp.sqrt,
    "sinh": sp.sinh,
    "cosh": sp.cosh,
    "tanh": sp.tanh,
    "atan2": sp.atan2,
    "Abs": sp.Abs,
}
#: arity of each function
_ARITY = {name: (2 if name == "atan2" else 1) for name in FUNCTIONS}
#: named constants
CONSTANTS = {"pi": sp.pi}

_BINOPS = {
    ast.Add: lambda a, b: a + b,
    ast.Sub: lambda a, b: a - b,
    ast.Mult: lambda a, b: a * b,
    ast.Div: lambda a, b: a / b,
    ast.Pow: lambda a, b: a**b,
}
_MAX_LENGTH = 4000
_MAX_DEPTH = 60
_MAX_POWER = 64


def parse_expr(text: object, symbols: Mapping[str, sp.Expr], *, where: str) -> sp.Expr:
    """Parse ``text`` into a sympy expression over ``symbols``.

    ``where`` names the place in the law file (``"file.toml: [points] rho[1]"``) and starts
    every error message.
    """
    if isinstance(text, bool) or not isinstance(text, (str, int, float)):
        raise LawError(f"{where}: expected an expression (a string or a number), got {_show(text)}")
    if isinstance(text, (int, float)):
        return _number(text, where, text)
    if len(text) > _MAX_LENGTH:
        raise LawError(f"{where}: expression longer than {_MAX_LENGTH} characters")
    if not text.strip():
        raise LawError(f"{where}: empty expression")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as exc:
        raise LawError(f"{where}: not a valid expression: {text!r} ({exc.msg})") from None
    return _Builder(symbols, where, text).build(tree.body, 0)


def _show(value: object) -> str:
    s = repr(value)
    return s if len(s) <= 60 else s[:57] + "..."


def _number(value: int | float, where: str, text: object) -> sp.Expr:
    if isinstance(value, bool):
        raise LawError(f"{where}: booleans are not numbers: {_show(text)}")
    if isinstance(value, int):
        return sp.Integer(value)
    if value != value or value in (float("inf"), float("-inf")):
        raise LawError(f"{where}: non-finite number in {_show(text)}")
    # exact: 0.1 means one tenth, so proofs stay exact
    return sp.Rational(repr(value))


class _Builder:
    def __init__(self, symbols: Mapping[str, sp.Expr], where: str, text: str):
        self.symbols = symbols
        self.where = where
        self.text = text

    def fail(self, what: str) -> LawError:
        return LawError(f"{self.where}: {what} in {self.text!r}")

    def build(self, node: ast.AST, depth: int) -> sp.Expr:
        if depth > _MAX_DEPTH:
            raise self.fail("expression nested too deeply")
        if isinstance(node, ast.Constant):
            if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
                raise self.fail(f"only numbers are allowed as constants, not {_show(node.value)}")
            return _number(node.value, self.where, self.text)
        if isinstance(node, ast.Name):
            name = node.id
            if name in self.symbols:
                return self.symbols[name]
            if name in CONSTANTS:
                return CONSTANTS[name]
            if name in FUNCTIONS:
                raise self.fail(f"function {name!r} used without a call")
            if name.startswith("__"):
                raise self.fail(f"forbidden name {name!r}")
            raise self.fail(f"undeclared symbol {name!r} (declare it in [parameters])")
        if isinstance(node, ast.BinOp):
            op = _BINOPS.get(type(node.op))
            if op is None:
                raise self.fail(f"operator {type(node.op).__name__} is not allowed")
            left, right = self.build(node.left, depth + 1), self.build(node.right, depth + 1)
            if isinstance(node.op, ast.Pow) and right.is_number and abs(right) > _MAX_POWER:
                raise self.fail(f"exponent {right} is too large (at most {_MAX_POWER})")
            return op(left, right)
        if isinstance(node, ast.UnaryOp):
            if isinstance(node.op, ast.USub):
                return -self.build(node.operand, depth + 1)
            if isinstance(node.op, ast.UAdd):
                return self.build(node.operand, depth + 1)
            raise self.fail(f"operator {type(node.op).__name__} is not allowed")
        if isinstance(node, ast.Call):
            if not isinstance(node.func, ast.Name):
                if isinstance(node.func, (ast.Attribute, ast.Lambda, ast.Subscript)):
                    self.build(node.func, depth + 1)   # names the construct and raises
                raise self.fail("only calls of the named functions are allowed")
            name = node.func.id
            if name not in FUNCTIONS:
                raise self.fail(
                    f"unknown function {name!r} (allowed: {', '.join(sorted(FUNCTIONS))})"
                )
            if node.keywords:
                raise self.fail(f"keyword arguments are not allowed in {name}()")
            if len(node.args) != _ARITY[name] or any(
                isinstance(a, ast.Starred) for a in node.args
            ):
                raise self.fail(f"{name}() takes {_ARITY[name]} argument(s)")
            return FUNCTIONS[name](*(self.build(a, depth + 1) for a in node.args))
        if isinstance(node, ast.Attribute):
            raise self.fail("attribute access is not allowed")
        if isinstance(node, ast.Lambda):
            raise self.fail("lambda is not allowed")
        if isinstance(node, ast.Subscript):
            raise self.fail("subscripts are not allowed")
        raise self.fail(f"{type(node).__name__} is not allowed")
