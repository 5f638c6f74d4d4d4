"""The core layer: errors, the registry of generated laws and :class:`System` (one law, one
form, parameters bound). It imports nothing else of sleigh; see docs/architecture.md."""

from sleigh.core.errors import ParameterError, SleighError
from sleigh.core.system import System, load

__all__ = ["ParameterError", "SleighError", "System", "load"]
