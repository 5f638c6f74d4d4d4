"""``generated/<law>/REPORT.md``: the derived system, the paper's claims, the derivation
and what the search found, rendered from the derived model.

Formulas are LaTeX from ``sympy.latex`` in fenced ``math`` blocks (and ``$...$`` inline),
both of which GitHub renders. An expression whose LaTeX is longer than ``LONG`` characters
is shown abbreviated (leading terms of each sum, ``\\dots`` and the number of terms left
out), with the full form in a collapsible ``<details>`` block under it. The search section
comes from the law's stored search result (derive.search.store), already printed, so
rendering runs no search. The text is a pure function of the law, the stored search result
and derive's sources.
"""

from __future__ import annotations

import sympy as sp

from derive.algebra.zero import more_nodes_than
from derive.law.commands import own_law_commands
from derive.law.symbols import I, c1, c2, k, m
from derive.mechanics.model import Model, System
from derive.verify.decide import NOT_CHECKABLE, PROVED, REFUTED, Result

_STATUS = {PROVED: "proved", REFUTED: "refuted", NOT_CHECKABLE: "not checkable"}


#: presentation only: an expression is factored for the report only when it has fewer than
#: ``small`` operations and no number of more than this many digits (factoring large
#: integers has no useful time bound); otherwise it is shown as derived
PRESENT_DIGITS = 40


def _presentable(e, small: int) -> bool:
    """Whether factoring ``e`` for presentation is within the budget. An expression of more
    than 20 nodes per operation of the budget is over it for certain (every operation is at
    most a few nodes) and is not counted."""
    if more_nodes_than(e, 20 * small) or sp.count_ops(e) >= small:
        return False
    return all(max(abs(r.p), r.q) < 10**PRESENT_DIGITS for r in e.atoms(sp.Rational))


def _tex(e, *, small=60) -> str:
    """LaTeX of ``e``, in factored rational normal form when it is small (``_presentable``)."""
    e = sp.sympify(e)
    if _presentable(e, small):
        try:
            e = sp.factor(sp.cancel(sp.together(e)))
        except (sp.PolynomialError, NotImplementedError):
            pass
    return sp.latex(e)


#: LaTeX longer than this (characters) is abbreviated, with the full form collapsible
LONG = 600


def _math(tex: str) -> str:
    return f"```math\n{tex}\n```"


def _block(lhs: str, e, *, tex: str | None = None) -> str:
    """A display formula ``lhs = e``; abbreviated with a collapsible full form when long."""
    full = _tex(e) if tex is None else tex
    if len(full) <= LONG:
        return _math(f"{lhs} = {full}")
    short = abbreviate(sp.sympify(e), LONG)
    return "\n".join([_math(f"{lhs} = {short}"), "",
                      f"<details><summary>full expression ({len(full)} characters of "
                      "LaTeX)</summary>", "", _math(f"{lhs} = {full}"), "", "</details>"])


def _terms_text(n: int) -> str:
    return rf"\dots\ \text{{({n} more term{'s' if n != 1 else ''})}}"


def _short_latex(e, limit: int, memo: dict) -> str | None:
    """``sp.latex(e)`` when it has at most ``limit`` characters, else None; printed once per
    expression (``memo``), and not at all when ``e`` has more than 4 * ``limit`` nodes: every
    leaf prints at least one character and a node of one argument (a function) several, so
    such an expression's LaTeX is longer than ``limit`` for certain."""
    if e in memo:
        tex = memo[e]
    elif more_nodes_than(e, 4 * limit):
        return None
    else:
        tex = memo[e] = sp.latex(e)
    return tex if len(tex) <= limit else None


