"""One entry point for every problem family: solve a validated condition, and name the settings it was
solved with.

The store, the job queue, the API and the CLI all call these, so a result means the same everywhere.
Which solver runs is the condition's family's (`bsb_explorer.registry`).
"""

from __future__ import annotations

from . import registry
from .conditions import Condition, stamp
from .family import resolve


def solve(condition: Condition, warm: dict | None = None, inputs: dict | None = None) -> dict:
    """Solve one condition; a solver failure is a result with `success: false`, never an exception.
    `warm` is an earlier result of a neighbouring condition to start from, where the family uses one;
    `inputs` what the family's solve reads from a store (`Family.inputs`)."""
    family = registry.get(condition.model)
    function = resolve(family.solve)
    result = function(condition, **({"warm": warm} if warm is not None else {}), **(inputs or {}))
    return stamp(result, condition, family.settings())


def settings(model: str) -> dict:
    """The solver settings of `model`'s results: part of every storage key."""
    return registry.settings(model)


def settings_hash(model: str) -> str:
    """The hash of `settings(model)`."""
    return registry.settings_hash(model)
