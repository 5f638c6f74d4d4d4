"""The stored result of the search for invariants: ``generated/<law>/search.json``.

The search (derive.search) is an explicit step, never part of code generation: ``sleigh
invariants LAW --report`` runs it and stores the result next to the law's generated code,
and ``make search`` does so for every shipped law whose stored result is missing or stale.
``sleigh generate`` only *reads* the stored result to write the search section of
REPORT.md, so generation never fails or waits on the search, and regenerating is
byte-identical (the stored file is copied through unchanged).

A stored result carries a ``digest``: sha256 over the search settings, the searched forms
of the derived system (state, time, parameters, right-hand side, divergence, period,
physical region, printed by ``sympy.sstr``) and the derive sources the search can depend
on (derive.sources.SEARCH: not the code emitters, the report, the claim checkers, the
dimension check or the law notes). The result is *current* when the digest recomputed from today's
derivation and sources is the same; REPORT.md shows a current result and says so when it
is stale or missing. Everything REPORT.md needs is stored already printed (LaTeX and
sympy strings), so reading a result parses nothing.

A stored result also carries ``findings_digest``: sha256 of its own content (the canonical
JSON of every other field: law, digest, settings, findings, notes). The ``digest`` says what
the search was computed *from*; ``findings_digest`` says the findings are the ones it
computed. A file whose findings were edited by hand, or one written before files were sealed
this way, is never shown: :func:`problem` names it, REPORT.md says so, and ``generate
--check``, ``invariants --report --check`` and ``generate`` report it; ``sleigh invariants
LAW --report`` (``make search``) runs the search again and stores a sealed result. There is
no command that seals a file without running the search.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import sympy as sp

from derive import sources
from derive.mechanics.model import Model

SEARCH_FILE = "search.json"


def _sources_digest() -> str:
    """The derive sources a search can depend on (derive.sources.SEARCH)."""
    return sources.digest(sources.SEARCH)


def digest(model: Model, settings: dict) -> str:
    """sha256 of what a search with ``settings`` depends on (see the module docstring)."""
    s = sp.sstr
    parts = {"law": model.law.name, "settings": settings, "sources": _sources_digest(),
             "forms": {}}
    for form in settings.get("forms", []):
        sys = model.form(form)
        parts["forms"][form] = {
            "time": str(sys.time), "state": [str(x) for x in sys.state],
            "parameters": [str(x) for x in sys.parameters],
            "rhs": [s(e) for e in sys.rhs], "divergence": s(sys.divergence),
            "period": s(sys.period) if sys.period is not None else None,
            "region": [s(c.expr) for c in sys.region],
        }
    text = json.dumps(parts, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def result_data(model: Model, rep, settings: dict, skipped: list | None = None,
                asymptotics: dict | None = None) -> dict:
    """The stored form of a SearchReport (``rep`` None: the search was not run because
    ``settings`` searches no form). ``skipped``: ``{"form", "reason"}`` of each form left
    out (derive.search.report_skipped), stored as ``skipped`` so that a result with no
    findings because nothing was searched never reads as "nothing found"."""
    findings = []
    for f in (rep.findings if rep is not None else []):
        d = f.as_dict()
        d["expression_latex"] = sp.latex(f.expr) if f.expr is not None else None
        d["conditions_latex"] = [f"{sp.latex(p)} = {sp.latex(v)}" for p, v in f.conditions]
        findings.append(d)
    data = {"law": model.law.name, "digest": digest(model, settings), "settings": settings,
            "findings": findings, "notes": list(rep.notes) if rep is not None else []}
    if skipped:
        data["skipped"] = [dict(d) for d in skipped]
    if asymptotics is not None:
        data["asymptotics"] = asymptotics
    # sealed as it will read back (tuples become lists, keys strings)
    data = json.loads(json.dumps(data, ensure_ascii=False))
    data[SEAL] = content_digest(data)
    return data


SEAL = "findings_digest"


def content_digest(data: dict) -> str:
    """sha256 of the canonical JSON of ``data`` without its :data:`SEAL` field."""
    body = {k: v for k, v in data.items() if k != SEAL}
    text = json.dumps(body, sort_keys=True, ensure_ascii=False, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def problem(data: dict | None, law_name: str | None = None) -> str | None:
    """Why a stored result must not be believed whatever the derivation (one line), or None:
    no digest of its findings, or findings that do not match it (edited by hand)."""
    if data is None:
        return None
    name = law_name or data.get("law", "?")
    fix = f"run `sleigh invariants {name} --report`"
    if SEAL not in data:
        return (f"{SEARCH_FILE} of {name}: its findings carry no digest (written before "
                f"results were sealed); {fix}")
    if data.get(SEAL) != content_digest(data):
        return f"{SEARCH_FILE} of {name}: its findings do not match their digest; {fix}"
    return None


def encode(data: dict) -> bytes:
    return (json.dumps(data, indent=1, sort_keys=True, ensure_ascii=False) + "\n").encode()


#: results computed within a budget and not stored yet, by (law, digest): :func:`run` hands
#: them out instead of searching again (see :func:`run_within`)
_COMPUTED: dict = {}


def run(model: Model, settings: dict) -> dict:
    """Run the search with ``settings`` (degree, trig_order, depth, forms, max_terms) and
    return its stored form; a form left out because it is large is recorded in
    ``skipped``."""
    key = (model.law.name, digest(model, settings))
    if key in _COMPUTED:
        return _COMPUTED.pop(key)
    data, _unfinished = _run(model, settings, None)
    return data


def run_within(model: Model, settings: dict, timeout: float) -> tuple[dict | None, list[str]]:
    """:func:`run` within ``timeout`` seconds: (stored form, []) when the search finished,
    kept so that the next :func:`run` with the same model and settings (the store step)
    returns it; (None, unfinished stages) when the budget stopped it (nothing to store)."""
    data, unfinished = _run(model, settings, timeout)
    if unfinished:
        return None, unfinished
    _COMPUTED[(model.law.name, digest(model, settings))] = data
    return data, []


def _run(model: Model, settings: dict, timeout: float | None):
    from derive import search

    rep = None
    if settings["forms"]:
        rep = search.search(model, degree=settings["degree"], trig_order=settings["trig_order"],
                            depth=settings["depth"], forms=settings["forms"],
                            max_terms=settings["max_terms"], timeout=timeout)
        if rep.unfinished:
            return None, rep.unfinished
    skipped = [d for d in search.report_skipped(model) if d["form"] not in settings["forms"]]
    return result_data(model, rep, settings, skipped, asymptotics_data(model)), []


def asymptotics_data(model: Model) -> dict:
    """The large-speed expansion of the law's default form (derive.asymptotics), stored with
    the search because it is as slow on a long law: its summary and the lines of its
    REPORT.md section, or why it does not apply."""
    from derive.asymptotics import NotApplicable, expand
    from derive.asymptotics.present import report_section

    form = "dimensionless" if model.dimensionless is not None else "dimensional"
    try:
        a = expand(model, form)
    except NotApplicable as exc:
        return {"form": form, "applies": False, "why": str(exc),
                "report": report_section(None, f"{form} form: {exc}")}
    summary = a.summary()
    summary.pop("seconds", None)              # the stored result must not depend on the clock
    return {"form": form, "applies": True, "summary": summary, "report": report_section(a)}


def path(folder: Path, law_name: str) -> Path:
    return Path(folder) / law_name / SEARCH_FILE


def read(folder: Path, law_name: str) -> tuple[bytes, dict] | None:
    """(raw bytes, data) of the stored result of ``law_name`` in ``folder``, or None."""
    p = path(folder, law_name)
    if not p.is_file():
        return None
    raw = p.read_bytes()
    try:
        data = json.loads(raw)
    except (json.JSONDecodeError, UnicodeDecodeError):
        return None
    if not isinstance(data, dict) or "digest" not in data or "settings" not in data:
        return None
    return raw, data


def is_current(model: Model, data: dict | None) -> bool:
    """The stored result was computed from today's derivation and search sources, and its
    findings are the ones that search stored (:func:`problem`)."""
    return (data is not None and problem(data) is None
            and data.get("digest") == digest(model, data["settings"]))


__all__ = ["SEAL", "SEARCH_FILE", "content_digest", "digest", "encode", "is_current", "path",
           "problem", "read", "result_data", "run", "run_within"]
