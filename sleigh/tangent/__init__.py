"""The tangent layer: period maps of the variational equations, behind one protocol
(:class:`PeriodMap`) with a numpy backend (:mod:`sleigh.tangent.numpy_map`) and a compiled
one (:mod:`sleigh.tangent.compiled`, split into :mod:`~sleigh.tangent.casadi_step`,
:mod:`~sleigh.tangent.c_emitter` and :mod:`~sleigh.tangent.toolchain`); the integration
core of the analyses (:mod:`sleigh.tangent.sampled`), the variational equations of the
stroboscopic map (:mod:`sleigh.tangent.variational`) and the choice of the steps per period
from an error estimate on the ensemble (:mod:`sleigh.tangent.accuracy`). See
docs/architecture.md and docs/performance.md.
"""

from __future__ import annotations

import warnings

from sleigh.core.errors import SleighError
from sleigh.tangent.base import KMAX, PeriodMap
from sleigh.tangent.numpy_map import NumpyPeriodMap

__all__ = ["KMAX", "NumpyPeriodMap", "PeriodMap", "period_map"]


def period_map(system, *, steps: int, time_direction: str = "exact", backend: str = "auto",
               threads: int | None = None):
    """The object that advances ensembles by whole periods for the given backend."""
    if backend not in ("auto", "numpy", "compiled"):
        raise SleighError(f"backend: expected auto, numpy or compiled, got {backend!r}")
    if time_direction not in ("exact", "tangent"):
        raise SleighError(f"time_direction: expected exact or tangent, got {time_direction!r}")
    if backend in ("auto", "compiled"):
        from sleigh.tangent import compiled

        reason = compiled.unavailable_reason()
        if reason is None:
            try:
                return compiled.CompiledPeriodMap(system, steps=steps,
                                                  time_direction=time_direction,
                                                  threads=threads)
            except (SleighError, RuntimeError, OSError) as exc:
                if backend == "compiled":
                    raise SleighError(f"backend='compiled' failed: {exc}") from None
                warnings.warn(f"compiled backend unavailable ({exc}); using numpy",
                              RuntimeWarning, stacklevel=3)
        elif backend == "compiled":
            raise SleighError(f"backend='compiled' is not available: {reason}")
    return NumpyPeriodMap(system, steps=steps, time_direction=time_direction)
