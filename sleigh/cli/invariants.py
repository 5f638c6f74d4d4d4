"""``sleigh verify`` and ``sleigh invariants``: the paper's claims about a law proved or
refuted from its derivation (and cross-checked numerically), and the search for tensor
invariants. Both derive, so they import derive lazily (the one exception to the rule
that sleigh never imports sympy or derive)."""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

from sleigh.cli import options
from sleigh.cli.options import number_option
from sleigh.core.errors import SleighError

_STATUS = {"proved": "proved", "refuted": "refuted", "not_checkable": "not checkable",
           "unknown": "unknown"}
#: the exit status of verify and invariants when the --timeout budget stopped some item and
#: nothing else went wrong (1: a claim without its expected status, 2: bad input)
EXIT_BUDGET = 3


def _short(text: str, width: int) -> str:
    text = " ".join(str(text).split())
    return text if len(text) <= width else text[: width - 3] + "..."


def _numeric_checks(law_arg: str, law) -> list:
    """Crosscheck on generated code that matches the law file: the shipped generated/
    when it is current, else code generated into a temporary folder."""
    from derive import pipeline
    from sleigh.analysis import crosscheck
    from sleigh.core import registry

    try:
        entry = registry.find(law.name)
        current = entry.data.get("sha256") == pipeline.inputs_digest(law) and \
            Path(entry.data.get("law_file", "")).name == law.path.name
    except SleighError:
        current = False
    if current:
        return crosscheck.crosscheck(law.name)
    with tempfile.TemporaryDirectory(prefix="sleigh-verify-") as tmp:
        # verify reports the mismatches itself; the numeric checks still run
        pipeline.generate([str(law.path)], Path(tmp), allow_mismatch=True)
        return crosscheck.crosscheck(law.name, path=[tmp])


def cmd_verify(args) -> int:
    import time

    start = time.monotonic()             # the budget counts from here (imports included)
    from derive.verify.decide import UNKNOWN, verify_law

    all_ok = True
    any_unknown = False
    out_json = []
    if not args.law:                       # no law named: every shipped law
        from derive.law.format import shipped_laws

        args.law = shipped_laws()
    budget = getattr(args, "timeout", None)
    deadline = None if budget is None else start + budget
    for law_arg in args.law:
        if deadline is None:
            law, _model, results = verify_law(law_arg)
        else:                              # one budget for the whole command
            left = max(deadline - time.monotonic(), 0.01)
            law, _model, results = verify_law(law_arg, timeout=left)
            for r in results:
                if r.status == UNKNOWN:
                    r.detail = f"unknown within the budget ({budget:g} s)"
        unknown = [r for r in results if r.status == UNKNOWN]
        any_unknown |= bool(unknown)
        results_done = [r for r in results if r.status != UNKNOWN]
        checks = _numeric_checks(law_arg, law) if args.numeric else []
        by_id: dict = {}
        for c in checks:
            by_id.setdefault(c.id, []).append(c)
        failed_numeric = [c for c in checks if c.ok is False]
        ok = all(r.ok for r in results_done) and not failed_numeric
        all_ok &= ok
        rows = []
        for r in results:
            d = r.as_dict()
            if args.numeric:
                d["numeric"] = [c.as_dict() for c in by_id.get(r.id, [])]
            rows.append(d)
        if args.json:
            if len(args.law) == 1:
                out_json = rows
            else:
                out_json.append({"law": law.name, "claims": rows, "ok": ok})
            continue
        n = {s: sum(r.status == s for r in results) for s in _STATUS}
        summary = (f"{law.name}: {len(results)} claims, {n['proved']} proved, {n['refuted']} "
                   f"refuted, {n['not_checkable']} not checkable"
                   + (f", {len(unknown)} unknown within the budget ({budget:g} s)"
                      if unknown else "") + "; "
                   + ("every status as the law file expects" if all(r.ok for r in results)
                      else "every finished claim as the law file expects"
                      if all(r.ok for r in results_done)
                      else f"{sum(not r.ok for r in results_done)} NOT as expected"))
        if args.numeric:
            passed = sum(c.ok is True for c in checks)
            skipped = sum(c.ok is None for c in checks)
            summary += (f"; numeric checks: {passed} passed, {len(failed_numeric)} failed, "
                        f"{skipped} skipped")
        if args.summary:
            print(summary)
            continue
        width = max([len(r.id) for r in results] + [5])
        print(f"{law.name}: {' '.join(law.summary.split())}")
        print(f"{'claim':<{width}}  {'status':<13}  {'expected':<13}  {'paper':<22}  reason")
        for r in results:
            flag = "" if r.ok or r.status == UNKNOWN else "  <-- expected " + \
                _STATUS[r.claim.expected]
            reason = r.detail or r.claim.note     # the verdict's reason, not the note
            print(f"{r.id:<{width}}  {_STATUS[r.status]:<13}  {_STATUS[r.claim.expected]:<13}  "
                  f"{_short(r.claim.paper, 22):<22}  {_short(reason, 110)}{flag}")
            for c in by_id.get(r.id, []):
                state = {True: "passed", False: "FAILED", None: "skipped"}[c.ok]
                print(f"{'':<{width}}  numeric {state}: {_short(c.detail, 120)}")
        print(summary)
    if args.json:
        print(json.dumps(out_json, indent=2))
    if not all_ok:
        return 1
    return EXIT_BUDGET if any_unknown else 0


