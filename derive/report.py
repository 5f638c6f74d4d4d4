"""``generated/<law>/REPORT.md``: the derivation, the paper's claims and what the search
found, rendered from the derived model (LaTeX in ``$$ ... $$`` blocks, which GitHub
renders). The text is a pure function of the law and derive's sources.
"""

from __future__ import annotations

import sympy as sp

from .invariants import NOT_CHECKABLE, PROVED, REFUTED, Result
from .law import I, c1, c2, k, m, v2
from .model import Model, System
from .search import SearchReport

_STATUS = {PROVED: "proved", REFUTED: "refuted", NOT_CHECKABLE: "not checkable"}


def _tex(e, *, small=60) -> str:
    """LaTeX of ``e``, in factored rational normal form when it is small."""
    e = sp.sympify(e)
    if sp.count_ops(e) < small:
        try:
            e = sp.factor(sp.cancel(sp.together(e)))
        except (sp.PolynomialError, NotImplementedError):
            pass
    return sp.latex(e)


def _block(lhs: str, e) -> str:
    return f"$$\n{lhs} = {_tex(e)}\n$$"


def _cell(text: str, limit: int = 700) -> str:
    text = " ".join(str(text).split()).replace("|", "\\|")
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _d(var, time) -> str:
    return rf"\frac{{d{sp.latex(var)}}}{{d{sp.latex(time)}}}"


def _system(system: System, law_form: str) -> list[str]:
    out = []
    time = system.time
    for v, e in zip(system.state, system.rhs, strict=True):
        out.append(_block(_d(v, time), e))
    for name, e in system.velocities.items():
        sym = {"v1": r"v_{1}", "omega": r"\omega"}.get(name, name)
        if law_form == "dimensionless":
            sym = {"v1": r"\widetilde{v}_{1}", "omega": r"\widetilde{\omega}"}.get(name, name)
        out.append(_block(sym, e))
    for v, e in zip(system.configuration_state, system.configuration, strict=True):
        out.append(_block(_d(v, time), e))
    out.append(_block(r"\operatorname{div} f", system.divergence))
    if system.period is not None:
        out.append(f"Period in ${sp.latex(time)}$: ${sp.latex(system.period)}$.")
    if system.region:
        out.append("Physical region (each quantity > 0):")
        out.append("")
        for c in system.region:
            rel = ">" if c.strict else r"\geq"
            out.append(f"- ${_tex(c.expr)} {rel} 0$ ({c.origin})")
    return out


def render(model: Model, results: list[Result], search: SearchReport | None,
           header: str) -> str:
    """The Markdown text of REPORT.md."""
    law = model.law
    lines = [f"# {law.name}: derivation, tensor invariants and the paper's claims", "",
             header, "", " ".join(law.summary.split()), ""]
    # ---- claims first: what a reader looks for
    lines += _claims_table(results)
    lines += _discrepancies(results)
    # ---- the derivation
    lines += ["## Derivation", "",
              "From first principles (derive/mechanics.py): positions of the points -> "
              "mass geometry eq001 (1.4) -> kinetic energy -> momenta eq02 (1.6) -> "
              "reduced system eq03 (1.7) with the velocities eq004 (1.8).", "",
              "### Mass geometry", ""]
    for name, sym, e in (("m", m, model.m), ("c1", c1, model.c1), ("c2", c2, model.c2),
                         ("I", I, model.I), ("k", k, model.k)):
        lhs = sp.latex(sym) + ("" if name == "m" else "(t)")
        lines.append(_block(lhs, e))
    lines += ["", "### Kinetic energy and momenta (on the constraint $v_{2} = 0$)", "",
              _block("T", model.T.subs(v2, 0)),
              _block("P", model.momenta["P"]), _block("M", model.momenta["M"]), ""]
    lines += ["### Reduced system, dimensional form", "",
              f"State $({', '.join(sp.latex(s) for s in model.dimensional.state)})$, "
              f"time ${sp.latex(model.dimensional.time)}$.", ""]
    lines += _system(model.dimensional, "dimensional")
    lines.append("")
    if model.dimensionless is not None:
        dl = law.dimensionless
        lines += ["### Dimensionless form", "", "Variables:", ""]
        res = {m: model.m, c1: model.c1, c2: model.c2, I: model.I, k: model.k}
        for s, e in (dl.time, *dl.state, *dl.parameters, *dl.position):
            lines.append(f"- ${sp.latex(s)} = {_tex(e.xreplace(res))}$")
        lines += ["", "Equations:", ""]
        lines += _system(model.dimensionless, "dimensionless")
        lines.append("")
    lines += _claim_details(results)
    if search is not None:
        lines += _search(search)
    return "\n".join(lines).rstrip() + "\n"


def _claims_table(results: list[Result]) -> list[str]:
    if not results:
        return ["## Claims", "", "This law file states no claims.", ""]
    n = {s: sum(r.status == s for r in results) for s in _STATUS}
    ok = sum(r.ok for r in results)
    out = ["## Claims", "",
           f"{len(results)} claims: {n[PROVED]} proved, {n[REFUTED]} refuted, "
           f"{n[NOT_CHECKABLE]} not checkable; {ok} with the status the law file expects.", "",
           "| id | paper | kind | status | expected | reason |",
           "|---|---|---|---|---|---|"]
    for r in results:
        reason = r.claim.note + (" -- " if r.claim.note else "") + r.detail
        out.append(f"| `{r.id}` | {_cell(r.claim.paper, 80)} | {r.kind} | "
                   f"**{_STATUS[r.status]}** | {_STATUS[r.claim.expected]}"
                   f"{'' if r.ok else ' (MISMATCH)'} | {_cell(reason)} |")
    out.append("")
    return out


