"""The backends of the generated code: one list of function specifications, one object per
backend (docs/backends.md).

A :class:`Spec` says what one generated function computes: its outputs (sympy expressions),
its arguments (some of ``t y q p``, in that order), the shape of its value and the keyword
symbols it takes (a claim's extra constants). It says nothing of numpy or CasADi. A
:class:`Backend` says how every specification becomes code in one array library: its
printer (derive.codegen.printers), how an argument's component is read (``_p[..., 3]`` or
``_p[3]``), the function template, the module's import and helpers, and the key of its
files in a registry entry. The dynamics modules (derive.codegen.modules) and the claims
modules (derive.codegen.claims) are both a header, the form's constants and
:meth:`Backend.functions` of their specifications, so both backends bind the same names in
the same way.

Two specifications of one module with the same body (outputs, arguments, shape, keywords)
are emitted once: the second function calls the first (:meth:`Backend.functions`).
A new backend is one more subclass and one entry of :data:`BACKENDS`; docs/backends.md
gives the recipe.
"""

from __future__ import annotations

from dataclasses import dataclass

from derive.codegen import printers

#: the arguments a generated function may take, in their order
ARGUMENTS = ("t", "y", "q", "p")


@dataclass(frozen=True)
class Spec:
    """One generated function (see the module docstring). ``shape``: () for a scalar, (n,)
    for a vector, (n, m) for a matrix (row-major in ``outputs``). ``keywords``: ((name,
    default), ...). ``none``: the function returns None (the period of a law without one).
    ``direct``: printed without common subexpressions (a short function of the parameters)."""
    name: str
    doc: str
    outputs: tuple
    arguments: tuple = ("t", "y", "p")
    shape: tuple = ()
    keywords: tuple = ()
    none: bool = False
    direct: bool = False

    def body_key(self):
        """What two specifications with the same generated body share (sympy expressions
        compare structurally and cache their hash; printing them with srepr to compare
        took 14 s per backend on a 60-harmonic law)."""
        return (tuple(self.outputs), self.arguments, self.shape, self.keywords, self.none,
                self.direct)


def names(syms) -> list[str]:
    return [str(s) for s in syms]


class Backend:
    """How specifications become code in one library (see the module docstring)."""
    #: the backend's name: its import, its modules' suffix (``<form>_<name>.py``,
    #: ``<form>_claims_<name>.py``) and their keys in a registry entry
    name: str = ""

    def __init__(self):
        self.printer = printers.printer(self.name)

    # -- the pieces a subclass gives
    def access(self, arg: str, i: int) -> str:
        raise NotImplementedError

    def helpers(self) -> list[str]:
        return []

    def function(self, spec: Spec, system) -> list[str]:
        raise NotImplementedError

    def alias(self, spec: Spec, first: Spec, system) -> list[str]:
        raise NotImplementedError

    # -- shared
    def imports(self) -> list[str]:
        return [f"import {self.name}", ""]

    def unpack(self, spec: Spec, system) -> list[str]:
        """Bind the law's names from the arguments (law names never start with an
        underscore, so they cannot shadow the arguments): time, state, the whole
        configuration, parameters."""
        lines = [f"    {system.time} = _t"] if "t" in spec.arguments else []
        for arg, syms in (("y", system.state), ("q", system.configuration_state),
                          ("p", system.parameters)):
            if arg in spec.arguments:
                lines += [f"    {s} = {self.access(arg, i)}" for i, s in enumerate(syms)]
        return lines

    def body(self, spec: Spec) -> tuple[list[str], list[str]]:
        if spec.direct:
            return [], [self.printer.doprint(e) for e in spec.outputs]
        return printers.body(list(spec.outputs), self.printer)

    def functions(self, specs, system) -> list[str]:
        """The functions of ``specs``, a body shared by specifications that have the same
        one (the later ones call the first)."""
        lines, first = [], {}
        for spec in specs:
            key = spec.body_key()
            if key in first and not spec.none:
                lines += ["", ""] + self.alias(spec, first[key], system)
            else:
                first.setdefault(key, spec)
                lines += ["", ""] + self.function(spec, system)
        return lines

    def argument_list(self, spec: Spec) -> list[str]:
        return [f"_{a}" for a in ARGUMENTS if a in spec.arguments]


