"""Analysis commands of the CLI. Each entry of REGISTER adds one sub-command to the parser
(``register(subparsers)``); the command's function returns an exit status."""

REGISTER: list = []

from . import cli_analysis  # noqa: E402,F401  (poincare, growth, diffusion, scattering, figure)
from .cli_dynamics import register as _dynamics  # noqa: E402,F401  (simulate, lyapunov)
from .cli_invariants import register as _invariants  # noqa: E402,F401  (verify, invariants)