def _discrepancies(results: list[Result]) -> list[str]:
    bad = [r for r in results if r.status == REFUTED and r.claim.get("paper_error")]
    others = [r for r in results if r.status == REFUTED and not r.claim.get("paper_error")]
    out = []
    if others:
        out += ["## Refuted on purpose", "",
                "Statements refuted to show that a condition of the paper is necessary:", ""]
        for r in others:
            out.append(f"- `{r.id}` ({r.claim.paper}): {_cell(r.claim.note or r.detail, 300)}")
        out.append("")
    if not bad:
        return out
    out += ["## Where the printed paper and the derivation disagree", "",
            "Each claim the paper prints and the derivation refutes: what is printed, what the "
            "derivation gives, and a numeric check at a random point.", ""]
    for r in bad:
        out.append(f"### `{r.id}` ({r.claim.paper})")
        out.append("")
        if r.claim.note:
            out += [r.claim.note, ""]
        for item in r.latex:
            out += _latex_item(item, r)
        out += ["", _cell(r.detail, 3000), ""]
    return out


def _latex_item(item, r: Result) -> list[str]:
    if len(item) == 3:
        name, derived, printed = item
        lhs = _name_tex(name)
        if printed is None:
            return [_block(lhs, derived)]
        return ["Derived:", "", _block(lhs, derived), "", "Printed:", "",
                f"$$\n{lhs} = {sp.latex(sp.sympify(printed))}\n$$", ""]
    name, e = item
    if not isinstance(name, str):            # a map: name is the symbol "x \mapsto"
        return [f"$$\n{sp.latex(name)} {sp.latex(sp.sympify(e))}\n$$"]
    if name in ("F", "printed", "rho", "closed") or len(name) <= 3:
        e = sp.sympify(e)
        labels0 = {"F": "F", "printed": r"\frac{dF}{dt}\Big|_{\mathrm{printed}}", "rho": r"\rho",
                   "closed": r"\mathrm{closed\ form}"}
        return [f"$$\n{labels0.get(name, _name_tex(name))} = {sp.latex(e)}\n$$"]
    labels = {"F": "F", "dF": r"\frac{dF}{dt}", "printed": r"\frac{dF}{dt}\Big|_{\mathrm{printed}}",
              "rho": r"\rho", "mean": r"\langle\cdot\rangle", "closed": r"\mathrm{closed\ form}"}
    return [_block(labels.get(name, _name_tex(name)), e)]


def _name_tex(name) -> str:
    if not isinstance(name, str):
        return sp.latex(name)
    greek = {"omega": r"\omega", "v1": r"v_{1}", "div": r"\operatorname{div} f", "phi": r"\phi"}
    if name in greek:
        return greek[name]
    if name.startswith("d") and name[1:].isidentifier() and len(name) <= 4:
        return rf"\frac{{d{sp.latex(sp.Symbol(name[1:]))}}}{{dt}}"
    return r"\mathtt{" + name.replace("_", r"\_").replace("**", "^").replace("*", r"\,") + "}"


def _claim_details(results: list[Result]) -> list[str]:
    shown = [r for r in results if r.status == PROVED and r.latex]
    if not shown:
        return []
    out = ["## Proved claims in formulas", ""]
    for r in shown:
        out.append(f"**`{r.id}`** ({r.claim.paper or r.kind}){': ' + r.claim.note if r.claim.note else ''}")
        out.append("")
        for item in r.latex:
            if len(item) == 3:
                name, derived, printed = item
                out.append(_block(_name_tex(name), printed if printed is not None else derived))
            else:
                out += _latex_item(item, r)
        out.append("")
    return out


def _search(rep: SearchReport) -> list[str]:
    s = rep.settings
    out = ["## What the search finds", "",
           f"Without being told: first integrals polynomial in the state of degree <= "
           f"{s['degree']} with trigonometric coefficients of order <= {s['trig_order']}; "
           "Darboux polynomials (invariant relations) among the state variables and the "
           "factors of the equations; invariant densities exp(eta(t)) * prod g**b; sign "
           f"changes and half-period shifts. Conditions on the parameters searched to depth "
           f"{s['depth']}, each a factor of at most {s.get('max_terms', '?')} terms set to zero "
           f"(forms: {', '.join(s['forms'])}).", ""]
    if not rep.findings:
        out += ["Nothing found.", ""]
        return out
    out += ["| kind | expression | conditions | note |", "|---|---|---|---|"]
    for f in rep.findings:
        expr = f"${sp.latex(f.expr)}$" if f.expr is not None else _cell(f.detail)
        cond = ", ".join(f"${sp.latex(p)} = {sp.latex(v)}$" for p, v in f.conditions) or \
            "any parameters"
        note = "" if f.expr is None else _cell(f.detail, 300)
        out.append(f"| {f.kind.replace('_', ' ')} | {expr} | {cond} | {note} |")
    out.append("")
    out += rep.notes
    return out


__all__ = ["render"]
