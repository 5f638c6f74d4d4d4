"""A whitelisting parser from law-file strings to sympy expressions, and to numeric
evaluators.

Law files are data. Their expressions are parsed with :mod:`ast` and every node is checked
against a short whitelist (numbers, ``+ - * / **``, parentheses, declared symbols, reserved
names and a fixed set of functions) before an expression is built from it node by node.
Nothing is ever passed to ``eval``, ``exec``, ``sympify`` or ``parse_expr``.

One walk of the tree does the checking; what it builds is chosen by an *algebra*:
:func:`parse_expr` builds sympy expressions, :func:`numeric_expr` a tree of closures that
evaluates the expression on numbers or arrays (the curves of a parameter chart,
docs/architecture.md). Both accept the same texts and refuse the others with the same
one-line messages, with one exception: :func:`parse_expr` also bounds the exact numbers
sympy folds from several literals (``1e30*(b + 1e30)`` holds 10**60), which floats need not.
"""

from __future__ import annotations

import ast
import math
from collections.abc import Callable, Mapping

import sympy as sp

from derive.algebra.functions import LAW, LAW_FUNCTIONS
from derive.errors import LawError

#: functions a law may call, with the sympy function each one builds (the one table:
#: derive.algebra.functions)
FUNCTIONS = dict(LAW_FUNCTIONS)
#: the same functions on floats (the default of :func:`numeric_expr`; pass numpy's for arrays)
MATH_FUNCTIONS = {f.name: f.math for f in LAW}
#: arity of each function
_ARITY = {f.name: f.arity for f in LAW}
#: named constants
CONSTANTS = {"pi": sp.pi}
_NUMERIC_CONSTANTS = {"pi": math.pi}

_BINOPS = (ast.Add, ast.Sub, ast.Mult, ast.Div, ast.Pow)
#: size limits of one expression (docs/laws.md, "Size limits"). The guard is on size:
#: the number of syntax nodes (numbers, names, operations, calls). Chains of one operator
#: (a flat sum of many harmonics, a long product) count as one level of nesting, so the
#: depth limit only stops pathological nesting (sin(sin(sin(...)))) before it can exhaust
#: the interpreter's recursion.
MAX_NODES = 1500
MAX_LENGTH = 20000
MAX_DEPTH = 32
MAX_POWER = 64
#: limits on numbers (docs/laws.md, "Numbers"): a literal integer has at most MAX_DIGITS
#: digits; every number, written or folded from numbers while reading (2**64, 1e20*1e20),
#: is 0 or between 1/MAX_MAGNITUDE and MAX_MAGNITUDE in absolute value, and as a fraction
#: has a numerator and a denominator of at most MAX_FRACTION_DIGITS digits. A power of
#: numbers is estimated before it is evaluated. Exact arithmetic on larger numbers makes
#: the later stages (factoring, the report) take unbounded time.
MAX_DIGITS = 30
MAX_MAGNITUDE = 10**30
MAX_FRACTION_DIGITS = 40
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
    tree = _checked_tree(text, where)
    unknown = _UNDECLARED_IN_CLAIM if "[[claims]]" in where else _UNDECLARED
    e = _Builder(_SympyAlgebra(symbols, where, text), where, text, unknown).build(tree, 0)
    _check_numbers(e, where)
    return e


#: the message for a name that is not in scope: in the law's tables, and in a claim (whose
#: names are those of its form, its symbols and its define; docs/claims.md)
_UNDECLARED = "undeclared symbol {name} (declare it in [parameters])"
_UNDECLARED_IN_CLAIM = ("undeclared symbol {name} (not a name of this claim's form; a constant "
                        "of the claim goes in its symbols, e.g. symbols = { {bare} = 1.5 }, "
                        "see docs/claims.md)")


def _digits(n: int) -> int:
    """The number of decimal digits of ``n`` (without converting it to a string)."""
    n = abs(int(n))
    return 1 if n < 10 else int(math.log10(n)) + 1


