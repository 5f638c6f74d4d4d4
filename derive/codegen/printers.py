"""Code printers, one per backend of the generated modules.

Each backend is a :class:`sympy.printing.codeprinter.CodePrinter` subclass that names the
backend's own functions (the way SymForce and PyDy print one expression tree for several
targets), not a text substitution on another backend's output:

* :class:`NumpyPrinter` prints for numpy arrays (functions broadcast over leading axes);
* :class:`CasadiPrinter` prints for CasADi ``SX`` symbols (``casadi.fabs``,
  ``casadi.atan2``, ``casadi.if_else``, ...).

Both print exactly the functions of the one table, derive.algebra.functions: those the law
grammar allows (``sin cos tan exp log sqrt sinh cosh tanh atan2 Abs``) and the few that
derived expressions can hold (``sign``, ``atan``, ``Min``/``Max``), with ``pi``, powers,
rationals and ``Piecewise``; any other function is refused. :func:`body` turns a list of
expressions into the lines of a function: common subexpressions first (``_c0 = ...``), then
the printed outputs.
"""

from __future__ import annotations

import functools
import itertools
import math

import sympy as sp
from sympy.printing.numpy import NumPyPrinter
from sympy.printing.precedence import precedence
from sympy.printing.pycode import PythonCodePrinter

from derive.algebra.functions import BY_CLASS

_SETTINGS = {"fully_qualified_modules": True, "inline": True}


class UnknownFunction(ValueError):
    """An expression holds a function that is not in the one table (a bug: the law grammar
    cannot produce one, derivation does not)."""


class _TableOnly:
    """Refuse, before printing, any function outside derive.algebra.functions (Piecewise,
    a construct rather than a function, is printed by each backend's own method)."""

    def doprint(self, expr, *args, **kwargs):
        for f in sp.sympify(expr).atoms(sp.Function):
            name = type(f).__name__
            if name not in BY_CLASS and not isinstance(f, sp.Piecewise):
                raise UnknownFunction(f"function {name} is not in the table of functions "
                                      f"(derive.algebra.functions); the {self.backend} printer "
                                      "prints only those")
        return super().doprint(expr, *args, **kwargs)


class NumpyPrinter(_TableOnly, NumPyPrinter):
    """numpy: ``numpy.sin``, ``numpy.arctan2``, ``numpy.abs``, ... (sympy's NumPyPrinter,
    always with fully qualified names so a module needs only ``import numpy``)."""

    backend = "numpy"
    #: the functions it prints by name: the one table (derive.algebra.functions); any other
    #: function is refused (strict printing), as the CasADi printer refuses it
    _kf = {name: "numpy." + f.numpy for name, f in BY_CLASS.items()}

    def __init__(self, settings=None):
        super().__init__({**_SETTINGS, **(settings or {})})
        self.known_functions = dict(NumpyPrinter._kf)    # not the math fallbacks sympy adds

    def _print_Abs(self, expr):
        return f"numpy.abs({self._print(expr.args[0])})"

    def _fold(self, name, args):
        out = self._print(args[0])
        for a in args[1:]:
            out = f"{name}({out}, {self._print(a)})"
        return out

    def _print_Min(self, expr):          # no functools.reduce: the module imports numpy only
        return self._fold("numpy.minimum", expr.args)

    def _print_Max(self, expr):
        return self._fold("numpy.maximum", expr.args)


# sympy class name -> CasADi function: the one table, derive.algebra.functions
_CASADI_FUNCTIONS = {name: f.casadi for name, f in BY_CLASS.items()}
_CASADI_CONSTANTS = {"Pi": "casadi.pi", "Infinity": "casadi.inf", "NaN": "casadi.nan",
                     "Exp1": repr(math.e), "E": repr(math.e)}


