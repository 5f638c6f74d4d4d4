"""Generated functions for the verified claims of a law (their specifications, written by
every backend of derive.codegen.backends; used by derive.codegen.modules).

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
from dataclasses import dataclass

import sympy as sp

from derive.codegen.backends import Spec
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


@dataclass(frozen=True)
class ClaimSpec(Spec):
    """A generated function of a claim: the specification and which claim and which of its
    functions (``suffix``: "", "_derivative", "_map", "_region1", "_assume", ...) it is."""
    claim: object = None
    suffix: str = ""


def specs(system, results) -> list[ClaimSpec]:
    """The generated functions of the proved claims of ``system``'s form."""
    out = []
    taken: set = set()
    for r in results:
        if r.claim.form != system.form or r.status != "proved" or not r.functions:
            continue
        base = function_name(r.id, taken)
        symbols = tuple(dict(r.meta.get("symbols", {})).items())
        for suffix, exprs, doc, takes_q in r.functions:
            exprs = tuple(in_state(system, sp.sympify(e)) for e in exprs)
            shape = () if len(exprs) == 1 and suffix in ("", "_derivative") and \
                r.kind != "equation" else (len(exprs),)
            out.append(ClaimSpec(
                base + suffix, _doc(f"claim {r.id} ({r.claim.paper or r.kind}): {doc}"), exprs,
                arguments=("t", "y", "q", "p") if takes_q else ("t", "y", "p"), shape=shape,
                keywords=symbols, claim=r, suffix=suffix))
    return out


def in_state(system, expr):
    """``expr`` with the platform's velocities written in the form's state: v1 and omega
    by ``system.velocities`` (eq004 (1.8)) and v2 by the constraint (0 on the paper's
    edge; a law's ``[[edges]]`` give it in ``system.velocities``), so that a claim
    stated over the velocities (an equation ``over = "velocities"``, such as eq02 (1.6))
    becomes a function of (t, y, p) like every other generated function."""
    sub = {s: system.velocities[s.name] for s in expr.free_symbols
           if s.name in system.velocities and s not in system.state}
    sub.update({s: system.velocities.get("v2", 0) for s in expr.free_symbols
                if s.name == "v2"})
    return expr.xreplace(sub) if sub else expr


def _doc(text: str) -> str:
    """Free text (a claim's id, paper label and description) for a docstring: one line of
    at most 300 characters, escaped (derive.law.names.doc_text) so it cannot end the string."""
    text = " ".join(text.split())
    return doc_text(text if len(text) <= 300 else text[:297] + "...")


def tables(system, results, sp_list) -> list[str]:
    """CLAIMS (the generated functions of each proved claim) and CLAIM_STATUS."""
    claims = {}
    for spec in sp_list:
        r = spec.claim
        entry = claims.setdefault(r.id, {
            "kind": r.kind, "paper": r.claim.paper, "status": r.status,
            "when": dict(r.meta.get("when", {})), "symbols": dict(r.meta.get("symbols", {})),
            "assume": list(r.meta.get("assume", [])),
            "regions": [dict(x) for x in r.meta.get("regions", []) or []],
            "functions": {}, "takes_q": False,
        })
        if r.meta.get("cases_data"):
            entry["cases"] = dict(r.meta["cases_data"])
        if r.meta.get("growth"):
            entry["growth"] = dict(r.meta["growth"])
        if r.kind == "involution":
            entry["map_layout"] = ["time", *map(str, system.state), *map(str, system.parameters)]
        key = _KEYS.get(spec.suffix, spec.suffix.lstrip("_"))
        entry["functions"][key] = spec.name
        entry["takes_q"] = entry["takes_q"] or "q" in spec.arguments
    status = {r.id: r.status for r in results if r.claim.form == system.form}
    return [f"CLAIMS = {claims!r}", "", f"CLAIM_STATUS = {status!r}"]


__all__ = ["ClaimSpec", "function_name", "in_state", "specs", "tables"]