def abbreviate(e, budget: int, _memo: dict | None = None) -> str:
    """LaTeX of ``e`` of about ``budget`` characters at most: a fraction as the
    abbreviations of its numerator and denominator, a sum as its leading terms and
    ``\\dots (n more terms)``, a product and a power through their largest factor."""
    memo = {} if _memo is None else _memo
    e = sp.sympify(e)
    tex = _short_latex(e, budget, memo)
    if tex is not None:
        return tex
    budget = max(budget, 40)
    num, den = sp.fraction(e)
    if den != 1:
        return (rf"\frac{{{abbreviate(num, budget // 2, memo)}}}"
                rf"{{{abbreviate(den, budget // 2, memo)}}}")
    if e.is_Add:
        terms = e.as_ordered_terms()
        shown, used = [], 0
        for term in terms:
            t = _short_latex(term, budget - used if shown else budget, memo)
            if shown and t is None:
                break
            if not shown and t is None:
                t = abbreviate(term, budget, memo)
            shown.append(t)
            used += len(t) + 3
        out = shown[0]
        for t in shown[1:]:
            out += (" " + t) if t.startswith("-") else (" + " + t)
        rest = len(terms) - len(shown)
        return out + (" + " + _terms_text(rest) if rest else "")
    if e.is_Mul:
        coeff, factors = e.as_coeff_mul()
        share = max(budget // len(factors), 40)
        parts = []
        for f in factors:
            t = abbreviate(f, share, memo)
            parts.append(rf"\left({t}\right)" if f.is_Add else t)
        head = "" if coeff == 1 else ("-" if coeff == -1 else sp.latex(coeff) + " ")
        return head + " ".join(parts)
    if e.is_Pow:
        return rf"\left({abbreviate(e.base, budget - 10, memo)}\right)^{{{sp.latex(e.exp)}}}"
    if e.args and isinstance(e, sp.Function):
        return rf"\operatorname{{{e.func.__name__}}}\left(\dots\right)"
    return rf"\dots\ \text{{(an expression of {sp.count_ops(e)} operations)}}"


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


def render(model: Model, results: list[Result], search: dict | None, header: str, *,
           search_note: str | None = None, asymptotics: dict | None = None) -> str:
    """The Markdown text of REPORT.md. ``search`` is a stored search result
    (derive.search.store) or None, with ``search_note`` saying why there is none."""
    law = model.law
    main = model.dimensionless if model.dimensionless is not None else model.dimensional
    commands = own_law_commands(law)
    lines = [f"# {law.name}: derivation, tensor invariants and the paper's claims", "",
             header, "", " ".join(law.summary.split()), ""]
    if commands:
        lines += ["## Commands", "",
                  "For this law, run in the folder that holds this report's folder "
                  f"`{law.name}/` (the folder given to `--out`):", "", "```sh", *commands,
                  "```", "",
                  f"and in Python `sleigh.load(\"{law.name}\", path=\".\")` from there.", ""]
    # ---- the derived system first, then the claims: what a reader looks for
    lines += [f"## The derived system ({main.form} form)", "",
              f"State $({', '.join(sp.latex(s) for s in main.state)})$, time "
              f"${sp.latex(main.time)}$, parameters "
              f"$({', '.join(sp.latex(p) for p in main.parameters)})$.", ""]
    lines += _system(main, main.form)
    lines.append("")
    lines += _claims_table(results)
    lines += _discrepancies(results)
    # ---- the derivation
    lines += ["## Derivation", "",
              "From first principles (derive/mechanics/equations.py): positions of the points -> "
              "mass geometry eq001 (1.4) -> kinetic energy -> momenta eq02 (1.6) -> "
              "reduced system eq03 (1.7) with the velocities eq004 (1.8).", ""]
    lines += _bodies_and_friction(law)
    lines += ["### Mass geometry", ""]
    for name, sym, e in (("m", m, model.m), ("c1", c1, model.c1), ("c2", c2, model.c2),
                         ("I", I, model.I), ("k", k, model.k)):
        lhs = sp.latex(sym) + ("" if name == "m" else "(t)")
        lines.append(_block(lhs, e))
    on = {sp.Symbol(n, real=True): e for n, e in model.constraint.items()}
    shown = ", ".join(f"{sp.latex(s)} = {sp.latex(e)}" for s, e in on.items())
    lines += ["", f"### Kinetic energy and momenta (on the constraint{'s' if len(on) > 1 else ''} "
              f"${shown}$)", "",
              _block("T", model.T.xreplace(on)),
              *(_block(n, e) for n, e in model.momenta.items()), ""]
    lines += ["### Reduced system, dimensional form", ""]
    if main is model.dimensional:
        lines += ["It is the derived system at the top of this report.", ""]
    else:
        lines += [f"State $({', '.join(sp.latex(s) for s in model.dimensional.state)})$, "
                  f"time ${sp.latex(model.dimensional.time)}$.", ""]
        lines += _system(model.dimensional, "dimensional")
        lines.append("")
    if model.dimensionless is not None:
        dl = law.dimensionless
        lines += ["### Dimensionless form", "", "Variables:", ""]
        res = {m: model.m, c1: model.c1, c2: model.c2, I: model.I, k: model.k}
        for s, e in (dl.time, *dl.state, *dl.parameters, *dl.position):
            lines.append(f"- ${sp.latex(s)} = {_tex(e.xreplace(res))}$")
        lines += ["", "The equations in these variables are the derived system at the top "
                  "of this report.", ""]
    lines += _claim_details(results)
    lines += _search(search, search_note)
    if asymptotics:                # stored with the search (derive.search.store)
        lines += list(asymptotics["report"])
    return "\n".join(lines).rstrip() + "\n"


def _bodies_and_friction(law) -> list[str]:
    """What the law adds to the points (docs/rotors.md): its rigid bodies, each counted by
    the velocity of its centre of mass and its own spin, and the Rayleigh function."""
    out = []
    for b in law.rigid_bodies:
        theta = sp.Symbol(r"\theta_{" + b.name.replace("_", r"\_") + "}")
        out.append(f"- {b.kind} `{b.name}`: mass ${sp.latex(b.mass)}$ at "
                   f"$({sp.latex(b.position[0])}, {sp.latex(b.position[1])})$, inertia "
                   f"${sp.latex(b.inertia)}$, angle ${sp.latex(theta)} = {sp.latex(b.angle)}$; "
                   f"kinetic energy of its centre of mass plus "
                   f"${sp.latex(b.inertia)} (\\omega + \\dot{{{sp.latex(theta)}}})^2 / 2$")
    if law.dissipation.active:
        from derive.mechanics.equations import rayleigh_function

        out.append("- viscous resistance: the generalised forces $-\\partial R/\\partial w$ of "
                   f"the Rayleigh function $R = {sp.latex(rayleigh_function(law))}$ join the "
                   "Poincare equations")
    return (["Beyond the points (docs/rotors.md):", "", *out, ""]) if out else []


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
        reason = r.detail or r.claim.note     # the verdict's reason; the note is in the details
        out.append(f"| `{r.id}` | {_cell(r.claim.paper, 80)} | {r.kind} | "
                   f"**{_STATUS[r.status]}** | {_STATUS[r.claim.expected]}"
                   f"{'' if r.ok else ' (MISMATCH)'} | {_cell(reason)} |")
    out.append("")
    return out


def _mismatches(results: list[Result]) -> list[str]:
    """The claims whose status is not the one the law file expects (generated only with
    ``sleigh generate --allow-mismatch``): never listed as refuted on purpose."""
    wrong = [r for r in results if not r.ok]
    if not wrong:
        return []
    out = ["## Claims without the expected status", "",
           f"{len(wrong)} claim(s) did not get the status the law file expects "
           "(`sleigh generate` writes this report only with `--allow-mismatch`):", ""]
    for r in wrong:
        out.append(f"- `{r.id}` ({r.claim.paper or r.kind}): MISMATCH, expected "
                   f"{_STATUS[r.claim.expected]}, got **{_STATUS[r.status]}**: "
                   f"{_cell(r.detail or r.claim.note, 300)}")
    out.append("")
    return out


def _discrepancies(results: list[Result]) -> list[str]:
    bad = [r for r in results if r.status == REFUTED and r.claim.get("paper_error")]
    # refuted on purpose: refuted as the law file expects; a refutation it does not expect
    # is a mismatch (_mismatches), never a purpose
    others = [r for r in results if r.status == REFUTED and not r.claim.get("paper_error")
              and r.ok]
    out = _mismatches(results)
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
                _block(lhs, printed, tex=sp.latex(sp.sympify(printed))), ""]
    name, e = item
    if not isinstance(name, str):            # a map: name is the symbol "x \mapsto"
        return [_math(f"{sp.latex(name)} {sp.latex(sp.sympify(e))}")]
    if name in ("F", "printed", "rho", "closed") or len(name) <= 3:
        e = sp.sympify(e)
        labels0 = {"F": "F", "printed": r"\frac{dF}{dt}\Big|_{\mathrm{printed}}", "rho": r"\rho",
                   "closed": r"\mathrm{closed\ form}"}
        return [_block(labels0.get(name, _name_tex(name)), e, tex=sp.latex(e))]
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


