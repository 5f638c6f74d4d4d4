"""The check of every emitted module before it is written (DESIGN.md, "Trust").

A generated module is parsed with :mod:`ast` and compared with what the emitters
(derive.pipeline, derive.codegen.claims, derive.codegen.printers) can produce: a docstring, one
``import`` of its backend, module constants that are literals, and functions whose
statements are assignments, returns and the cache test of the CasADi modules. Attributes
are taken only from the backend module, with the names of the printers' function tables
and of the templates; calls go only to those and to the module's own functions; every
name is a validated name of the law (derive.law.names) or one the emitters write. Anything
else is a bug in the emitter (or a law-file name that escaped the validator): the module
is refused and nothing is written.
"""

from __future__ import annotations

import ast
import re
from collections.abc import Iterable

from derive.codegen.printers import CasadiPrinter, NumpyPrinter


class EmitterError(RuntimeError):
    """An emitted module is not of the form the emitters may produce."""


def _table_names(printer_class, prefix: str) -> set[str]:
    p = printer_class({"fully_qualified_modules": True})
    values = list(p.known_functions.values()) + list(p.known_constants.values())
    return {v[len(prefix):] for v in values if isinstance(v, str) and v.startswith(prefix)}


#: attributes of ``numpy`` a module may use: the numpy printer's function and constant
#: tables, what its methods print (Min/Max, Piecewise, relations, Mod), and the templates
NUMPY_ATTRIBUTES = frozenset(_table_names(NumpyPrinter, "numpy.") | {
    "sqrt", "abs", "minimum", "maximum", "amax", "amin", "select", "where", "mod", "sinc",
    "logical_and", "logical_or", "logical_not", "equal", "not_equal", "less", "less_equal",
    "greater", "greater_equal", "heaviside", "real", "imag", "conjugate", "angle",
    "asarray", "broadcast_shapes", "broadcast_to", "stack", "shape", "zeros", "pi", "e",
    "nan", "inf",
})
#: attributes of ``casadi``: the CasADi printer's tables and methods, and the templates
CASADI_ATTRIBUTES = frozenset(_table_names(CasadiPrinter, "casadi.") | {
    "sqrt", "if_else", "eq", "ne", "lt", "le", "gt", "ge", "logic_and", "logic_or",
    "logic_not", "fmod", "pi", "inf", "nan", "SX", "Function", "vertcat", "horzcat",
})
_BACKEND_ATTRIBUTES = {"numpy": NUMPY_ATTRIBUTES, "casadi": CASADI_ATTRIBUTES}
#: attributes of a local array (``_p.shape[:-1]``, ``arr.reshape(...)``)
_LOCAL_ATTRIBUTES = frozenset({"shape", "reshape"})

#: the names the emitters write themselves (arguments, helpers and their arguments,
#: module constants, the cache)
EMITTER_NAMES = frozenset({
    "_t", "_y", "_p", "_q", "_CACHE", "_shape", "_out", "float",
    "t", "y", "p", "parts", "shape", "tail", "arr", "v",
    "INPUTS_SHA256", "LAW", "FORM", "TIME", "STATE", "PARAMETERS", "CONFIGURATION",
    "PERIOD", "REGION", "ACTUATORS", "AUTONOMOUS", "DISSIPATIVE", "DISSIPATION", "CLAIMS",
    "CLAIM_STATUS",
})
_CSE = re.compile(r"_c[0-9]+\Z")
_KEYWORDS = frozenset({"dtype", "axis", "default"})
_BINOPS = (ast.Add, ast.Sub, ast.Mult, ast.Div, ast.Pow)
_UNARY = (ast.USub, ast.UAdd)


def check_module(text: str, backend: str, names: Iterable[str], *, where: str) -> None:
    """Refuse ``text`` (a module for ``backend``, "numpy" or "casadi", in which ``names``
    are the law's validated names) unless it is of the form the emitters produce. Raises
    :class:`EmitterError` naming ``where`` (the module's path) and the node."""
    _Checker(backend, names, where).module(text)
    unbound = unbound_names(text)
    if unbound:
        fn, free = unbound[0]
        raise EmitterError(f"bug in the code emitter: {where}: function {fn} reads "
                           f"{', '.join(free)} without binding them; please report")


