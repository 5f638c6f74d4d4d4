"""Generated functions for the verified claims of a law (used by derive.pipeline).

Every proved claim of a form becomes numpy and CasADi functions in that form's claims
modules, ``<form>_claims_numpy.py`` and ``<form>_claims_casadi.py`` (next to the dynamics
modules ``<form>_numpy.py`` and ``<form>_casadi.py``, which stay small),
``claim_<id>(t, y, p)`` (``(t, y, q, p)`` when it needs the configuration), with the
claim's extra symbols as keyword arguments (numpy) or extra inputs (CasADi):

* first_integral, invariant_relation, invariant_measure, lyapunov: the expression (F, the
  relation, the density); lyapunov also ``claim_<id>_derivative``;
* involution: ``claim_<id>_map`` -> (time, state..., parameters...) of the image;
* average: the closed form; equation: the printed right-hand side(s);
* ``claim_<id>_region<k>`` margins of a region (> 0 inside) and ``claim_<id>_assume``
  margins of the assumptions.

``CLAIMS`` describes them (kind, paper label, specialisation ``when``, symbols, regions and
the function names) and ``CLAIM_STATUS`` gives the status of every claim of the form.
"""

from __future__ import annotations

import re

import sympy as sp

from derive.codegen import printers
from derive.law.names import doc_text

_KEYS = {"": "value", "_derivative": "derivative", "_map": "map", "_assume": "assume"}


def function_name(claim_id: str, taken: set) -> str:
    """A Python name for a claim id: eq2312-F+ -> claim_eq2312_F_plus."""
    s = claim_id.replace("+", " plus ")
    if s.endswith("-"):
        s = s[:-1] + " minus"
    s = re.sub(r"[^0-9A-Za-z]+", "_", s).strip("_")
    name = f"claim_{s}"
    base, i = name, 2
    while name in taken:
        name = f"{base}_{i}"
        i += 1
    taken.add(name)
    return name


def specs(system, results) -> list[dict]:
    """One dict per generated function: name, doc, exprs, takes_q, tail, symbols."""
    out = []
    taken: set = set()
    for r in results:
        if r.claim.form != system.form or r.status != "proved" or not r.functions:
            continue
        base = function_name(r.id, taken)
        symbols = dict(r.meta.get("symbols", {}))
        for suffix, exprs, doc, takes_q in r.functions:
            exprs = [in_state(system, sp.sympify(e)) for e in exprs]
            tail = () if len(exprs) == 1 and suffix in ("", "_derivative") and \
                r.kind != "equation" else (len(exprs),)
            out.append({"claim": r, "name": base + suffix, "suffix": suffix,
                        "doc": f"claim {r.id} ({r.claim.paper or r.kind}): {doc}",
                        "exprs": exprs, "takes_q": takes_q, "tail": tail,
                        "symbols": symbols})
    return out


def in_state(system, expr):
    """``expr`` with the platform's velocities written in the form's state: v1 and omega
    by ``system.velocities`` (eq004 (1.8)) and v2 = 0 (the constraint), so that a claim
    stated over the velocities (an equation ``over = "velocities"``, such as eq02 (1.6))
    becomes a function of (t, y, p) like every other generated function."""
    sub = {s: system.velocities[s.name] for s in expr.free_symbols
           if s.name in system.velocities and s not in system.state}
    sub.update({s: 0 for s in expr.free_symbols if s.name == "v2"})
    return expr.xreplace(sub) if sub else expr


def _unpack(system, spec, casadi: bool) -> list[str]:
    lines = [f"    {system.time} = _t"]
    for i, s in enumerate(system.state):
        lines.append(f"    {s} = _y[{i}]" if casadi else f"    {s} = _y[..., {i}]")
    if spec["takes_q"]:
        for i, s in enumerate(system.configuration_state):
            lines.append(f"    {s} = _q[{i}]" if casadi else f"    {s} = _q[..., {i}]")
    for i, s in enumerate(system.parameters):
        lines.append(f"    {s} = _p[{i}]" if casadi else f"    {s} = _p[..., {i}]")
    return lines


def module(backend: str, system, results, *, header: str, constants: list[str],
           helpers: list[str]) -> str:
    """The text of one claims module: ``header``, the import, ``constants`` (LAW, FORM,
    STATE, ...), for numpy the broadcasting ``helpers``, the claim functions and the
    CLAIMS and CLAIM_STATUS tables."""
    pr = printers.printer(backend)
    lines = [header, f"import {backend}", ""] + list(constants)
    if backend == "numpy":
        lines += helpers
        lines += numpy_lines(system, results, pr, printers.body)
    else:
        lines += ["", "_CACHE = {}"]
        lines += casadi_lines(system, results, pr, printers.body)
    return "\n".join(lines).rstrip() + "\n"