class NumpyBackend(Backend):
    """numpy: functions of arrays that broadcast over leading axes of every argument."""
    name = "numpy"

    def access(self, arg: str, i: int) -> str:
        return f"_{arg}[..., {i}]"

    def helpers(self) -> list[str]:
        return list(NUMPY_HELPERS)

    def _signature(self, spec: Spec) -> str:
        args = ", ".join(self.argument_list(spec))
        if spec.keywords:
            args += ", *, " + ", ".join(f"{k}={v!r}" for k, v in spec.keywords)
        return args

    def _shape(self, spec: Spec) -> str:
        if spec.arguments == ("p",):
            return "_p.shape[:-1]"
        shape = "_shape(_t, _y, _p)"
        if "q" in spec.arguments:
            shape = "numpy.broadcast_shapes(_shape(_t, _y, _p), _q.shape[:-1])"
        if spec.keywords:
            shape = (f"numpy.broadcast_shapes({shape}, "
                     + ", ".join(f"{k}.shape" for k, _ in spec.keywords) + ")")
        return shape

    def function(self, spec: Spec, system) -> list[str]:
        lines = [f"def {spec.name}({self._signature(spec)}):",
                 f'    """{spec.doc}; broadcasts over leading axes."""']
        if spec.none:
            return lines + ["    return None"]
        lines += [f"    {a} = numpy.asarray({a}, dtype=float)" for a in self.argument_list(spec)]
        lines += self.unpack(spec, system)
        lines += [f"    {k} = numpy.asarray({k}, dtype=float)" for k, _ in spec.keywords]
        body, outs = self.body(spec)
        lines += body
        if not outs:
            lines.append(f"    return numpy.zeros({self._shape(spec)} + (0,))")
        elif spec.shape == () and spec.direct:
            lines.append(f"    return numpy.broadcast_to(numpy.asarray({outs[0]}, dtype=float), "
                         f"{self._shape(spec)})")
        else:
            lines.append(f"    return _out([{', '.join(outs)}], {self._shape(spec)}, "
                         f"{spec.shape!r})")
        return lines

    def alias(self, spec: Spec, first: Spec, system) -> list[str]:
        args = ", ".join(self.argument_list(spec) + [f"{k}={k}" for k, _ in spec.keywords])
        return [f"def {spec.name}({self._signature(spec)}):",
                f'    """{spec.doc}; broadcasts over leading axes (the body of {first.name})."""',
                f"    return {first.name}({args})"]


class CasadiBackend(Backend):
    """CasADi: each function a cached ``casadi.Function`` of ``SX`` arguments."""
    name = "casadi"

    def access(self, arg: str, i: int) -> str:
        return f"_{arg}[{i}]"

    def helpers(self) -> list[str]:
        return ["", "_CACHE = {}"]

    def _symbols(self, spec: Spec, system) -> tuple[list[str], list[str], list[str]]:
        sizes = {"y": len(system.state), "q": len(system.configuration_state),
                 "p": len(system.parameters)}
        lines, ins, innames = [], [], []
        for a in ARGUMENTS:
            if a not in spec.arguments:
                continue
            lines.append(f'    _t = casadi.SX.sym("{system.time}")' if a == "t"
                         else f'    _{a} = casadi.SX.sym("{a}", {sizes[a]})')
            ins.append(f"_{a}")
            innames.append(f'"{a}"')
        for k, _ in spec.keywords:
            lines.append(f'    {k} = casadi.SX.sym("{k}")')
            ins.append(k)
            innames.append(f'"{k}"')
        return lines, ins, innames

    def _cached(self, spec: Spec, doc: str) -> list[str]:
        return ["", "", f"def {spec.name}():", f'    """casadi.Function {spec.name}: {doc}."""',
                f'    if "{spec.name}" not in _CACHE:',
                f'        _CACHE["{spec.name}"] = _build_{spec.name}()',
                f'    return _CACHE["{spec.name}"]']

    def _function(self, spec: Spec, system, out: str) -> list[str]:
        lines, ins, innames = self._symbols(spec, system)
        return lines, (f'    return casadi.Function("{spec.name}", [{", ".join(ins)}], [{out}], '
                       f'[{", ".join(innames)}], ["{spec.name}"])')

    def function(self, spec: Spec, system) -> list[str]:
        if spec.none:
            return [f"def {spec.name}():", f'    """{spec.doc}: None."""', "    return None"]
        body, outs = self.body(spec)
        if len(spec.shape) == 2:
            rows = [", ".join(outs[r * spec.shape[1]:(r + 1) * spec.shape[1]])
                    for r in range(spec.shape[0])]
            out = "casadi.vertcat(" + ", ".join(f"casadi.horzcat({r})" for r in rows) + ")"
        elif outs:
            out = f"casadi.vertcat({', '.join(outs)})"
        else:
            out = "casadi.SX(0, 1)"
        symbols, ret = self._function(spec, system, out)
        return ([f"def _build_{spec.name}():"] + symbols + self.unpack(spec, system) + body
                + [ret] + self._cached(spec, spec.doc))

    def alias(self, spec: Spec, first: Spec, system) -> list[str]:
        _, ins, _ = self._symbols(spec, system)
        symbols, ret = self._function(spec, system, f"{first.name}()({', '.join(ins)})")
        return ([f"def _build_{spec.name}():"] + symbols + [ret]
                + self._cached(spec, f"{spec.doc} (the body of {first.name})"))


#: the broadcasting helpers of every numpy module (dynamics and claims)
NUMPY_HELPERS = [
    "",
    "def _shape(t, y, p):",
    "    return numpy.broadcast_shapes(numpy.shape(t), numpy.shape(y)[:-1], numpy.shape(p)[:-1])",
    "",
    "",
    "def _out(parts, shape, tail):",
    "    arr = numpy.stack([numpy.broadcast_to(numpy.asarray(v, dtype=float), shape)",
    "                       for v in parts], axis=-1)",
    "    return arr.reshape(shape + tail)",
]

#: every backend, by name: what emit_code writes a module of, per form
BACKENDS = {b.name: b for b in (NumpyBackend, CasadiBackend)}


def backend(name: str) -> Backend:
    return BACKENDS[name]()


__all__ = ["ARGUMENTS", "BACKENDS", "Backend", "CasadiBackend", "NUMPY_HELPERS", "NumpyBackend",
           "Spec", "backend", "names"]
