"""sleigh: numerics on code generated from the derivation (numpy, scipy, CasADi).

    import sleigh
    s = sleigh.load("transverse", alpha=0.5, delta=0.3, mu=0.64, J=0.25)
    s.rhs(0.0, [0.0, 0.3])

This package never imports sympy or derive (the CLI's derive commands excepted).
"""

from sleigh.core.errors import ParameterError, SleighError
from sleigh.core.registry import entries as _entries
from sleigh.core.system import System, load


def laws(path=None) -> dict[str, str]:
    """Name -> summary of every generated law (shipped, and in ``path`` / SLEIGH_PATH)."""
    return {name: e.summary for name, e in sorted(_entries(path).items())}


_LAZY = {"chart": "sleigh.charts", "lyapunov_spectrum": "sleigh.analysis.lyapunov",
         "solve": "sleigh.integrate.adaptive", "solve_casadi": "sleigh.integrate.adaptive",
         "solve_ensemble": "sleigh.integrate.ensemble", "reproduce": "sleigh.paper",
         "optimize_gait": "sleigh.optimize", "optimize_steer": "sleigh.optimize",
         "continuation": "sleigh.analysis.continuation"}


def __getattr__(name):
    """Numerical entry points, imported on first use (``sleigh.lyapunov_spectrum``, ...)."""
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'sleigh' has no attribute {name!r}")


__all__ = ["ParameterError", "SleighError", "System", "laws", "load", *_LAZY]