class CasadiPrinter(_TableOnly, PythonCodePrinter):
    """CasADi ``SX``: every function and constant printed as CasADi's own (``casadi.sin``,
    ``casadi.fabs``, ``casadi.pi``); ``Piecewise`` as nested ``casadi.if_else``. Anything
    without a CasADi counterpart is refused (sympy's ``strict`` printing)."""

    backend = "casadi"
    language = "Python (CasADi)"
    _kf = {k: "casadi." + v for k, v in _CASADI_FUNCTIONS.items()}
    _kc = dict(_CASADI_CONSTANTS)

    def __init__(self, settings=None):
        super().__init__({**_SETTINGS, **(settings or {})})

    def _print_casadi_function(self, expr):
        name = self.known_functions[expr.__class__.__name__]
        args = ", ".join(self._print(a) for a in expr.args)
        if name in ("casadi.fmin", "casadi.fmax") and len(expr.args) > 2:
            # fmin/fmax take two arguments: fold
            out = self._print(expr.args[0])
            for a in expr.args[1:]:
                out = f"{name}({out}, {self._print(a)})"
            return out
        return f"{name}({args})"

    def _print_casadi_constant(self, expr):
        return self.known_constants[expr.__class__.__name__]

    def _print_Pow(self, expr, rational=False):
        return self._hprint_Pow(expr, rational=rational, sqrt="casadi.sqrt")

    def _print_Piecewise(self, expr):
        if expr.args[-1].cond != sp.true:
            raise ValueError("a Piecewise printed for CasADi needs a default (an otherwise "
                             "branch, condition True)")
        out = self._print(expr.args[-1].expr)
        for e, c in reversed(expr.args[:-1]):
            out = f"casadi.if_else({self._print(c)}, {self._print(e)}, {out})"
        return out

    def _print_Relational(self, expr):
        ops = {"==": "casadi.eq", "!=": "casadi.ne", "<": "casadi.lt", "<=": "casadi.le",
               ">": "casadi.gt", ">=": "casadi.ge"}
        return f"{ops[expr.rel_op]}({self._print(expr.lhs)}, {self._print(expr.rhs)})"

    def _print_And(self, expr):
        return functools.reduce(lambda a, b: f"casadi.logic_and({a}, {b})",
                                (self._print(a) for a in expr.args))

    def _print_Or(self, expr):
        return functools.reduce(lambda a, b: f"casadi.logic_or({a}, {b})",
                                (self._print(a) for a in expr.args))

    def _print_Not(self, expr):
        return f"casadi.logic_not({self._print(expr.args[0])})"

    def _print_Mod(self, expr):
        PREC = precedence(expr)
        return f"casadi.fmod({self.parenthesize(expr.args[0], PREC)}, {self._print(expr.args[1])})"


for _name in CasadiPrinter._kf:
    setattr(CasadiPrinter, f"_print_{_name}", CasadiPrinter._print_casadi_function)
for _name in CasadiPrinter._kc:
    setattr(CasadiPrinter, f"_print_{_name}", CasadiPrinter._print_casadi_constant)

PRINTERS = {"numpy": NumpyPrinter, "casadi": CasadiPrinter}


def printer(backend: str):
    """A fresh printer for ``backend`` ("numpy" or "casadi")."""
    return PRINTERS[backend]()


#: the most terms of one sum or product in one printed line: Python's compiler recurses
#: once per operator of a chain, and a chain of about 3000 exceeds its limit
#: ("maximum recursion depth exceeded during compilation"; a 60-harmonic law's cancelled
#: right-hand side holds sums of thousands of terms)
CHUNK = 200


def _chunked(subs, reduced):
    """``subs, reduced`` of sp.cse with every sum or product of more than CHUNK terms split
    into CHUNK-term parts, each a further subexpression (``_c<n>``, numbered after cse's),
    assigned before its first use."""
    taken = {int(str(v)[2:]) for v, _ in subs}
    fresh = iter(sp.Symbol(f"_c{i}") for i in itertools.count(max(taken, default=-1) + 1))

    def split(e, out):
        if not e.args or not (e.is_Add or e.is_Mul or any(a.args for a in e.args)):
            return e
        args = [split(a, out) for a in e.args]
        if (e.is_Add or e.is_Mul) and len(args) > CHUNK:
            parts = []
            for i in range(0, len(args), CHUNK):
                v = next(fresh)
                out.append((v, e.func(*args[i:i + CHUNK], evaluate=False)))
                parts.append(v)
            return e.func(*parts, evaluate=False)
        if all(a is b for a, b in zip(args, e.args, strict=True)):
            return e
        return e.func(*args, evaluate=False) if (e.is_Add or e.is_Mul) else e.func(*args)

    if not any(_longest_chain(e) > CHUNK for e in [*(x for _, x in subs), *reduced]):
        return subs, reduced
    new_subs = []
    for v, e in subs:
        e = split(e, new_subs)
        new_subs.append((v, e))
    new_reduced = [split(e, new_subs) for e in reduced]
    return new_subs, new_reduced


def _longest_chain(e) -> int:
    return max((len(x.args) for x in sp.preorder_traversal(e) if x.is_Add or x.is_Mul),
               default=0)


@functools.lru_cache(maxsize=256)
def _cse(exprs: tuple):
    """Common subexpressions of one generated function (shared by both backends), no sum
    or product longer than CHUNK terms."""
    subs, reduced = sp.cse(list(exprs), symbols=sp.numbered_symbols("_c"), order="canonical")
    return _chunked(subs, reduced)


def body(exprs, pr, indent: str = "    ", *, cse: bool = True):
    """Lines that compute the common subexpressions (none without ``cse``), and the
    printed outputs."""
    exprs = tuple(sp.sympify(e) for e in exprs)
    if not cse:
        return [], [pr.doprint(e) for e in exprs]
    subs, reduced = _cse(exprs)
    lines = [f"{indent}{s} = {pr.doprint(e)}" for s, e in subs]
    return lines, [pr.doprint(e) for e in reduced]


__all__ = ["CasadiPrinter", "NumpyPrinter", "PRINTERS", "body", "printer"]
