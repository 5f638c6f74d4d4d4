"""Optimal gaits and manoeuvres on the generated CasADi model (docs/optimize.md):
:func:`optimize_gait` and :func:`optimize_steer`."""

from sleigh.optimize.gait import (
    OBJECTIVES,
    GaitProblem,
    GaitResult,
    OptimizationFailed,
    optimize_gait,
    simulate_objective,
)
from sleigh.optimize.steer import SteerProblem, SteerResult, optimize_steer

__all__ = ["OBJECTIVES", "GaitProblem", "GaitResult", "OptimizationFailed", "SteerProblem",
           "SteerResult", "optimize_gait", "optimize_steer", "simulate_objective"]
