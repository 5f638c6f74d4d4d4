"""LaTeX math as SVG, rendered by matplotlib's mathtext: a report page shows formulas
without a browser-side renderer and without the network (docs/reproduce.md)."""

from __future__ import annotations

import io
import re

from sleigh.core.errors import SleighError

# constructs mathtext lacks, mapped to ones it has (sizes of delimiters are cosmetic)
_SUBSTITUTIONS = (
    (re.compile(r"\\[Bb]igg?[lr]?(?![a-zA-Z])"), ""),
    (re.compile(r"\\operatorname\{([^}]*)\}"), r"\\mathrm{\1}"),
    (re.compile(r"\\text\{([^}]*)\}"), r"\\mathrm{\1}"),
    (re.compile(r"\\displaystyle"), ""),
)


def mathtext_source(tex: str) -> str:
    """``tex`` rewritten into the dialect of matplotlib's mathtext (one line)."""
    out = " ".join(tex.split())
    for pattern, repl in _SUBSTITUTIONS:
        out = pattern.sub(repl, out)
    return out


def math_svg(tex: str, *, fontsize: float = 12) -> str:
    """The SVG text of the formula ``tex`` (without ``$``); raises SleighError naming the
    formula where mathtext cannot parse it."""
    from matplotlib import mathtext

    from sleigh.plotting.base import pyplot

    pyplot()  # selects the file-only backend
    from matplotlib.font_manager import FontProperties

    buf = io.BytesIO()
    try:
        mathtext.math_to_image(f"${mathtext_source(tex)}$", buf, format="svg",
                               prop=FontProperties(size=fontsize))
    except (ValueError, RuntimeError) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise SleighError(f"math {tex[:60]!r}: mathtext cannot render it: {first}") from None
    text = buf.getvalue().decode()
    start = text.find("<svg")
    return text[start:] if start >= 0 else text
