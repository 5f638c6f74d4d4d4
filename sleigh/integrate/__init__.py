"""The integration layer: one vocabulary (:mod:`sleigh.integrate.base`) and the integrators
on the generated code: scipy and CVODES (:mod:`sleigh.integrate.adaptive`), the fixed-step
RK ensemble (:mod:`sleigh.integrate.ensemble`) and the stack of trajectories behind the
analyses (:mod:`sleigh.integrate.flow`). See docs/architecture.md.

    from sleigh.integrate import solve, solve_casadi, solve_ensemble, OK, BLOWUP
"""

from sleigh.integrate.adaptive import (
    extended_casadi,
    extended_jacobian,
    extended_rhs,
    solve,
    solve_casadi,
    solve_raw,
    time_derivative,
)
from sleigh.integrate.base import (
    ATOL,
    BLOWUP,
    DEFAULT_BLOWUP,
    EXPLICIT,
    FAILED,
    IMPLICIT,
    METHOD,
    NAN,
    OK,
    RTOL,
    STATUS_NAMES,
    Solution,
    Status,
    batch_of,
    check_finite,
    check_method,
    module_of,
    period_of,
    whole_number,
)
from sleigh.integrate.ensemble import solve_ensemble

__all__ = ["ATOL", "BLOWUP", "DEFAULT_BLOWUP", "EXPLICIT", "FAILED", "IMPLICIT", "METHOD", "NAN",
           "OK", "RTOL", "STATUS_NAMES", "Solution", "Status", "batch_of", "check_finite", "check_method",
           "extended_casadi", "extended_jacobian", "extended_rhs", "module_of", "period_of",
           "solve", "solve_casadi", "solve_ensemble", "solve_raw", "time_derivative",
           "whole_number"]
