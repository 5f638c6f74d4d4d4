"""``sleigh reproduce``: the paper's figures, numbers and errata in one report
(docs/reproduce.md). Thin over :func:`sleigh.paper.reproduce`."""

from __future__ import annotations

import shlex
import sys

from sleigh.cli import options
from sleigh.core.errors import SleighError


def _overrides(pairs) -> dict:
    """``--set LABEL.NAME=VALUE`` (repeatable) as ``{label: {name: value}}``."""
    out: dict = {}
    for text in pairs or []:
        key, sep, value = text.partition("=")
        label, dot, name = key.partition(".")
        if not (sep and dot and label and name and value):
            raise SleighError(f"--set {text}: expected LABEL.NAME=VALUE, e.g. fig20.periods=12")
        out.setdefault(label, {})[name] = value
    return out


def cmd_reproduce(args) -> int:
    from sleigh.paper import reproduce
    from sleigh.paper.runner import select

    select(args.only)  # a bad label: one line, exit 2, before anything is written
    options.check_out_folder("--out", args.out)
    command = "sleigh reproduce " + " ".join(shlex.quote(a) for a in args.argv_echo)
    run = reproduce(args.out, quick=args.quick, only=args.only, jobs=args.jobs,
                    overrides=_overrides(args.set), command=command.strip())
    counts: dict = {}
    for r in run.records:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    summary = ", ".join(f"{v} {k}" for k, v in sorted(counts.items()))
    print(f"{len(run.records)} items ({summary}; {len(run.records) - len(run.computed)} "
          f"cached) in {run.seconds:.1f} s")
    if run.failed:
        print(f"failed: {', '.join(run.failed)}", file=sys.stderr)
    if run.math_unrendered:
        print(f"{len(run.math_unrendered)} formula(s) could not be rendered and are shown as "
              "code", file=sys.stderr)
    print(f"report: {run.out / 'index.html'} (open it in a browser), {run.out / 'REPORT.md'}, "
          f"{run.out / 'results.json'}")
    return 1 if run.failed else 0


def register(sub) -> None:
    """Add ``reproduce`` to the ``sleigh`` parser."""
    p = sub.add_parser("reproduce", help="reproduce the paper: every figure, number and "
                       "erratum in one report",
                       description="Run the catalogue of the paper's figures and numbers and "
                       "write DIR/index.html, DIR/REPORT.md, DIR/results.json and one PNG per "
                       "figure. Items whose inputs did not change since the last run into DIR "
                       "are reused. Exit status 1 if an item failed.")
    p.add_argument("--out", default="build/paper", help="output folder (default build/paper)")
    p.add_argument("--quick", action="store_true",
                   help="reduced resolution and length (a minute or so)")
    p.add_argument("--only", metavar="LABEL,...",
                   help="run only these items (comma-separated labels: fig20, spectrum, ...)")
    p.add_argument("--jobs", type=options.number_option("--jobs", positive=True, whole=True),
                   default=1, help="items in this many processes (default 1)")
    p.add_argument("--set", action="append", default=[], metavar="LABEL.NAME=VALUE",
                   help="change one setting of one item, e.g. fig20.periods=12 (repeatable)")
    p.add_argument("--list", action="store_true", help="list the items and exit")
    p.set_defaults(func=_dispatch)


def _dispatch(args) -> int:
    if args.list:
        from sleigh.paper.catalogue import ITEMS

        for item in ITEMS:
            print(f"{item.label:<11} {item.kind:<8} {item.title}")
        return 0
    echo = []
    if args.out != "build/paper":
        echo += ["--out", args.out]
    if args.quick:
        echo.append("--quick")
    if args.only:
        echo += ["--only", args.only]
    if args.jobs != 1:
        echo += ["--jobs", str(args.jobs)]
    for s in args.set:
        echo += ["--set", s]
    args.argv_echo = echo
    return cmd_reproduce(args)
