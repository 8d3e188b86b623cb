"""One simulated push per call, for a condition of either model, or one lifting task's trajectory:
the library side of `bsb-explorer simulate`."""

from __future__ import annotations

from bsb_explorer.conditions import LiftingCondition, Op3Condition, ReducedCondition
from bsb_explorer.simulation import reference, robots, run
from bsb_explorer.simulation.mjcf import PlanarSpec, Variant


def robot(condition: ReducedCondition | Op3Condition | LiftingCondition) -> PlanarSpec:
    """The simulated robot of a condition: the reduced mechanism on its support, or the OP3 of its
    description (a lifting task's is the paper's) and joint ranges holding the condition's object."""
    if condition.model == "reduced":
        from bsb_explorer.problems.reduced_bsb import reduced_problem

        mech = reduced_problem().mech
        return robots.reduced_spec(mech, condition.mass, condition.bos_scale * mech.bos_ref)
    return robots.op3_spec(condition.mass, getattr(condition, "description", "paper"),
                           getattr(condition, "limits", "default"))


def simulate_reduced(condition: ReducedCondition, velocity_scale: float, variant: Variant = "ideal",
                     bsb=None) -> dict:
    """Push the reduced mechanism with `velocity_scale` times its BSB and simulate the recovery (`bsb`:
    the raw solution of `reduced_problem().solve`, else solved here)."""
    push = reference.reduced_push(condition, velocity_scale, bsb)
    return _stamp(run.simulate_push(robot(condition), push, variant), condition, velocity_scale)


def simulate_op3(condition: Op3Condition, velocity_scale: float, variant: Variant = "ideal",
                 bsb: dict | None = None) -> dict:
    """Push the OP3 with `velocity_scale` times its BSB (`bsb`: the solved result, else solved here)."""
    push = reference.op3_push(condition, velocity_scale, bsb)
    return _stamp(run.simulate_push(robot(condition), push, variant), condition, velocity_scale)


def _stamp(result: dict, condition, velocity_scale: float) -> dict:
    return {**result, "condition": condition.key(), "velocity_scale": float(velocity_scale)}


def simulate_lift(condition: LiftingCondition, result: dict, variant: Variant = "ideal") -> dict:
    """Track the lifting task's solved trajectory `result` (the stored one, `Store.get_result`) from
    rest in the squat, as the paper's Fig. 12 does, and classify how it ends."""
    push = reference.lift_push(result)
    return {**run.simulate_push(robot(condition), push, variant), "condition": condition.key(), "velocity_scale": None}


def simulation_task(payload: dict, progress=None) -> dict:
    """A queued simulation (job kind "simulation"): payload {"condition", "velocity_scale", "variant",
    "stored"}, `stored` being what the queue read from the store for it (a worker has none): the
    lifting trajectory to track, or the OP3 BSB to push against (`reference.op3_boundary`)."""
    from bsb_explorer import registry

    condition = registry.parse_condition(payload["condition"]["model"], payload["condition"])
    variant, stored, k = payload["variant"], payload.get("stored"), payload.get("velocity_scale")
    if condition.model == "lifting":
        if stored is None:
            raise ValueError("no stored lifting result for this condition: solve it first")
        return simulate_lift(condition, stored, variant)
    if condition.model == "op3":
        return simulate_op3(condition, k, variant, bsb=reference.op3_boundary(condition, stored))
    return simulate_reduced(condition, k, variant)
