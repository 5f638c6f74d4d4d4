"""The sub-commands of the CLI beyond laws, derive and generate: each module below has a
``register(subparsers)`` that adds its commands; every command function returns an exit
status. Imported only when the parser is built."""

from sleigh.cli import analysis as cli_analysis
from sleigh.cli import asymptotics as cli_asymptotics
from sleigh.cli import chart as cli_chart
from sleigh.cli import continuation as cli_continuation
from sleigh.cli import dynamics as cli_dynamics
from sleigh.cli import invariants as cli_invariants
from sleigh.cli import optimize as cli_optimize
from sleigh.cli import reproduce as cli_reproduce

#: (poincare, growth, diffusion, scattering, figure), (simulate, lyapunov), (verify,
#: invariants), (asymptotics), (chart), (continue), (reproduce), (optimize)
REGISTER = [cli_analysis.register, cli_dynamics.register, cli_invariants.register,
            cli_asymptotics.register,
            cli_chart.register, cli_continuation.register, cli_reproduce.register, cli_optimize.register]