def _search(data: dict | None, note: str | None) -> list[str]:
    out = ["## What the search finds", ""]
    if data is None:
        return out + [note or "The search has not been run for this law.", ""]
    s = data["settings"]
    out += [f"Without being told: first integrals polynomial in the state of degree <= "
            f"{s['degree']} with trigonometric coefficients of order <= {s['trig_order']}; "
            "Darboux polynomials (invariant relations) among the state variables and the "
            "factors of the equations; invariant densities exp(eta(t)) * prod g**b; sign "
            f"changes and half-period shifts. Conditions on the parameters searched to depth "
            f"{s['depth']}, each a factor of at most {s.get('max_terms', '?')} terms set to "
            f"zero (forms: {', '.join(s['forms'])}). Run by `sleigh invariants --report`; "
            f"stored in {data['law']}/search.json (search digest {data['digest'][:16]}).", ""]
    if not data["findings"]:
        return out + ["Nothing found.", ""]
    out += ["| kind | expression | conditions | note |", "|---|---|---|---|"]
    long = []
    for i, f in enumerate(data["findings"]):
        tex = f.get("expression_latex")
        if tex is None:
            expr = _cell(f["detail"])
        elif len(tex) > 300:
            long.append((i + 1, tex))
            expr = f"(long: formula {i + 1} below)"
        else:
            expr = f"${tex}$"
        cond = ", ".join(f"${c}$" for c in f["conditions_latex"]) or "any parameters"
        note = "" if tex is None else _cell(f["detail"], 300)
        out.append(f"| {f['kind'].replace('_', ' ')} | {expr} | {cond} | {note} |")
    out.append("")
    for i, tex in long:
        out += [f"<details><summary>formula {i}</summary>", "", _math(tex), "", "</details>", ""]
    out += data["notes"]
    return out


__all__ = ["render"]