class _Checker:
    def __init__(self, backend: str, names: Iterable[str], where: str):
        self.backend = backend
        self.attributes = _BACKEND_ATTRIBUTES[backend]
        self.names = set(names) | EMITTER_NAMES
        self.where = where
        self.functions: set[str] = set()

    def fail(self, node, what: str) -> EmitterError:
        line = getattr(node, "lineno", "?")
        return EmitterError(f"bug in the code emitter: {self.where} line {line}: {what}; "
                            "please report")

    # ------------------------------------------------------------------ statements
    def module(self, text: str) -> None:
        try:
            tree = ast.parse(text)
        except SyntaxError as exc:
            raise EmitterError(f"bug in the code emitter: {self.where} line {exc.lineno}: "
                               f"not valid Python ({exc.msg}); please report") from None
        body = self.docstring(tree.body)
        self.functions = {s.name for s in body if isinstance(s, ast.FunctionDef)}
        imported = False
        for stmt in body:
            if isinstance(stmt, ast.Import):
                if imported or [a.name for a in stmt.names] != [self.backend] or \
                        stmt.names[0].asname is not None:
                    raise self.fail(stmt, f"only one 'import {self.backend}' is emitted")
                imported = True
            elif isinstance(stmt, ast.Assign):
                self.assign(stmt, module=True)
            elif isinstance(stmt, ast.FunctionDef):
                self.function(stmt)
            else:
                raise self.fail(stmt, f"statement {type(stmt).__name__} at module level")

    def docstring(self, body: list) -> list:
        if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) \
                and isinstance(body[0].value.value, str):
            body = body[1:]
        for stmt in body:
            if isinstance(stmt, ast.Expr):
                raise self.fail(stmt, "an expression statement other than a docstring")
        return body

    def function(self, fn: ast.FunctionDef) -> None:
        if fn.decorator_list or fn.returns is not None or getattr(fn, "type_params", None):
            raise self.fail(fn, f"function {fn.name} has decorators or annotations")
        a = fn.args
        if a.posonlyargs or a.vararg or a.kwarg or a.defaults:
            raise self.fail(fn, f"function {fn.name} has arguments of a kind not emitted")
        for arg in a.args + a.kwonlyargs:
            if arg.annotation is not None or arg.arg not in self.names:
                raise self.fail(arg, f"argument {arg.arg!r} of {fn.name}")
        for d in a.kw_defaults:
            if d is None or not self.number(d):
                raise self.fail(fn, f"a default of {fn.name} is not a number")
        for stmt in self.docstring(fn.body):
            self.statement(stmt)

    def statement(self, stmt) -> None:
        if isinstance(stmt, ast.Assign):
            self.assign(stmt, module=False)
        elif isinstance(stmt, ast.Return):
            if stmt.value is not None:
                self.expr(stmt.value)
        elif isinstance(stmt, ast.If):
            # if "name" not in _CACHE: _CACHE["name"] = _build_name()
            t = stmt.test
            if not (isinstance(t, ast.Compare) and len(t.ops) == 1
                    and isinstance(t.ops[0], ast.NotIn) and self.string(t.left)
                    and isinstance(t.comparators[0], ast.Name)
                    and t.comparators[0].id == "_CACHE") or stmt.orelse:
                raise self.fail(stmt, "an if statement other than the cache test")
            for s in stmt.body:
                self.statement(s)
        else:
            raise self.fail(stmt, f"statement {type(stmt).__name__} in a function")

    def assign(self, stmt: ast.Assign, *, module: bool) -> None:
        if len(stmt.targets) != 1:
            raise self.fail(stmt, "a chained assignment")
        target = stmt.targets[0]
        if isinstance(target, ast.Name):
            self.name(target)
        elif isinstance(target, ast.Subscript) and not module and \
                isinstance(target.value, ast.Name) and target.value.id == "_CACHE" and \
                self.string(target.slice):
            pass
        else:
            raise self.fail(stmt, f"assignment to {type(target).__name__}")
        if module:
            if not self.literal(stmt.value):
                raise self.fail(stmt, f"module constant {getattr(target, 'id', '?')} is not "
                                "a literal")
        else:
            self.expr(stmt.value)

    # ------------------------------------------------------------------ expressions
    @staticmethod
    def string(node) -> bool:
        return isinstance(node, ast.Constant) and isinstance(node.value, str)

    @staticmethod
    def number(node) -> bool:
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, _UNARY):
            node = node.operand
        return isinstance(node, ast.Constant) and type(node.value) in (int, float)

    def literal(self, node) -> bool:
        """Strings, numbers, booleans, None and tuples, lists and dicts of them."""
        if isinstance(node, ast.Constant):
            return type(node.value) in (str, int, float, bool, type(None))
        if isinstance(node, ast.UnaryOp):
            return self.number(node)
        if isinstance(node, (ast.Tuple, ast.List)):
            return all(self.literal(e) for e in node.elts)
        if isinstance(node, ast.Dict):
            return all(k is not None and self.literal(k) for k in node.keys) and \
                all(self.literal(v) for v in node.values)
        return False

    def name(self, node: ast.Name) -> None:
        if node.id not in self.names and node.id not in self.functions \
                and not _CSE.match(node.id):
            raise self.fail(node, f"name {node.id!r} is neither the law's nor the emitters'")

    def attribute(self, node: ast.Attribute) -> None:
        v = node.value
        if isinstance(v, ast.Name) and v.id == self.backend:
            if node.attr not in self.attributes:
                raise self.fail(node, f"attribute {self.backend}.{node.attr} is not printed")
            return
        if self.backend == "casadi" and node.attr == "sym" and isinstance(v, ast.Attribute) \
                and isinstance(v.value, ast.Name) and v.value.id == "casadi" and v.attr == "SX":
            return
        if isinstance(v, ast.Name) and node.attr in _LOCAL_ATTRIBUTES:
            self.name(v)
            return
        raise self.fail(node, f"attribute {node.attr!r}")

    def expr(self, node) -> None:
        if isinstance(node, ast.Constant):
            if type(node.value) not in (str, int, float, complex, bool, type(None)) and \
                    node.value is not Ellipsis:
                raise self.fail(node, f"constant of type {type(node.value).__name__}")
        elif isinstance(node, ast.Name):
            self.name(node)
        elif isinstance(node, ast.Attribute):
            self.attribute(node)
        elif isinstance(node, ast.BinOp):
            if not isinstance(node.op, _BINOPS):
                raise self.fail(node, f"operator {type(node.op).__name__}")
            self.expr(node.left)
            self.expr(node.right)
        elif isinstance(node, ast.UnaryOp):
            if not isinstance(node.op, _UNARY):
                raise self.fail(node, f"operator {type(node.op).__name__}")
            self.expr(node.operand)
        elif isinstance(node, ast.Call):
            f = node.func
            own = isinstance(f, ast.Name) and f.id in self.functions
            if isinstance(f, ast.Attribute):
                self.attribute(f)
            elif isinstance(f, ast.Call) and isinstance(f.func, ast.Name) \
                    and f.func.id in self.functions and not f.args and not f.keywords:
                pass   # a shared body: the CasADi function of an earlier one, called
            elif not (own or isinstance(f, ast.Name) and f.id in {"_shape", "_out"}):
                raise self.fail(node, "a call of something other than the backend, the "
                                "helpers and the module's functions")
            for a in node.args:
                if isinstance(a, ast.Starred):
                    raise self.fail(a, "a starred argument")
                self.expr(a)
            for k in node.keywords:
                # a claim's symbols, passed on by a function sharing an earlier one's body
                if k.arg not in _KEYWORDS and not (own and k.arg in self.names):
                    raise self.fail(node, f"keyword argument {k.arg!r}")
                self.expr(k.value)
        elif isinstance(node, (ast.Tuple, ast.List)):
            for e in node.elts:
                self.expr(e)
        elif isinstance(node, ast.Dict):
            for k, v in zip(node.keys, node.values, strict=True):
                if k is None:
                    raise self.fail(node, "a ** in a dict")
                self.expr(k)
                self.expr(v)
        elif isinstance(node, ast.Subscript):
            self.expr(node.value)
            self.expr(node.slice)
        elif isinstance(node, ast.Slice):
            for part in (node.lower, node.upper, node.step):
                if part is not None:
                    self.expr(part)
        elif isinstance(node, ast.ListComp):
            # _out: [numpy.broadcast_to(...) for v in parts]
            if len(node.generators) != 1 or node.generators[0].ifs or \
                    node.generators[0].is_async or \
                    not isinstance(node.generators[0].target, ast.Name):
                raise self.fail(node, "a comprehension other than the helpers'")
            self.name(node.generators[0].target)
            self.expr(node.generators[0].iter)
            self.expr(node.elt)
        else:
            raise self.fail(node, f"expression {type(node).__name__}")