def cmd_invariants(args) -> int:
    import time

    start = time.monotonic()             # the budget counts from here (imports included)
    import derive
    from derive import search
    from derive.progress import PROGRESS

    if args.report:
        return _invariants_report(args, start)
    if args.law is None:
        raise SleighError("invariants: name a law (a shipped name or a .toml path); without one "
                          "only --report works (every shipped law)")
    budget = args.timeout
    law = derive.load_law(args.law)
    model = derive.derive(law)
    forms = [args.form] if args.form else None
    if forms:
        model.form(args.form)
    # the budget counts the derivation too (it is not interrupted)
    left = None if budget is None else max(budget - (time.monotonic() - start), 0.01)
    with PROGRESS.use(options.Progress(label=f"{law.name}: search")):
        rep = search.search(model, degree=args.degree, trig_order=args.trig_order,
                            depth=args.depth, forms=forms, max_terms=args.max_terms,
                            timeout=left)
    status = EXIT_BUDGET if rep.unfinished else 0
    if args.json:
        print(json.dumps([f.as_dict() for f in rep.findings]
                         + [{"kind": "unknown", "stage": st,
                             "detail": f"unknown within the budget ({budget:g} s)"}
                            for st in rep.unfinished], indent=2))
        return status
    s = rep.settings
    print(f"{law.name}: search in the {', '.join(s['forms'])} form(s), degree <= {s['degree']}, "
          f"trigonometric order <= {s['trig_order']}, conditions to depth {s['depth']}")
    if not rep.findings:
        print("  nothing found" + (" in the stages that finished" if rep.unfinished else ""))
    for f in rep.findings:
        cond = ", ".join(f.conditions_text()) or "any parameters"
        what = f.as_dict()["expression"] or f.detail
        print(f"  {f.kind.replace('_', ' '):<20} {what}   [{cond}]")
        if f.expr is not None and f.detail:
            print(f"  {'':<20} {_short(f.detail, 110)}")
    for note in rep.notes:
        print(f"  note: {note}")
    for st in rep.unfinished:
        print(f"  {st}: unknown within the budget ({budget:g} s)")
    return status


def _invariants_report(args, start: float) -> int:
    """``--report``: the search as an explicit step, stored in ``<folder>/<law>/search.json``
    and shown in that law's REPORT.md. Without a law: every shipped law whose stored result
    is missing or stale, at the settings of `make search`; with ``--check`` nothing is run,
    only listed (exit 1 when any is stale)."""
    import time

    import derive
    from derive import pipeline, search
    from derive.progress import PROGRESS
    from derive.search import store as search_store

    budget = args.timeout
    deadline = None if budget is None else start + budget

    def store(law, settings=None, model=None, why=None) -> tuple[dict | None, int]:
        """Search (within what is left of the budget) and store: (data, exit status)."""
        model = model or derive.derive(law)
        settings = settings or pipeline.search_settings(model)
        if why is not None:
            print(f"{law.name}: {why}; "
                  + ("searching ..." if settings["forms"] else "not searched"), flush=True)
        for d in search.report_skipped(model):
            if d["form"] not in settings["forms"]:
                print(f"{law.name}: {d['form']} form skipped ({d['reason']}); stored as "
                      "skipped", flush=True)
        if not settings["forms"]:
            print(f"{law.name}: every form skipped; the stored result records it as skipped, "
                  "not as nothing found", flush=True)
        elif deadline is not None:
            with PROGRESS.use(options.Progress(label=f"{law.name}: search")):
                data, unfinished = search_store.run_within(
                    model, settings, max(deadline - time.monotonic(), 0.01))
            if data is None:
                for st in unfinished:
                    print(f"{law.name}: {st}: unknown within the budget ({budget:g} s)")
                print(f"{law.name}: nothing stored", flush=True)
                return None, EXIT_BUDGET
        with PROGRESS.use(options.Progress(label=f"{law.name}: search")):
            return pipeline.store_search(law, folder, settings, model=model), 0

    folder = Path(args.out) if args.out else pipeline.GENERATED_DIR
    if args.law is None:
        if args.out:
            raise SleighError("invariants --report --out: name the law generated into that folder")
        stale = pipeline.stale_searches(folder)
        if args.check:
            for name, why in stale:
                print(f"{name}: {why}")
            if stale:
                print("search results are stale: run make search", file=sys.stderr)
                return 1
            print("search results are up to date")
            return 0
        if not stale:
            print("search results are up to date")
        status = 0
        for name, why in stale:
            status = max(status, store(derive.load_law(name), why=why)[1])
        return status
    if args.check:
        raise SleighError("invariants --check: only without a law (checks every shipped law)")
    law = derive.load_law(args.law)
    model = derive.derive(law)
    settings = pipeline.search_settings(model)
    settings.update(degree=args.degree, trig_order=args.trig_order, depth=args.depth,
                    max_terms=args.max_terms)
    if args.form:
        model.form(args.form)
        settings["forms"] = [args.form]
    elif not settings["forms"]:          # too large for `make search`: the default form
        settings["forms"] = ["dimensionless"] if model.dimensionless is not None \
            else ["dimensional"]
    data, status = store(law, settings, model)
    if data is not None:
        print(f"{law.name}: {len(data['findings'])} finding(s) stored in "
              f"{folder / law.name / 'search.json'}; REPORT.md rewritten")
    return status