def numpy_lines(system, results, printer, body) -> list[str]:
    """The numpy functions of the claims and the CLAIMS tables."""
    lines = []
    sp_list = specs(system, results)
    for spec in sp_list:
        args = "_t, _y, _q, _p" if spec["takes_q"] else "_t, _y, _p"
        if spec["symbols"]:
            args += ", *, " + ", ".join(f"{k}={v!r}" for k, v in spec["symbols"].items())
        lines += ["", "", f"def {spec['name']}({args}):",
                  f'    """{_doc(spec["doc"])}; broadcasts over leading axes."""',
                  "    _t = numpy.asarray(_t, dtype=float)",
                  "    _y = numpy.asarray(_y, dtype=float)",
                  "    _p = numpy.asarray(_p, dtype=float)"]
        if spec["takes_q"]:
            lines.append("    _q = numpy.asarray(_q, dtype=float)")
        lines += _unpack(system, spec, casadi=False)
        for k in spec["symbols"]:
            lines.append(f"    {k} = numpy.asarray({k}, dtype=float)")
        b, outs = body(spec["exprs"], printer)
        lines += b
        shape = "_shape(_t, _y, _p)"
        if spec["takes_q"]:
            shape = "numpy.broadcast_shapes(_shape(_t, _y, _p), _q.shape[:-1])"
        if spec["symbols"]:
            shape = (f"numpy.broadcast_shapes({shape}, "
                     + ", ".join(f"{k}.shape" for k in spec["symbols"]) + ")")
        lines.append(f"    return _out([{', '.join(outs)}], {shape}, {spec['tail']!r})")
    lines += [""] + tables(system, results, sp_list)
    return lines


def casadi_lines(system, results, printer, body) -> list[str]:
    """The CasADi functions of the claims (cached builders) and the CLAIMS tables."""
    n, npar = len(system.state), len(system.parameters)
    lines = []
    sp_list = specs(system, results)
    for spec in sp_list:
        name = spec["name"]
        lines += ["", "", f"def _build_{name}():",
                  f'    _t = casadi.SX.sym("{system.time}")', f'    _y = casadi.SX.sym("y", {n})',
                  f'    _p = casadi.SX.sym("p", {npar})']
        ins, innames = ["_t", "_y"], ['"t"', '"y"']
        if spec["takes_q"]:
            lines.append(f'    _q = casadi.SX.sym("q", {len(system.configuration_state)})')
            ins.append("_q")
            innames.append('"q"')
        ins.append("_p")
        innames.append('"p"')
        for k in spec["symbols"]:
            lines.append(f'    {k} = casadi.SX.sym("{k}")')
            ins.append(k)
            innames.append(f'"{k}"')
        lines += _unpack(system, spec, casadi=True)
        b, outs = body(spec["exprs"], printer)
        lines += b
        lines.append(f'    return casadi.Function("{name}", [{", ".join(ins)}], '
                     f'[casadi.vertcat({", ".join(outs)})], [{", ".join(innames)}], ["{name}"])')
        lines += ["", "", f"def {name}():",
                  f'    """casadi.Function {name}: {_doc(spec["doc"])}."""',
                  f'    if "{name}" not in _CACHE:', f'        _CACHE["{name}"] = _build_{name}()',
                  f'    return _CACHE["{name}"]']
    lines += [""] + tables(system, results, sp_list)
    return lines


def _doc(text: str) -> str:
    """Free text (a claim's id, paper label and description) for a docstring: one line of
    at most 300 characters, escaped (derive.law.names.doc_text) so it cannot end the string."""
    text = " ".join(text.split())
    return doc_text(text if len(text) <= 300 else text[:297] + "...")


def tables(system, results, sp_list) -> list[str]:
    """CLAIMS (the generated functions of each proved claim) and CLAIM_STATUS."""
    claims = {}
    for spec in sp_list:
        r = spec["claim"]
        entry = claims.setdefault(r.id, {
            "kind": r.kind, "paper": r.claim.paper, "status": r.status,
            "when": dict(r.meta.get("when", {})), "symbols": dict(r.meta.get("symbols", {})),
            "assume": list(r.meta.get("assume", [])),
            "regions": [dict(x) for x in r.meta.get("regions", []) or []],
            "functions": {}, "takes_q": False,
        })
        if r.meta.get("cases_data"):
            entry["cases"] = dict(r.meta["cases_data"])
        if r.kind == "involution":
            entry["map_layout"] = ["time", *map(str, system.state), *map(str, system.parameters)]
        key = _KEYS.get(spec["suffix"], spec["suffix"].lstrip("_"))
        entry["functions"][key] = spec["name"]
        entry["takes_q"] = entry["takes_q"] or spec["takes_q"]
    status = {r.id: r.status for r in results if r.claim.form == system.form}
    return [f"CLAIMS = {claims!r}", "", f"CLAIM_STATUS = {status!r}"]


__all__ = ["casadi_lines", "function_name", "module", "numpy_lines", "specs", "tables"]