def _magnitude_ok(value) -> bool:
    """0, or |value| in [1/MAX_MAGNITUDE, MAX_MAGNITUDE] (exact for rationals)."""
    if value == 0:
        return True
    if isinstance(value, float):
        return 1 / MAX_MAGNITUDE <= abs(value) <= float(MAX_MAGNITUDE)
    r = abs(sp.Rational(value))
    return sp.Rational(1, MAX_MAGNITUDE) <= r <= MAX_MAGNITUDE


def _check_numbers(e: sp.Expr, where: str) -> None:
    """Every exact number of ``e`` within the limits (after folding)."""
    for r in e.atoms(sp.Rational):
        if max(_digits(r.p), _digits(r.q)) > MAX_FRACTION_DIGITS:
            raise LawError(f"{where}: a number of more than {MAX_FRACTION_DIGITS} digits "
                           "results from the numbers of the expression (see docs/laws.md)")
        if not _magnitude_ok(r):
            raise LawError(f"{where}: a number of magnitude about 1e{_log10(r):+.0f} results "
                           f"from the numbers of the expression (between 1e-30 and 1e30 or "
                           "0; see docs/laws.md)")


def _log10(r) -> float:
    r = sp.Rational(r)
    return math.log10(abs(r.p)) - math.log10(r.q)


class NumericExpr:
    """A checked expression as a tree of closures: ``expr(values)`` evaluates it with the
    names bound by the mapping ``values`` (numbers or broadcasting arrays); ``names`` are the
    names it uses, ``text`` the text it came from."""

    def __init__(self, text: str, root: _Node, names: frozenset):
        self.text = text
        self.names = names
        self._root = root

    def __call__(self, values: Mapping[str, object]):
        missing = sorted(self.names - set(values))
        if missing:
            raise KeyError(f"no value for {', '.join(missing)} in {_show(self.text)}")
        return self._root(values)

    def __repr__(self) -> str:
        return f"NumericExpr({self.text!r})"


def numeric_expr(text: object, names, *, where: str,
                 functions: Mapping[str, Callable] | None = None,
                 unknown: str | None = None, show_text: bool = True) -> NumericExpr:
    """Parse ``text`` with the whitelist of :func:`parse_expr` into a numeric evaluator over
    the allowed ``names`` (no ``eval``: a tree of closures over ``functions``, a mapping
    from every name in :data:`FUNCTIONS` to a callable, :data:`MATH_FUNCTIONS` by default;
    numpy's ufuncs evaluate it on arrays). Arithmetic uses the Python operators, so arrays
    broadcast.

    ``where`` starts every error message (a :class:`LawError` of one line); ``unknown`` is
    the message for a name that is not allowed, with ``{name}`` where the name goes
    (default: the name and the allowed names), and ``show_text=False`` leaves the text out
    of the messages (when ``where`` already shows it).
    """
    functions = MATH_FUNCTIONS if functions is None else functions
    missing = sorted(set(FUNCTIONS) - set(functions))
    if missing:
        raise ValueError(f"numeric_expr: no callable for {', '.join(missing)}")
    if isinstance(text, bool) or not isinstance(text, (str, int, float)):
        raise LawError(f"{where}: expected an expression (a string or a number), got {_show(text)}")
    names = frozenset(names)
    if unknown is None:
        unknown = "unknown name {name} (expected one of: " + (", ".join(sorted(names)) or "none") + ")"
    shown = text if show_text else None
    if isinstance(text, (int, float)):
        _number(text, where, text)   # the same refusals (booleans, non-finite)
        return NumericExpr(str(text), _Const(float(text)), frozenset())
    tree = _checked_tree(text, where)
    alg = _NumericAlgebra(names, functions)
    root = _Builder(alg, where, shown, unknown).build(tree, 0)
    return NumericExpr(text, root, frozenset(alg.used))


def _checked_tree(text: str, where: str) -> ast.expr:
    """The ast of ``text`` after the checks of size, emptiness and syntax."""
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
    return tree.body


def _show(value: object) -> str:
    s = repr(value)
    return s if len(s) <= _SHOW_TEXT else s[: _SHOW_TEXT - 3] + "..."


