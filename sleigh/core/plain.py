"""Plain data for JSON: one conversion for the CLI's ``--json`` and the reproduction's
results (docs/architecture.md)."""

from __future__ import annotations

import math

import numpy as np


def to_jsonable(obj):
    """JSON-safe: numpy arrays and scalars to Python, non-finite floats to None, dict keys
    to strings, tuples to lists."""
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.bool_,)):
        return bool(obj)
    return obj