def search_max_terms() -> int:
    # the default of derive.search, without importing sympy when the CLI starts
    return 4


def _seconds():
    return number_option("--timeout", positive=True)


def _count(name: str, *, zero: bool = False, most: int | None = None):
    return number_option(name, positive=True, whole=True, zero=zero, most=most)


def register(sub) -> None:
    p = sub.add_parser("verify", help="prove or refute the paper's claims about a law "
                       "(exit 1 unless every claim has the status its law file expects)")
    p.add_argument("law", nargs="*", help="law name(s) or .toml path(s) (default: every "
                   "shipped law, as found in derive/laws/)")
    p.add_argument("--numeric", action="store_true",
                   help="also cross-check integrals, invariant relations, Lyapunov functions, "
                   "involutions and densities numerically on the generated code")
    p.add_argument("--json", action="store_true",
                   help='a list of {"id", "kind", "status", "detail"}')
    p.add_argument("--summary", action="store_true", help="one line per law")
    p.add_argument("--timeout", type=_seconds(), metavar="S",
                   help="a budget in seconds for the whole command: a claim not decided by "
                   "then is 'unknown within the budget (S s)'; the claims decided keep their "
                   f"verdicts (exit {EXIT_BUDGET} when that is all that went wrong)")
    p.set_defaults(func=cmd_verify)

    p = sub.add_parser("invariants", help="search first integrals, invariant relations, "
                       "densities and symmetries of a law, with the conditions on parameters")
    p.add_argument("law", nargs="?", help="a law name or a .toml path (with --report it may be "
                   "left out: every shipped law whose stored result is stale)")
    p.add_argument("--degree", type=_count("--degree", most=6), default=2,
                   help="highest degree in the state (default 2)")
    p.add_argument("--trig-order", type=_count("--trig-order", zero=True, most=6), default=2,
                   help="highest harmonic of the time coefficients (default 2)")
    p.add_argument("--depth", type=_count("--depth", zero=True), default=2,
                   help="how many conditions on the parameters to combine (default 2)")
    p.add_argument("--max-terms", type=_count("--max-terms"), default=search_max_terms(),
                   help="branch only on conditions g = 0 whose factor g has at most this many "
                   f"terms (default {search_max_terms()})")
    p.add_argument("--form", choices=("dimensional", "dimensionless"))
    p.add_argument("--json", action="store_true",
                   help="each finding with its expression and conditions as sympy strings")
    p.add_argument("--report", action="store_true",
                   help="store the result in the generated folder (search.json) and show it in "
                   "the law's REPORT.md")
    p.add_argument("--out", help="with --report: the folder the law was generated into "
                   "(default: the repository's generated/)")
    p.add_argument("--check", action="store_true",
                   help="with --report and no law: only list the shipped laws whose stored "
                   "search result is stale (exit 1 if any)")
    p.add_argument("--timeout", type=_seconds(), metavar="S",
                   help="a budget in seconds: the search stops cleanly, keeps the findings of "
                   "the stages that finished and prints 'unknown within the budget (S s)' for "
                   f"each other one (exit {EXIT_BUDGET}); with --report nothing is stored for a "
                   "law it stopped")
    p.set_defaults(func=cmd_invariants)
