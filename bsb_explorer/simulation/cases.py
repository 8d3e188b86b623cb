"""One simulated push per call, for a condition of either model: the library side of
`bsb-explorer simulate`."""

from __future__ import annotations

from bsb_explorer.conditions import Op3Condition, ReducedCondition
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
