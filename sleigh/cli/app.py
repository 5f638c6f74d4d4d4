"""The ``sleigh`` command: a thin layer over the API.

Errors a user can make print one line on stderr and exit with status 2, no traceback.
Commands that derive (``derive``, ``generate``, ``verify``) import derive lazily, so the
numeric commands start without sympy.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tomllib
from pathlib import Path

from sleigh.core.errors import SleighError

EXIT_USAGE = 2


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")

    def add_argument(self, *names, **kw):
        """As argparse's; the help of an option whose type is a checked number
        (:func:`sleigh.cli.options.number_option`) also says what values it takes."""
        constraint = getattr(kw.get("type"), "constraint", None)
        if constraint and kw.get("help") != argparse.SUPPRESS and \
                constraint not in (kw.get("help") or ""):
            kw["help"] = f"{kw['help']}; {constraint}" if kw.get("help") else constraint
        return super().add_argument(*names, **kw)


def _user_errors():
    """Exception classes that are a user's mistake (derive's only if it is importable)."""
    errs = [SleighError]
    try:
        from derive.errors import LawError
        errs.append(LawError)
    except ImportError:  # runtime without derive
        pass
    return tuple(errs)


# ---------------------------------------------------------------- laws
def cmd_laws(args) -> int:
    from sleigh.core import registry

    rows = {}
    laws_dir = Path(__file__).resolve().parent.parent / "derive" / "laws"
    for p in sorted(laws_dir.glob("*.toml")):
        try:
            head = tomllib.loads(p.read_text()).get("law", {})
            rows[p.stem] = (" ".join(str(head.get("summary", "")).split()), "shipped, not generated")
        except (tomllib.TOMLDecodeError, UnicodeDecodeError):
            rows[p.stem] = ("(unreadable law file)", "shipped")
    for name, e in registry.entries(args.path).items():
        kind = "generated" if e.folder == registry.shipped_folder() else f"generated in {e.folder}"
        rows[name] = (e.summary, f"{kind}: {', '.join(e.forms)}")
    if args.json:
        print(json.dumps([{"name": n, "summary": s, "status": k} for n, (s, k) in sorted(rows.items())],
                         indent=2))
        return 0
    shown = {printable(n): printable(s) for n, (s, _kind) in rows.items()}
    width = max(len(n) for n in shown) if shown else 0
    for name, summary in sorted(shown.items()):
        print(f"{name:<{width}}  {summary}")
    return 0


def printable(text: str) -> str:
    """``text`` safe for a terminal: every control, format (bidirectional overrides ...) or
    unassigned character written as its escape (``\\x1b``, ``\\u202e``), so that a summary
    read from a generated folder cannot move the cursor, retitle the window or hide text."""
    import unicodedata

    out = []
    for ch in str(text):
        if unicodedata.category(ch)[0] in "CZ" and ch != " ":
            out.append(ch.encode("unicode_escape").decode("ascii"))
        else:
            out.append(ch)
    return "".join(out)


# ---------------------------------------------------------------- derive
def cmd_derive(args) -> int:

    import derive
    from derive.mechanics.notes import law_notes

    law = derive.load_law(args.law)
    model = derive.derive(law)
    _print_notes(law_notes(law, model))
    form = args.form or ("dimensionless" if model.dimensionless is not None else "dimensional")
    system = model.form(form)
    if args.json:
        print(json.dumps(system_json(system), indent=2))
        return 0
    print(format_system(law, system, latex=args.latex))
    return 0


def system_json(system) -> dict:
    import sympy as sp

    s = sp.sstr
    return {
        "form": system.form,
        "state": [str(x) for x in system.state],
        "time": str(system.time),
        "parameters": [str(p) for p in system.parameters],
        "rhs": [s(e) for e in system.rhs],
        "velocities": {k: s(v) for k, v in system.velocities.items()},
        "configuration": [s(e) for e in system.configuration],
        "configuration_state": [str(x) for x in system.configuration_state],
        "divergence": s(system.divergence),
        "period": s(system.period) if system.period is not None else None,
        "region": [str(c) for c in system.region],
    }


def format_system(law, system, *, latex: bool = False) -> str:
    from derive.report.present import format_system as fmt

    return fmt(law, system, latex=latex)


# ---------------------------------------------------------------- generate
def cmd_generate(args) -> int:
    from derive import pipeline
    from sleigh.cli import options

    if args.check:
        return _check_generated(args, pipeline)
    out = options.check_out_folder("--out", args.out) if args.out else None
    models: dict = {}
    try:
        folder, names = pipeline.generate(args.laws or None, out,
                                         allow_mismatch=args.allow_mismatch, derived=models)
    except pipeline.invariants.ClaimMismatch as exc:   # nothing was written
        _print_model_notes(models)
        for line in exc.lines:
            print(line, file=sys.stderr)
        print(f"sleigh generate: {len(exc.lines)} claim(s) without the status the law file "
              "expects; nothing written (fix the law or derive/, or pass --allow-mismatch)",
              file=sys.stderr)
        return 1
    _print_model_notes(models)
    print(f"generated {', '.join(names)} into {folder}")
    if args.allow_mismatch:
        _say_allowed_mismatches(args.laws, folder, pipeline)
    if args.out:
        more = f" (likewise {', '.join(names[1:])})" if len(names) > 1 else ""
        print(f"use it with sleigh.load({names[0]!r}, path={str(folder)!r}){more} or "
              f"SLEIGH_PATH={folder}")
    return 0


def _print_notes(lines) -> None:
    """Notes on a law (derive.mechanics.notes): one line each on stderr; they do not change the exit
    status."""
    for line in lines:
        print(f"sleigh: note: {line}", file=sys.stderr)


def _print_model_notes(models: dict) -> None:
    from derive.mechanics.notes import law_notes

    for model in models.values():
        _print_notes(law_notes(model.law, model))


def _say_allowed_mismatches(targets, folder, pipeline) -> None:
    """With --allow-mismatch: each mismatch that was written anyway, from the registry."""
    import derive

    entries = pipeline.read_registry(folder)
    lines = [line for law in map(derive.load_law, targets or derive.shipped_laws())
             for line in pipeline.invariants.mismatches(
                 law, entries.get(law.name, {}).get("claims", {}))]
    for line in lines:
        print(f"{line} (allowed by --allow-mismatch)", file=sys.stderr)
    if lines:
        print(f"sleigh generate: {len(lines)} claim(s) without the status the law file "
              "expects, written anyway (--allow-mismatch); REPORT.md lists them under "
              "'Claims without the expected status'", file=sys.stderr)


def _check_generated(args, pipeline) -> int:
    """``generate --check``: regenerate in memory and compare with the folder (``--out`` or
    generated/); with laws named, only what generating those laws there would write."""
    folder = Path(args.out).expanduser() if args.out else pipeline.GENERATED_DIR
    if not folder.is_dir():
        what = "is a file" if folder.exists() else "does not exist"
        raise SleighError(f"--out {args.out}: {what}; expected a folder written by "
                          "sleigh generate --out")
    problems = pipeline.check(folder, args.laws or None)
    shown = "generated/" if folder == pipeline.GENERATED_DIR else str(folder)
    laws = f" for {', '.join(args.laws)}" if args.laws else ""
    if problems:
        print("\n".join(problems))
        again = " ".join(["sleigh generate", *args.laws] + (["--out", str(folder)]
                                                            if args.out else []))
        fix = "run make generate" if not args.out and not args.laws else f"run {again}"
        print(f"{shown} is stale{laws}: {fix}", file=sys.stderr)
        return 1
    print(f"{shown} is up to date{laws}")
    return 0


# ---------------------------------------------------------------- main
def build_parser() -> argparse.ArgumentParser:
    ap = _Parser(prog="sleigh", description="Chaplygin sleigh with a time-varying mass "
                 "distribution: derivation, invariants and numerics.")
    sub = ap.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("laws", help="name and summary of every law, shipped or generated")
    p.add_argument("--path", action="append", help="extra folder written by sleigh generate --out")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_laws)

    p = sub.add_parser("derive", help="derive a law and print its equations")
    p.add_argument("law", help="a shipped law name or a path to a .toml file")
    p.add_argument("--form", choices=("dimensional", "dimensionless"))
    p.add_argument("--latex", action="store_true", help="print LaTeX")
    p.add_argument("--json", action="store_true", help="machine-readable, sympy-parsable strings")
    p.set_defaults(func=cmd_derive)

    p = sub.add_parser("generate", help="derive and generate numpy and CasADi code")
    p.add_argument("laws", nargs="*", help="law names or .toml paths (default: every shipped law)")
    p.add_argument("--out", help="folder to write into (default: the repository's generated/); "
                   "laws generated there before stay listed in its registry and manifest")
    p.add_argument("--check", action="store_true",
                   help="regenerate in memory and diff against the folder (--out, default "
                   "generated/) instead of writing; with laws named, check only those laws")
    p.add_argument("--allow-mismatch", action="store_true",
                   help="write even when a claim does not get the status its law file expects "
                   "(each is listed, and REPORT.md lists it as a mismatch); without it such "
                   "a claim is one line on stderr, nothing is written and the exit status is 1")
    p.set_defaults(func=cmd_generate)

    for register in _extra_commands():
        register(sub)
    return ap


def _extra_commands():
    """Analysis and invariant commands, each a function that adds its sub-parser."""
    from sleigh.cli.commands import REGISTER

    return REGISTER


def main(argv=None) -> int:
    try:
        ap = build_parser()
        args = ap.parse_args(argv)
        try:
            rc = int(args.func(args) or 0)
        except _user_errors() as exc:
            # one line, whatever the message quotes (a file name with a line break in it)
            print(f"sleigh: error: {printable(exc)}", file=sys.stderr)
            return EXIT_USAGE
        sys.stdout.flush()
        return rc
    except KeyboardInterrupt:
        print("sleigh: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # the reader went away (`sleigh simulate --json | head`): stop quietly, as Unix tools
        # do, with the status of a process ended by SIGPIPE
        _silence_stdout()
        return 128 + 13


def _silence_stdout() -> None:
    """Point stdout at /dev/null, so that the interpreter's last flush does not fail again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # stdout is not a real file (in tests)
        pass


if __name__ == "__main__":
    sys.exit(main())
