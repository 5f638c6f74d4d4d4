"""matplotlib for the plots: a file-only backend (the ``plot`` extra), and an atomic save.
The plotting layer is the only part of sleigh that imports matplotlib."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from sleigh.core.errors import SleighError


def save_figure(fig, path: str) -> None:
    """Save a matplotlib figure atomically."""
    target = Path(path)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=".tmp-", suffix=".png")
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=120, bbox_inches="tight")
        os.replace(tmp, target)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def pyplot():
    """matplotlib.pyplot with a file-only backend (the plot extra)."""
    try:
        import matplotlib
    except ImportError:
        raise SleighError("--plot needs matplotlib: pip install 'sleigh[plot]'") from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
