"""What an item of the reproduction returns (docs/reproduce.md): its numbers, each with the
paper's value, the measured one, its uncertainty and a status, and its PNG figures."""

from __future__ import annotations

import math
from pathlib import Path

from sleigh.core.errors import SleighError


def number(name: str, tex: str, measured, uncertainty, *, paper=None, paper_text=None,
           tol=None, rule: str = "", status: str | None = None, note: str = "") -> dict:
    """One measured number. With ``paper`` (a float) and ``tol`` the status is computed:
    ``agrees`` if ``|measured - paper| <= tol``; ``status`` given overrides it (for the
    paper's qualitative statements, with ``paper_text`` saying what it states)."""
    measured = None if measured is None else float(measured)
    uncertainty = None if uncertainty is None else float(uncertainty)
    if status is None:
        if paper is None:
            status = "none"
        elif measured is None or not math.isfinite(measured):
            status = "differs"
        else:
            status = "agrees" if abs(measured - float(paper)) <= float(tol) else "differs"
    if status not in ("agrees", "differs", "none"):
        raise SleighError(f"number {name}: status {status!r}")
    return {"name": name, "tex": tex, "paper": None if paper is None else float(paper),
            "paper_text": paper_text if paper_text is not None else
            ("gives none" if paper is None else f"{paper:g}"),
            "measured": measured, "uncertainty": uncertainty, "tolerance": tol,
            "rule": rule, "status": status, "note": note}



def save_png(fig, out: Path, name: str) -> str:
    from sleigh.plotting.base import pyplot, save_figure

    save_figure(fig, str(out / name))
    pyplot().close(fig)
    return name
