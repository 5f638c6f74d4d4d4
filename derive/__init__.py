"""derive: from an excitation law to every equation of motion, symbolically (sympy only).

    law = derive.load_law("transverse")
    model = derive.derive(law)
    model.dimensionless.rhs
"""

from derive.errors import DerivationError, LawError
from derive.law.format import Law, law_path, load_law, shipped_laws
from derive.mechanics.model import Constraint, Model, System, derive

__all__ = [
    "Constraint", "DerivationError", "Law", "LawError", "Model", "System", "derive",
    "law_path", "load_law", "shipped_laws",
]