def _literal_problem(value: int | float) -> str | None:
    """Why a literal number is refused (docs/laws.md, "Numbers"), or None."""
    if isinstance(value, int) and _digits(value) > MAX_DIGITS:
        return f"a number of {_digits(value)} digits is too long (at most {MAX_DIGITS})"
    if not _magnitude_ok(value):
        return (f"the number {value:.3g} is out of range (0 or between 1e-30 and 1e30 in "
                "absolute value)")
    return None


def _number(value: int | float, where: str, text: object) -> sp.Expr:
    if isinstance(value, bool):
        raise LawError(f"{where}: booleans are not numbers: {_show(text)}")
    if isinstance(value, float) and (value != value or value in (float("inf"), float("-inf"))):
        raise LawError(f"{where}: non-finite number in {_show(text)}")
    problem = _literal_problem(value)
    if problem:
        raise LawError(f"{where}: {problem} (see docs/laws.md)")
    if isinstance(value, int):
        return sp.Integer(value)
    # exact: 0.1 means one tenth, so proofs stay exact
    return sp.Rational(repr(value))


# ---------------------------------------------------------------------- the algebras
class _SympyAlgebra:
    """What the checked walk builds for :func:`parse_expr`: sympy expressions."""

    def __init__(self, symbols: Mapping[str, sp.Expr], where: str, text: str):
        self.symbols, self.where, self.text = symbols, where, text

    def has(self, name):
        return name in self.symbols

    def name(self, name):
        return self.symbols[name]

    def number(self, value):
        return _number(value, self.where, self.text)

    def constant(self, name):
        return CONSTANTS[name]

    def value(self, e):
        """The number ``e`` is, or None (for the limit on exponents)."""
        return e if e.is_number else None

    def log_size(self, e):
        """The largest log10 of a numerator or denominator of the numbers in ``e``."""
        sizes = [math.log10(max(abs(r.p), r.q)) for r in e.atoms(sp.Rational) if r.p]
        return max(sizes, default=0.0)

    def power(self, a, b):
        return a**b

    def neg(self, a):
        return -a

    def call(self, name, args):
        return FUNCTIONS[name](*args)

    def chain(self, additive, first, rest):
        if additive:
            return sp.Add(first, *(-e if inverse else e for inverse, e in rest))
        return sp.Mul(first, *(1 / e if inverse else e for inverse, e in rest))


class _Node:
    """A closure of the numeric tree: ``node(values)``."""

    __slots__ = ("fn",)

    def __init__(self, fn):
        self.fn = fn

    def __call__(self, values):
        return self.fn(values)


class _Const(_Node):
    """A constant leaf; constant operations are folded so the exponent limit sees them."""

    __slots__ = ("value",)

    def __init__(self, value: float):
        self.value = value
        super().__init__(lambda values: value)


class _NumericAlgebra:
    """What the checked walk builds for :func:`numeric_expr`: closures over numbers."""

    def __init__(self, names, functions):
        self.names, self.functions, self.used = names, functions, set()

    def has(self, name):
        return name in self.names

    def name(self, name):
        self.used.add(name)
        return _Node(lambda values: values[name])

    def number(self, value):
        return _Const(float(value))

    def constant(self, name):
        return _Const(_NUMERIC_CONSTANTS[name])

    def value(self, e):
        return e.value if isinstance(e, _Const) else None

    def log_size(self, e):
        if isinstance(e, _Const) and isinstance(e.value, float) and e.value:
            return abs(math.log10(abs(e.value)))
        return 0.0

    @staticmethod
    def _fold(node, *parts):
        if all(isinstance(p, _Const) for p in parts):
            try:
                value = node(None)
            except (ArithmeticError, ValueError):  # e.g. 1/0: left to the evaluation
                return node
            if isinstance(value, float):  # not (-8.0)**0.5, a complex number
                return _Const(value)
        return node

    def power(self, a, b):
        return self._fold(_Node(lambda v: a(v) ** b(v)), a, b)

    def neg(self, a):
        return self._fold(_Node(lambda v: -a(v)), a)

    def call(self, name, args):
        fn = self.functions[name]
        return _Node(lambda v: fn(*(a(v) for a in args)))

    def chain(self, additive, first, rest):
        rest = tuple(rest)

        def run(v):
            acc = first(v)
            for inverse, e in rest:
                x = e(v)
                if additive:
                    acc = acc - x if inverse else acc + x
                else:
                    acc = acc / x if inverse else acc * x
            return acc

        return self._fold(_Node(run), first, *(e for _, e in rest))


