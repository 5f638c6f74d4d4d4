"""What of a law file may reach generated code, and in which form (docs/laws.md, "Names";
DESIGN.md, "Trust").

* Identifiers (the law's name, its parameters, the dimensionless time, state, parameters
  and position, the names of points, rotors and bodies, the ``symbols`` of a claim) pass
  one validator, :func:`name_problem`: an ASCII Python identifier of at most
  :data:`MAX_NAME` characters, not a keyword, not a builtin, not starting with an
  underscore and not one of the names the generated modules use themselves
  (:data:`CODE_NAMES`).
* Free text (the law file's name, a claim's id and paper label) reaches a generated module
  only inside a docstring, through :func:`doc_text`, which cannot end the string.

derive.codegen.codecheck then checks every emitted module against what the emitters may produce.
"""

from __future__ import annotations

import builtins
import keyword
import unicodedata
from pathlib import Path

#: the repository root (a shipped law is named relative to it)
_REPO_DIR = Path(__file__).resolve().parents[2]

#: the longest name a law may give (a folder, a module constant, a Python identifier)
MAX_NAME = 64

#: names the generated modules use for themselves: the backends, the helpers and module
#: constants and the generated functions (derive.pipeline, derive.codegen.claims; the
#: arguments of the helpers are local to them), and ``registry``, the module next to the
#: law folders
CODE_NAMES = frozenset({
    "numpy", "casadi", "math",
    "LAW", "FORM", "TIME", "STATE", "PARAMETERS", "CONFIGURATION", "PERIOD", "REGION",
    "ACTUATORS", "INPUTS_SHA256", "AUTONOMOUS", "DISSIPATIVE", "DISSIPATION", "CLAIMS",
    "CLAIM_STATUS", "LAWS",
    "rhs", "jacobian", "velocities", "divergence", "actuators", "configuration", "period",
    "parameter_jacobian", "period_gradient",
    "region", "registry",
})

_BUILTINS = frozenset(dir(builtins))


def name_problem(name: object) -> str | None:
    """Why ``name`` cannot be a name of a law (what was expected), or None when it can."""
    if not isinstance(name, str):
        return f"expected a string, got {type(name).__name__}"
    if len(name) > MAX_NAME:
        return f"at most {MAX_NAME} characters, got {len(name)}"
    if not (name.isascii() and name.isidentifier()):
        return "expected ASCII letters, digits and underscores, not starting with a digit"
    if name.startswith("_"):
        return "a name must not start with an underscore"
    if keyword.iskeyword(name) or keyword.issoftkeyword(name):
        return "a Python keyword"
    if name in _BUILTINS:
        return "a Python builtin"
    if name in CODE_NAMES:
        return "a name the generated code uses"
    return None


def shown(text: str, limit: int = 60) -> str:
    """``text`` for a one-line message: its repr (control characters escaped), shortened."""
    s = ascii(text)
    return s if len(s) <= limit else s[: limit - 3] + "..."


def control_problem(text: str) -> str | None:
    """Why free text (a summary, a doc string) is refused, or None: it must not hold
    control characters (escape sequences, line breaks), format characters (bidirectional
    overrides) or line and paragraph separators, which would act on a terminal or hide
    text."""
    for i, ch in enumerate(text):
        if unicodedata.category(ch) in ("Cc", "Cf", "Cs", "Co", "Cn", "Zl", "Zp"):
            return (f"control or format character {ascii(ch)} at position {i} (free text "
                    "is one line of printable characters)")
    return None


def doc_text(text: str) -> str:
    """``text`` as it may stand inside a triple-quoted docstring of generated code: every
    character other than printable ASCII escaped (``unicode_escape``), backslashes doubled
    and ``"`` written ``\\x22``, so it can neither end the string nor hold a line break.
    Printable ASCII text without ``"`` and ``\\`` is unchanged."""
    return text.encode("unicode_escape").decode("ascii").replace('"', "\\x22")


def path_text(path) -> str:
    """A law file's path for a one-line message: as it is when printable, else escaped
    (:func:`display_text`), so a file named with a control or a non-breaking space cannot
    break or blank the line."""
    text = str(path)
    return text if text.isprintable() else display_text(text)


def law_label(law) -> str:
    """How the header names the law file: relative to the repository for shipped laws,
    the bare file name otherwise (so output does not depend on where a user keeps it).
    Free text: a name with anything but printable ASCII, quotes and backslashes is shown
    escaped (derive.law.names.display_text), so it cannot end the header's docstring."""
    try:
        label = law.path.resolve().relative_to(_REPO_DIR).as_posix()
    except ValueError:
        label = law.path.name
    return display_text(label)


def display_text(text: str) -> str:
    """``text`` unchanged when it is printable ASCII without quotes or backslashes, else in
    the escaped form of :func:`doc_text` (for a file name shown in a header or a report)."""
    if text.isascii() and text.isprintable() and not any(c in text for c in "\"\\`"):
        return text
    return doc_text(text).replace("`", "\\x60")


__all__ = ["CODE_NAMES", "MAX_NAME", "control_problem", "display_text", "doc_text",
           "law_label", "name_problem", "path_text", "shown"]
