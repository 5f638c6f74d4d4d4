"""Optimal gaits on the generated CasADi model (docs/optimize.md): :func:`optimize_gait`."""

from sleigh.optimize.gait import (
    OBJECTIVES,
    GaitProblem,
    GaitResult,
    OptimizationFailed,
    optimize_gait,
    simulate_objective,
)

__all__ = ["OBJECTIVES", "GaitProblem", "GaitResult", "OptimizationFailed", "optimize_gait",
           "simulate_objective"]
