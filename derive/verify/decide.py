"""Claims of a law proved or refuted from its derivation.

A law file states what the paper says about it in ``[[claims]]`` tables (their format:
derive/verify/claims_format.py); ``verify(model)`` decides each one from the derived equations
(never from the printed ones) and returns a :class:`Result` per claim: ``proved``,
``refuted`` or ``not_checkable``, each with the reason. ``sleigh verify`` compares every
status with the one the law file expects.

The parts: derive.verify.context (Result, Frame, Context), one module of checkers per family
(derive.verify.flow: first integrals, invariant relations, invariant measures;
derive.verify.lyapunov; derive.verify.maps: involutions and averages;
derive.verify.equation: printed equations and solutions). This module dispatches.
"""

from __future__ import annotations

from derive.algebra import averages, signs
from derive.budget import run_budgeted
from derive.errors import LawError
from derive.mechanics.model import Model
from derive.verify.claims import Claim, read_claims
from derive.verify.context import (
    NOT_CHECKABLE,
    PROVED,
    REFUTED,
    UNKNOWN,
    Context,
    Frame,
    Result,
    _num_or_str,
    nice,
    show,
)
from derive.verify.equation import check_equation
from derive.verify.flow import (
    check_first_integral,
    check_invariant_measure,
    check_invariant_relation,
    singular_set,
)
from derive.verify.growth import check_growth_law
from derive.verify.lyapunov import check_lyapunov
from derive.verify.maps import check_average, check_involution

_Ctx = Context


# ---------------------------------------------------------------- verification
def verify(model: Model, claims: list[Claim] | None = None, *,
           timeout: float | None = None) -> list[Result]:
    """A Result for every claim of ``model.law`` (or for ``claims``). With ``timeout``
    (seconds) the claims are decided in a worker process that is stopped when the budget is
    spent: a claim not finished by then gets the status ``unknown`` (:func:`unknown`), the
    ones that finished keep their verdicts."""
    claims = read_claims(model.law) if claims is None else claims
    if timeout is None:
        return list(_verify_each(model, claims))
    got, _finished = run_budgeted(lambda: _verify_each(model, claims), timeout)
    return _with_unknown(claims, got, timeout)


def unknown(claim: Claim, timeout: float) -> Result:
    """The Result of a claim the budget did not reach the end of."""
    return Result(claim, UNKNOWN, budget_line(timeout))


def budget_line(timeout: float) -> str:
    """The one wording of an item a budget stopped: ``unknown within the budget (S s)``."""
    return f"unknown within the budget ({timeout:g} s)"


def _with_unknown(claims, got, timeout) -> list[Result]:
    done = {r.id: r for r in got}
    return [done.get(c.id) or unknown(c, timeout) for c in claims]


def _verify_each(model: Model, claims: list[Claim]):
    """The Results, one claim at a time (a generator, so that a budget keeps those done)."""
    cache = {}

    def frames(form, sub):
        key = (form, tuple(sorted(((str(k), v) for k, v in sub.items()),
                                  key=lambda kv: kv[0])))
        if key not in cache:
            cache[key] = Frame(model, form, sub)
        return cache[key]

    for c in claims:
        ctx = Context(c, frames)
        check = _CHECKS[c.kind]
        try:
            res = check(ctx)
        except (signs.Undecided, averages.NotCheckable) as exc:
            res = Result(c, NOT_CHECKABLE, str(exc))
        res.meta.setdefault("when", {str(k): _num_or_str(v) for k, v in ctx.sub.items()})
        res.meta.setdefault("symbols", {n: v for n, (_, v) in ctx.symbols.items()})
        res.meta.setdefault("assume", [str(r) for r in ctx.assumptions])
        if res.functions and ctx.assumptions:
            res.functions.append(("_assume", [r.margin for r in ctx.assumptions],
                                  "margins of the assumptions (> 0 where they hold)", False))
        res.meta["kind"] = c.kind
        res.meta["status"] = res.status
        res.meta["paper"] = c.paper
        if res.status == REFUTED and ctx.witnesses:
            w = ctx.witnesses[0]
            res.meta["witness"] = w.as_dict()
            res.detail = f"{res.detail}; witness: {w.text()}"
        yield res


_CHECKS = {
    "first_integral": check_first_integral,
    "invariant_relation": check_invariant_relation,
    "invariant_measure": check_invariant_measure,
    "lyapunov": check_lyapunov,
    "involution": check_involution,
    "average": check_average,
    "equation": check_equation,
    "growth_law": check_growth_law,
}


class ClaimMismatch(LawError):
    """Claims without the status their law file expects (``lines``: one per claim, naming
    the law, the claim id, the expected and the derived status)."""

    def __init__(self, lines: list[str]):
        self.lines = list(lines)
        super().__init__(f"{len(self.lines)} claim(s) without the status the law file "
                         f"expects: {'; '.join(self.lines)}")


def mismatch_line(law_name: str, claim: Claim, got: str | None) -> str:
    """``LAW: claim ID: expected EXPECTED, got GOT`` (the one format of a mismatch)."""
    return f"{law_name}: claim {claim.id}: expected {claim.expected}, got {got or 'no status'}"


def mismatches(law, results: list[Result] | dict) -> list[str]:
    """One :func:`mismatch_line` per claim of ``law`` whose status differs from the one its
    law file expects; ``results`` are the Results of :func:`verify` or a ``{id: status}``
    dict (the ``claims`` of a registry entry)."""
    got = results if isinstance(results, dict) else {r.id: r.status for r in results}
    return [mismatch_line(law.name, c, got.get(c.id)) for c in read_claims(law)
            if got.get(c.id) != c.expected]


def verify_law(law_or_name, *, timeout: float | None = None):
    """Load (if a name or path), derive once and verify: (law, model, results). With
    ``timeout`` (seconds) the derivation and the claims run in a worker process within that
    budget (see :func:`verify`); the model stays there, and ``model`` is None."""
    from derive.law.format import Law, load_law
    from derive.mechanics.model import derive

    law = law_or_name if isinstance(law_or_name, Law) else load_law(law_or_name)
    claims = read_claims(law)          # malformed claims fail before anything is derived
    if timeout is None:
        model = derive(law)
        return law, model, verify(model)

    def work():
        yield from _verify_each(derive(law), claims)

    got, _finished = run_budgeted(work, timeout)
    return law, None, _with_unknown(claims, got, timeout)


__all__ = ["ClaimMismatch", "Context", "Frame", "NOT_CHECKABLE", "PROVED", "REFUTED", "Result", "UNKNOWN",
           "budget_line", "unknown",
           "check_average", "check_equation", "check_first_integral", "check_invariant_measure",
           "check_growth_law", "check_invariant_relation", "check_involution", "check_lyapunov",
           "mismatch_line",
           "mismatches", "nice", "show", "singular_set", "verify", "verify_law"]