def unbound_names(text: str) -> list[tuple[str, list[str]]]:
    """(function, names) for each function of ``text`` that reads names it neither takes,
    assigns nor finds at module level: a function that would raise NameError when called
    (:func:`check_module` refuses such a module)."""
    tree = ast.parse(text)
    top = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)} | {
        t.id for n in tree.body if isinstance(n, ast.Assign) for t in n.targets
        if isinstance(t, ast.Name)} | {"numpy", "casadi", "float"}
    out = []
    for fn in (n for n in tree.body if isinstance(n, ast.FunctionDef)):
        bound = {a.arg for a in fn.args.args + fn.args.kwonlyargs} | top | {
            n.id for n in ast.walk(fn) if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store)}
        free = sorted({n.id for n in ast.walk(fn) if isinstance(n, ast.Name)
                       and isinstance(n.ctx, ast.Load)} - bound)
        if free:
            out.append((fn.name, free))
    return out


def check_registry(text: str, *, where: str) -> None:
    """``registry.py``: a docstring and ``LAWS = <literal>``, nothing else."""
    c = _Checker("numpy", (), where)
    try:
        tree = ast.parse(text)
    except SyntaxError as exc:
        raise EmitterError(f"bug in the code emitter: {where}: not valid Python ({exc.msg}); "
                           "please report") from None
    body = c.docstring(tree.body)
    if len(body) != 1 or not isinstance(body[0], ast.Assign) or \
            not isinstance(body[0].targets[0], ast.Name) or body[0].targets[0].id != "LAWS" \
            or not c.literal(body[0].value):
        raise c.fail(body[0] if body else tree, "the registry is not LAWS = <literal>")


__all__ = ["CASADI_ATTRIBUTES", "EMITTER_NAMES", "EmitterError", "NUMPY_ATTRIBUTES",
           "check_module", "check_registry", "unbound_names"]
