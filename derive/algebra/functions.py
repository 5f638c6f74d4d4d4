"""The one table of the functions derive knows (docs/laws.md, "Expressions"; docs/architecture.md).

Every stage that meets a function asks this table: the law grammar (which names a law may
call, their arity, their value on floats), the dimension check (which arguments must be
dimensionless), the zero test (which functions are *opaque* to the exact test: no
trigonometric normal form, no algebraic reduction), its witnesses (the interval version of
each function, in mpmath's ``iv`` context) and the code printers (the numpy and CasADi name
of each function). A function not in the table is refused by the grammar and by the
printers alike, so no stage can know a function another one does not.

Two kinds of rows:

* ``LAW``: what a law file may call (``sin cos tan exp log sqrt sinh cosh tanh atan2 Abs``);
* ``DERIVED``: what derivation alone produces from them (``sign``, the derivative of
  ``Abs``; ``atan``, sympy's rewriting of ``atan2``; ``Min``/``Max``), printed but not
  callable from a law.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import sympy as sp


@dataclass(frozen=True)
class Function:
    """One function. ``sympy``: the function it builds (for ``sqrt`` a power, so its
    sympy class is ``Pow`` and ``sympy_class`` is None); ``argument``: what the dimension
    check asks of its argument: ``"dimensionless"``, ``"same"`` (the value has the
    argument's dimension), ``"half"`` (the square root halves it) or ``"ratio"`` (atan2: two
    arguments of one dimension, a dimensionless value); ``opaque``: the exact zero test
    treats an application as an independent symbol; ``interval``: its value on mpmath
    intervals (None: a witness cannot be found through it)."""
    name: str
    sympy: Callable
    math: Callable | None
    numpy: str
    casadi: str
    arity: int = 1
    argument: str = "dimensionless"
    opaque: bool = False
    interval: Callable | None = None

    @property
    def sympy_class(self):
        return self.sympy if isinstance(self.sympy, type) else None


def _iv_tan(iv, a):
    return iv.sin(a) / iv.cos(a)


def _iv_sinh(iv, a):
    return (iv.exp(a) - iv.exp(-a)) / 2


def _iv_cosh(iv, a):
    return (iv.exp(a) + iv.exp(-a)) / 2


def _iv_tanh(iv, a):
    return 1 - 2 / (iv.exp(2 * a) + 1)


def _iv_log(iv, a):
    if not a.a > 0:
        raise ValueError("a logarithm of a number that may not be positive")
    return iv.log(a)


LAW = (
    Function("sin", sp.sin, math.sin, "sin", "sin", interval=lambda iv, a: iv.sin(a)),
    Function("cos", sp.cos, math.cos, "cos", "cos", interval=lambda iv, a: iv.cos(a)),
    Function("tan", sp.tan, math.tan, "tan", "tan", interval=_iv_tan),
    Function("exp", sp.exp, math.exp, "exp", "exp", opaque=True,
             interval=lambda iv, a: iv.exp(a)),
    Function("log", sp.log, math.log, "log", "log", opaque=True, interval=_iv_log),
    Function("sqrt", sp.sqrt, math.sqrt, "sqrt", "sqrt", argument="half"),
    Function("sinh", sp.sinh, math.sinh, "sinh", "sinh", opaque=True, interval=_iv_sinh),
    Function("cosh", sp.cosh, math.cosh, "cosh", "cosh", opaque=True, interval=_iv_cosh),
    Function("tanh", sp.tanh, math.tanh, "tanh", "tanh", opaque=True, interval=_iv_tanh),
    Function("atan2", sp.atan2, math.atan2, "arctan2", "atan2", arity=2, argument="ratio",
             opaque=True),
    Function("Abs", sp.Abs, abs, "abs", "fabs", argument="same", opaque=True,
             interval=lambda iv, a: abs(a)),
)
DERIVED = (
    Function("sign", sp.sign, None, "sign", "sign", argument="same", opaque=True),
    Function("atan", sp.atan, math.atan, "arctan", "atan", opaque=True),
    Function("Min", sp.Min, min, "minimum", "fmin", arity=2, argument="same"),
    Function("Max", sp.Max, max, "maximum", "fmax", arity=2, argument="same"),
)
TABLE = {f.name: f for f in LAW + DERIVED}

#: what a law may call: name -> the sympy function it builds
LAW_FUNCTIONS = {f.name: f.sympy for f in LAW}
#: sympy classes the exact zero test does not reduce (an application is an opaque symbol)
OPAQUE = tuple(f.sympy_class for f in LAW + DERIVED if f.opaque)
#: sympy class name -> the function of the row (what the printers print)
BY_CLASS = {f.sympy_class.__name__: f for f in LAW + DERIVED if f.sympy_class is not None}


def interval(e: sp.Expr):
    """The row whose interval version evaluates ``e`` (a sympy application), or None."""
    f = BY_CLASS.get(type(e).__name__)
    return f if f is not None and f.interval is not None else None


__all__ = ["BY_CLASS", "DERIVED", "Function", "LAW", "LAW_FUNCTIONS", "OPAQUE", "TABLE",
           "interval"]
