"""matplotlib for the plots: a file-only backend (the ``plot`` extra), and an atomic save.
The plotting layer is the only part of sleigh that imports matplotlib."""

from __future__ import annotations

import textwrap
from pathlib import Path

from sleigh.core.errors import SleighError

#: the marker of each kind of special point of a continuation (docs/continuation.md)
MARKS = {"LP": "s", "BP": "D", "PD": "^", "NS": "o", "escape": ">"}


def wrap_title(text: str, width_inches: float, fontsize: float) -> str:
    """``text`` broken into lines that fit ``width_inches`` at ``fontsize`` points (an
    average glyph is taken as 0.6 em wide), so a long title is wrapped, never cut off."""
    chars = max(20, int(width_inches * 72 / (0.6 * fontsize)))
    return "\n".join(textwrap.fill(line, chars) for line in str(text).splitlines() or [""])


def set_title(fig, text: str, *, ax=None, fontsize: float = 9) -> None:
    """A title wrapped to its width: of the axes ``ax`` when given, else of the whole figure
    (a suptitle)."""
    if ax is not None:
        width = fig.get_figwidth() * ax.get_position().width
        ax.set_title(wrap_title(text, width, fontsize), fontsize=fontsize)
    else:
        fig.suptitle(wrap_title(text, 0.95 * fig.get_figwidth(), fontsize), fontsize=fontsize)


def save_figure(fig, path: str) -> None:
    """Save a matplotlib figure atomically."""
    from sleigh.core import files

    files.write_with(Path(path).expanduser(),
                     lambda tmp: fig.savefig(tmp, dpi=120, bbox_inches="tight"), suffix=".png")


def pyplot():
    """matplotlib.pyplot with a file-only backend (the plot extra)."""
    try:
        import matplotlib
    except ImportError:
        raise SleighError("--plot needs matplotlib: pip install 'sleigh[plot]'") from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
