"""One entry point for every model: solve a validated condition, and name the settings it was solved with.

The store, the job queue, the API and the CLI all call these, so a result means the same everywhere.
"""

from __future__ import annotations

from .conditions import LiftingCondition, Op3Condition, ReducedCondition, stable_hash
from .problems.reduced_bsb import reduced_problem


def solve(condition: ReducedCondition | Op3Condition | LiftingCondition, warm: dict | None = None) -> dict:
    """Solve one condition; a solver failure is a result with `success: false`, never an exception."""
    if isinstance(condition, ReducedCondition):
        problem = reduced_problem()
        mech = problem.mech
        raw = problem.solve(
            condition.torque_scale * mech.tau_ref, condition.bos_scale * mech.bos_ref, condition.mass,
            condition.direction,
        )
        result = problem.result(raw)
    elif isinstance(condition, Op3Condition):
        from .problems.op3_bsb import solve_op3

        result = solve_op3(condition, warm)
    else:
        from .problems.lifting import solve_lifting

        result = solve_lifting(condition)
    return stamp(result, condition, settings(condition.model))


def stamp(result: dict, condition, solver_settings: dict) -> dict:
    """A result with the condition and the hash of the settings it was solved with: its storage key."""
    return {**result, "condition": condition.key(), "settings_hash": stable_hash(solver_settings)}


def settings(model: str) -> dict:
    """The solver settings of `model`'s results: part of every storage key."""
    if model == "reduced":
        return reduced_problem().settings()
    if model == "op3":
        from .problems.op3_bsb import settings as op3_settings

        return op3_settings()
    if model == "lifting":
        from .problems.lifting import lifting_settings

        return lifting_settings()
    raise KeyError(f"unknown model {model!r}")


def settings_hash(model: str) -> str:
    return stable_hash(settings(model))
