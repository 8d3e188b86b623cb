"""bsb-explorer: balanced state boundaries of a humanoid holding an object.

The public surface is small: validated conditions, one `solve` for every model, and the sweeps.
"""

from .conditions import LiftingCondition, Op3Condition, ReducedCondition
from .engine import settings, solve
from .sweeps import sweep_reduced, table1

__all__ = ["LiftingCondition", "Op3Condition", "ReducedCondition", "settings", "solve", "sweep_reduced", "table1"]
__version__ = "0.1.0"
