"""The reduced-order 2-DoF mechanism's BSB points and sweeps over the object mass (paper Sec. 4.2, 7.1)."""

from __future__ import annotations

from ..conditions import ReducedCondition
from ..family import Family, steps
from ..models.reduced import GRAVITY, ReducedMechanism
from ..problems import reduced_settings


def constants() -> dict[str, float]:
    """The paper's mechanism (Sec. 4.2) and gravity."""
    return {"gravity": GRAVITY, **ReducedMechanism().as_dict()}


FAMILY = Family(
    name="reduced",
    condition=ReducedCondition,
    settings=reduced_settings.settings,
    solve="bsb_explorer.problems.reduced_bsb:solve_reduced",
    module="bsb_explorer.registry",
    sweep="bsb_explorer.sweeps:sweep_over_mass",
    sweep_fields=("torque_scale", "bos_scale", "direction"),
    suite={"torque_scale": steps(0.2, 2.0, 0.1), "bos_scale": steps(0.5, 2.0, 0.25),
           "direction": ["forward", "backward"]},
    routes="bsb_explorer.api.routes_reduced",
    cli_solve=True,
    scene="bsb_explorer.viewer:reduced_scene",
    warm_up="bsb_explorer.problems.reduced_bsb:warm_up",
    time_limits={"solve": 30.0, "sweep": 120.0},  # a point 2.9 s, a sweep 6.2 s in a fresh worker at load 6
    constants=constants,
)
