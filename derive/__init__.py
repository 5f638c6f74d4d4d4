"""derive: from an excitation law to every equation of motion, symbolically (sympy only).

    law = derive.load_law("transverse")
    model = derive.derive(law)
    model.dimensionless.rhs
"""

from .errors import DerivationError, LawError
from .law import Law, law_path, load_law, shipped_laws
from .model import Constraint, Model, System, derive

__all__ = [
    "Constraint", "DerivationError", "Law", "LawError", "Model", "System", "derive",
    "law_path", "load_law", "shipped_laws",
]