# ---------------------------------------------------------------------- the checked walk
class _Builder:
    """The walk of an ast that checks every node against the whitelist and builds the
    result with ``alg``. ``text`` (None: not shown) ends every message; ``unknown`` is the
    message for a name not allowed, ``{name}`` standing for the name (quoted)."""

    def __init__(self, alg, where: str, text: str | None, unknown: str):
        self.alg = alg
        self.where = where
        self.text = text
        self.unknown = unknown

    def fail(self, what: str) -> LawError:
        shown = "" if self.text is None else f" in {_show(self.text)}"
        return LawError(f"{self.where}: {what}{shown}")

    def build(self, node: ast.AST, depth: int):
        alg = self.alg
        if depth > MAX_DEPTH:
            raise LawError(f"{self.where}: expression nested more than {MAX_DEPTH} levels deep "
                           "(see docs/laws.md)")
        if isinstance(node, ast.Constant):
            if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
                raise self.fail(f"only numbers are allowed as constants, not {_show(node.value)}")
            if isinstance(node.value, float) and not math.isfinite(node.value):
                raise self.fail("non-finite number")
            problem = _literal_problem(node.value)
            if problem:
                raise LawError(f"{self.where}: {problem} (see docs/laws.md)")
            return alg.number(node.value)
        if isinstance(node, ast.Name):
            name = node.id
            if alg.has(name):
                return alg.name(name)
            if name in CONSTANTS:
                return alg.constant(name)
            if name in FUNCTIONS:
                raise self.fail(f"function {name!r} used without a call")
            if name.startswith("__"):
                raise self.fail(f"forbidden name {name!r}")
            raise self.fail(self.unknown.replace("{name}", repr(name)).replace("{bare}", name))
        if isinstance(node, ast.BinOp):
            if not isinstance(node.op, _BINOPS):
                raise self.fail(f"operator {type(node.op).__name__} is not allowed")
            if isinstance(node.op, ast.Pow):
                left, right = self.build(node.left, depth + 1), self.build(node.right, depth + 1)
                value = alg.value(right)
                if value is not None and abs(value) > MAX_POWER:
                    raise self.fail(f"exponent {value} is too large (at most {MAX_POWER})")
                if value is not None:
                    # the numbers of left**value, estimated before they are computed
                    size = alg.log_size(left) * float(abs(value))
                    if size > MAX_FRACTION_DIGITS:
                        raise LawError(f"{self.where}: a power gives a number of about "
                                       f"{size:.0f} digits (at most {MAX_FRACTION_DIGITS}; "
                                       "see docs/laws.md)")
                return alg.power(left, right)
            return self.chain(node, depth)
        if isinstance(node, ast.UnaryOp):
            if isinstance(node.op, ast.USub):
                return alg.neg(self.build(node.operand, depth + 1))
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
            return alg.call(name, [self.build(a, depth + 1) for a in node.args])
        if isinstance(node, ast.Attribute):
            raise self.fail("attribute access is not allowed")
        if isinstance(node, ast.Lambda):
            raise self.fail("lambda is not allowed")
        if isinstance(node, ast.Subscript):
            raise self.fail("subscripts are not allowed")
        raise self.fail(f"{type(node).__name__} is not allowed")

    def chain(self, node: ast.BinOp, depth: int):
        """A left-nested chain a + b - c + ... (or a * b / c ...), walked iteratively: the
        whole chain is one level of nesting, and sums are built in one step, not term by
        term."""
        additive = isinstance(node.op, (ast.Add, ast.Sub))
        family = (ast.Add, ast.Sub) if additive else (ast.Mult, ast.Div)
        rights = []
        while isinstance(node, ast.BinOp) and isinstance(node.op, family):
            rights.append((node.op, node.right))
            node = node.left
        first = self.build(node, depth + 1)
        rest = [(isinstance(op, (ast.Sub, ast.Div)), self.build(right, depth + 1))
                for op, right in reversed(rights)]
        return self.alg.chain(additive, first, rest)
