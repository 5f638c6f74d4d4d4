"""The commands that work for a law that is not shipped (one generated with ``sleigh generate
PATH --out DIR``): what its REPORT.md and the headers of its modules tell a user to run."""

from __future__ import annotations

import shlex
from pathlib import Path

from derive.law.format import LAWS_DIR
from derive.law.names import display_text


def law_file(law) -> str | None:
    """The law file as a shell word (absolute, quoted where needed), or None for a shipped
    law (derive/laws/). Free text: a name with anything but printable ASCII, quotes and
    backslashes is shown escaped (derive.law.names.display_text), so it can neither end a
    generated module's docstring nor put control characters into a report."""
    path = Path(law.path).resolve()
    if path.parent == LAWS_DIR.resolve():
        return None
    word = shlex.quote(str(path))
    return word if word.isascii() and word.isprintable() and '"' not in word \
        and "\\" not in word and "`" not in word else display_text(str(path))


def own_law_commands(law) -> list[str]:
    """The commands that regenerate, verify and search a law that is not shipped (one
    generated with ``sleigh generate PATH --out DIR``), each run in DIR; none for a shipped
    law (``make generate`` regenerates those)."""
    path = law_file(law)
    if path is None:
        return []
    return [f"sleigh generate {path} --out .", f"sleigh verify {path}",
            f"sleigh invariants {path} --out . --report"]


__all__ = ["law_file", "own_law_commands"]
