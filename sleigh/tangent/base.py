"""The tangent layer's common ground: the :class:`PeriodMap` protocol that every backend
implements, and :data:`KMAX`, the most blocks of Lyapunov sums one call may return.

A period map advances states ``y`` (N, n) and tangent frames ``Q`` (N, m, m) by whole
excitation periods of fixed RK8 steps, re-orthonormalising the frame each period and summing
``log |R_ii|`` over blocks of periods. Backends: :class:`sleigh.tangent.numpy_map.NumpyPeriodMap`
(the reference) and :class:`sleigh.tangent.compiled.CompiledPeriodMap` (C); see
docs/architecture.md.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

#: blocks of Lyapunov sums one call of a period map can return (the compiled kernel's table
#: has this many rows; callers group at most this many blocks per call)
KMAX = 32


@runtime_checkable
class PeriodMap(Protocol):
    """Advance ensembles of states and tangent frames by whole periods."""

    name: str  # "numpy" or "compiled"
    n: int  # state dimension
    m: int  # tangent frame size (n, or n + 1 with the time row)
    steps: int  # RK8 steps per period

    def advance(self, y: np.ndarray, Q: np.ndarray, t0, p, h, nper: int, blowup: float,
                block: int | None = None, trace: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                    np.ndarray, np.ndarray]:
        """``nper`` periods from phase ``t0`` with step ``h``: returns ``(y, Q, logsum,
        divint, fail)``; ``logsum`` (N, blocks, m) the sums of ``log |R_ii|`` over each
        block of ``block`` periods (default one block, at most :data:`KMAX`), ``divint``
        the integral of the divergence, ``fail`` the period index (in this call) of the
        first failure or -1. ``block < 0``: no re-orthonormalisation; ``Q`` comes back
        as the product of the tangent maps (the monodromy matrix for ``Q = I``).
        ``trace=True``: a sixth value, the state after each period (N, nper, n), with
        ``nper <= KMAX``."""
        ...

    def restarts(self, starts: np.ndarray, t0, p, h, blowup: float) -> np.ndarray:
        """The one-period map (``Q = I``, no re-orthonormalisation) of each of ``R <= KMAX``
        states per trajectory, ``starts`` (N, R, n), row ``i``'s with its phase, parameters
        and step: (N, R, n), NaN where a period failed; the bits of ``advance(starts[:, r],
        I, t0, p, h, 1, blowup, block=-1)`` where it did not."""
        ...


def one_period(pm, y, t0, p, h, blowup: float) -> np.ndarray:
    """The state after one period of the map ``pm`` from each row of ``y`` (``Q = I``, no
    re-orthonormalisation), NaN where that period failed (not finite, or beyond
    ``blowup``)."""
    M = y.shape[0]
    Q = np.broadcast_to(np.eye(pm.m), (M, pm.m, pm.m)).copy()
    out = pm.advance(y, Q, t0, p, h, 1, blowup, block=-1)
    return np.where((out[4] < 0)[:, None], out[0], np.nan)
