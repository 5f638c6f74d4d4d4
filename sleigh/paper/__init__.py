"""The paper reproduced in one call: every figure, every number, every erratum, in one
report (docs/reproduce.md).

    import sleigh
    run = sleigh.reproduce("build/paper", quick=True, only=["spectrum", "fig20"])
    run.failed          # labels of the items that failed
    run.records         # one record per item: metadata, figures, numbers, status

The catalogue is :mod:`sleigh.paper.catalogue`, the runner (cache, processes)
:mod:`sleigh.paper.runner`, the report writer :mod:`sleigh.paper.report`. This layer sits
above plotting and below the CLI.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

from sleigh.core.errors import SleighError


@dataclass
class Reproduction:
    """What :func:`reproduce` did: the records of the items, the output folder, the wall
    time and the formulas the page could not render."""

    out: Path
    records: list
    seconds: float
    math_unrendered: list

    @property
    def failed(self) -> list[str]:
        return [r["label"] for r in self.records if r["status"] == "failed"]

    @property
    def computed(self) -> list[str]:
        return [r["label"] for r in self.records if not r.get("cached")]


def _version() -> str:
    try:
        from importlib.metadata import version

        return version("sleigh")
    except Exception:  # not installed: the source tree
        return "source"


def reproduce(out="build/paper", *, quick: bool = False, only=None, jobs: int = 1,
              overrides: dict | None = None, progress="stderr",
              command: str | None = None) -> Reproduction:
    """Run the catalogue (or the items labelled in ``only``) into the folder ``out`` and
    write ``index.html``, ``REPORT.md``, ``results.json`` and one PNG per figure.

    ``quick``: reduced resolution and length; ``jobs``: items in that many processes;
    ``overrides``: ``{label: {setting: value}}``; ``progress``: ``"stderr"`` (a line per
    item), None, or a function of one line of text. Items whose inputs (law, generated code,
    parameters, settings, code) are unchanged since the last run into ``out`` are reused."""
    from sleigh.paper import report, runner

    if int(jobs) != jobs or jobs < 1:
        raise SleighError(f"jobs: expected a whole number >= 1, got {jobs!r}")
    items = runner.select(only)
    for label in overrides or {}:
        if label not in {i.label for i in items}:
            raise SleighError(f"--set {label}.*: {label} is not among the items run")
    out = Path(out).expanduser()
    if out.exists() and not out.is_dir():
        raise SleighError(f"--out {out}: is a file; expected a folder")
    out.mkdir(parents=True, exist_ok=True)
    if progress == "stderr":
        progress = runner._stderr_progress
    start = time.perf_counter()
    records = runner.run(items, out, quick=quick, jobs=int(jobs), overrides=overrides,
                         progress=progress)
    seconds = time.perf_counter() - start
    meta = {"command": command or f"sleigh reproduce --out {out}"
            + (" --quick" if quick else "") + (f" --jobs {jobs}" if jobs > 1 else ""),
            "mode": "quick" if quick else "full", "items": len(records),
            "seconds": seconds, "sleigh_version": _version(),
            "time": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
            "statuses": {s: sum(r["status"] == s for r in records) for s in runner.STATUSES}}
    failed = report.write(out, records, meta)
    return Reproduction(out=out, records=records, seconds=seconds, math_unrendered=failed)


__all__ = ["Reproduction", "reproduce"]
