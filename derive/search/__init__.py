"""Search for tensor invariants of a derived system, without being told them.

The searches live in their own modules; this one runs them together:

* derive.search.integrals: **first integrals** polynomial in the state up to a degree, with
  trigonometric coefficients in the law's angle;
* derive.search.darboux: **Darboux polynomials** (invariant relations) and **invariant
  densities of Darboux type** exp(eta(t)) * prod g**b;
* derive.search.symmetries: **discrete symmetries** (sign changes, t -> +-t + {0, T/2});
* derive.search.coefficients: the ring of a system's equations, with one generator pair
  (sin, cos) per independent angle of the law and opaque coefficients for its other
  functions of time (derive.algebra.timegens), the elimination over the field of rational
  functions of the parameters, the modular screening and the parameter conditions.

Every finding is proved exactly. A law whose functions of time the search cannot write in
that ring is refused with one line (derive.errors.SearchError) naming the construct.
"""

from __future__ import annotations

import sympy as sp

from derive.budget import run_budgeted
from derive.errors import SearchError
from derive.mechanics.model import Model
from derive.progress import PROGRESS  # noqa: F401  (the public names of derive.search)
from derive.search import coefficients, darboux
from derive.search.coefficients import (  # noqa: F401  (the public names of derive.search)
    _TRIG_DEFAULT,
    MAX_CONDITION_TERMS,
    Finding,
    SearchReport,
    _Field,
    _nullspace,
    _Ring,
)
from derive.search.darboux import _implied, darboux_polynomials, invariant_densities
from derive.search.integrals import first_integrals
from derive.search.symmetries import symmetries

# ---------------------------------------------------------------- everything
#: forms whose right-hand side has more operations than this are not searched by
#: ``report_settings`` (the search would take minutes); ``sleigh invariants`` still can
REPORT_SIZE_LIMIT = 100


def report_settings(model: Model) -> dict:
    """The search that REPORT.md shows: degree 2, trigonometric order 2, depth 2 on every
    form small enough (see REPORT_SIZE_LIMIT, :func:`report_skipped`); a pure function of
    the model."""
    skipped = {d["form"] for d in report_skipped(model)}
    forms = [s.form for s in model.forms if s.form not in skipped]
    return {"degree": 2, "trig_order": _TRIG_DEFAULT, "depth": 2, "forms": forms,
            "max_terms": MAX_CONDITION_TERMS}


def report_skipped(model: Model) -> list[dict]:
    """``{"form", "reason"}`` for each form :func:`report_settings` leaves out: its
    right-hand side has more than REPORT_SIZE_LIMIT operations."""
    out = []
    for s in model.forms:
        ops = sum(sp.count_ops(e) for e in s.rhs)
        if ops > REPORT_SIZE_LIMIT:
            out.append({"form": s.form,
                        "reason": f"large: its right-hand side has {ops} operations, more than "
                                  f"{REPORT_SIZE_LIMIT} (run `sleigh invariants "
                                  f"{model.law.name} --form {s.form} --degree 1`)"})
    return out

#: the stages of the search of one form, in order (what a budget reports unfinished)
STAGES = ("first integrals", "invariant relations and densities", "symmetries")


def search(model: Model, *, degree: int = 2, trig_order: int = _TRIG_DEFAULT, depth: int = 2,
           forms=None, flips=(), max_terms: int = MAX_CONDITION_TERMS,
           timeout: float | None = None) -> SearchReport:
    """Run every search on the law's forms (the dimensionless one when there is one, and the
    dimensional one for laws without it): integrals, Darboux polynomials, densities and
    symmetries. With ``timeout`` (seconds) it runs in a worker process stopped when the
    budget is spent: the report keeps the findings of the stages (:data:`STAGES`) that
    finished and lists the others in ``unfinished``."""
    if forms is None:
        forms = ["dimensionless"] if model.dimensionless is not None else ["dimensional"]
    rep = SearchReport(model.law.name, {"degree": degree, "trig_order": trig_order,
                                        "depth": depth, "forms": list(forms),
                                        "max_terms": max_terms})

    def stages():
        try:
            for form in forms:
                yield from _search_form(model.form(form), degree=degree,
                                        trig_order=trig_order, depth=depth, flips=flips,
                                        max_terms=max_terms)
        except SearchError:
            raise
        except Exception as exc:  # noqa: BLE001  (the search never ends in a traceback)
            first = " ".join(str(exc).split())[:120] or type(exc).__name__
            raise SearchError(f"{model.law.name}: the search cannot treat this law "
                              f"({type(exc).__name__}: {first})") from exc
        finally:
            PROGRESS.done()

    if timeout is None:
        done = list(stages())
    else:
        done, _finished = run_budgeted(stages, timeout)
    for _form, _stage, findings, notes in done:
        rep.findings += findings
        rep.notes += notes
    finished = {(f, st) for f, st, _, _ in done}
    rep.unfinished = [f"{form}: {st}" for form in forms for st in STAGES
                      if (form, st) not in finished]
    return rep


def _search_form(system, *, degree, trig_order, depth, flips, max_terms):
    """The stages of the search of one form: (form, stage, findings, notes) as each ends."""
    form = system.form
    PROGRESS.say(f"{form}: preparing the search")
    fl = tuple(p for p in system.parameters if str(p) in set(map(str, flips)))
    darboux.SKIPPED.clear()
    coefficients.UNEXPLORED.clear()
    coefficients._RINGS.clear()
    pruned: set = set()
    ints = first_integrals(system, degree=degree, trig_order=trig_order, depth=depth,
                           max_terms=max_terms, pruned=pruned)
    yield form, STAGES[0], list(ints), []
    dens, rels = invariant_densities(system, trig_order=trig_order, depth=1,
                                     integrals=ints, max_terms=max_terms, pruned=pruned)
    yield form, STAGES[1], [r for r in rels if not _implied(r, rels, system)] + dens, []
    rep = SearchReport("", {})
    rep.findings += symmetries(system, flips=fl)
    if coefficients.UNEXPLORED:
        rep.notes.append(f"{form}: {len(coefficients.UNEXPLORED)} linear system(s) too large "
                         "to eliminate exactly for parameter conditions: searched for generic "
                         "parameters only there (EXACT_TERMS)")
    if darboux.SKIPPED:
        rep.notes.append(f"{form}: {len(darboux.SKIPPED)} Darboux candidate(s) too large "
                         "to test were left out (REMAINDER_BUDGET)")
    if pruned:
        rep.notes.append(f"{form}: {len(pruned)} parameter condition(s) g = 0 with more "
                         f"than {max_terms} terms in g were not explored (max_terms)")
    yield form, STAGES[2], rep.findings, rep.notes



__all__ = ["MAX_CONDITION_TERMS", "STAGES", "Finding", "SearchError", "SearchReport",
           "darboux_polynomials", "first_integrals", "invariant_densities", "report_settings", "report_skipped",
           "search", "symmetries"]


