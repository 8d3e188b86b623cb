"""One simulated push per call, for a condition of either model, or one lifting task's trajectory:
the library side of `bsb-explorer simulate`."""

from __future__ import annotations

from bsb_explorer.conditions import LiftingCondition, Op3Condition, ReducedCondition
from bsb_explorer.simulation import reference, robots, run
from bsb_explorer.simulation.mjcf import Variant


def simulate_reduced(condition: ReducedCondition, velocity_scale: float, variant: Variant = "ideal",
                     bsb=None) -> dict:
    """Push the reduced mechanism with `velocity_scale` times its BSB and simulate the recovery (`bsb`:
    the raw solution of `reduced_problem().solve`, else solved here)."""
    from bsb_explorer.problems.reduced_bsb import reduced_problem

    mech = reduced_problem().mech
    push = reference.reduced_push(condition, velocity_scale, bsb)
    spec = robots.reduced_spec(mech, condition.mass, condition.bos_scale * mech.bos_ref)
    return _stamp(run.simulate_push(spec, push, variant), condition, velocity_scale)


def simulate_op3(condition: Op3Condition, velocity_scale: float, variant: Variant = "ideal",
                 bsb: dict | None = None) -> dict:
    """Push the OP3 with `velocity_scale` times its BSB (`bsb`: the solved result, else solved here)."""
    push = reference.op3_push(condition, velocity_scale, bsb)
    spec = robots.op3_spec(condition.mass, condition.description)
    return _stamp(run.simulate_push(spec, push, variant), condition, velocity_scale)


def _stamp(result: dict, condition, velocity_scale: float) -> dict:
    return {**result, "condition": condition.key(), "velocity_scale": float(velocity_scale)}


def simulate_lift(condition: LiftingCondition, result: dict, variant: Variant = "ideal") -> dict:
    """Track the lifting task's solved trajectory `result` (the stored one, `Store.get_result`) from
    rest in the squat, as the paper's Fig. 12 does, and classify how it ends."""
    push = reference.lift_push(result)
    spec = robots.op3_spec(condition.mass)
    return {**run.simulate_push(spec, push, variant), "condition": condition.key(), "velocity_scale": None}
