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
#: size limits of one expression (docs/laws.md, "Size limits"). The guard is on size:
#: the number of syntax nodes (numbers, names, operations, calls). Chains of one operator
#: (a flat sum of many harmonics, a long product) count as one level of nesting, so the
#: depth limit only stops pathological nesting (sin(sin(sin(...)))) before it can exhaust
#: the interpreter's recursion.
MAX_NODES = 1500
MAX_LENGTH = 20000
MAX_DEPTH = 32
MAX_POWER = 64
_SHOW_TEXT = 60


def parse_expr(text: object, symbols: Mapping[str, sp.Expr], *, where: str) -> sp.Expr:
    """Parse ``text`` into a sympy expression over ``symbols``.

    ``where`` names the place in the law file (``"file.toml: [points] rho[1]"``) and starts
    every error message.
    """
    if isinstance(text, bool) or not isinstance(text, (str, int, float)):
        raise LawError(f"{where}: expected an expression (a string or a number), got {_show(text)}")
    if isinstance(text, (int, float)):
        return _number(text, where, text)
    if len(text) > MAX_LENGTH:
        raise LawError(f"{where}: expression of {len(text)} characters is too large "
                       f"(at most {MAX_LENGTH})")
    if not text.strip():
        raise LawError(f"{where}: empty expression")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as exc:
        raise LawError(f"{where}: not a valid expression: {_show(text)} ({exc.msg})") from None
    except (RecursionError, MemoryError):
        raise LawError(f"{where}: expression nested too deeply to parse") from None
    nodes = sum(1 for n in ast.walk(tree.body) if isinstance(n, ast.expr))
    if nodes > MAX_NODES:
        raise LawError(f"{where}: expression of {nodes} syntax nodes is too large "
                       f"(at most {MAX_NODES}; see docs/laws.md)")
    return _Builder(symbols, where, text).build(tree.body, 0)


def _show(value: object) -> str:
    s = repr(value)
    return s if len(s) <= _SHOW_TEXT else s[: _SHOW_TEXT - 3] + "..."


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
        return LawError(f"{self.where}: {what} in {_show(self.text)}")

    def build(self, node: ast.AST, depth: int) -> sp.Expr:
        if depth > MAX_DEPTH:
            raise LawError(f"{self.where}: expression nested more than {MAX_DEPTH} levels deep "
                           "(see docs/laws.md)")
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
            if isinstance(node.op, ast.Pow):
                left, right = self.build(node.left, depth + 1), self.build(node.right, depth + 1)
                if right.is_number and abs(right) > MAX_POWER:
                    raise self.fail(f"exponent {right} is too large (at most {MAX_POWER})")
                return op(left, right)
            return self.chain(node, depth)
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

    def chain(self, node: ast.BinOp, depth: int) -> sp.Expr:
        """A left-nested chain a + b - c + ... (or a * b / c ...), walked iteratively: the
        whole chain is one level of nesting, and sums are built in one step, not term by
        term."""
        additive = isinstance(node.op, (ast.Add, ast.Sub))
        family = (ast.Add, ast.Sub) if additive else (ast.Mult, ast.Div)
        rights = []
        while isinstance(node, ast.BinOp) and isinstance(node.op, family):
            rights.append((node.op, node.right))
            node = node.left
        terms = [self.build(node, depth + 1)]
        for op, right in reversed(rights):
            e = self.build(right, depth + 1)
            if additive:
                terms.append(-e if isinstance(op, ast.Sub) else e)
            else:
                terms.append(1 / e if isinstance(op, ast.Div) else e)
        return sp.Add(*terms) if additive else sp.Mul(*terms)
