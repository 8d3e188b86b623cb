"""The OP3's lift-and-hold and lift-and-release trajectory optimisations with a BSB threshold (paper Sec. 6, 8)."""

from __future__ import annotations

from ..conditions import LiftingCondition
from ..family import Family
from ..problems import lifting_settings


def constants() -> dict[str, float]:
    """Where the tasks stand and squat (paper Sec. 8)."""
    return {"stand_hip_height": lifting_settings.STAND_HIP_HEIGHT,
            "squat_hip_height": lifting_settings.SQUAT_HIP_HEIGHT}


FAMILY = Family(
    name="lifting",
    condition=LiftingCondition,
    settings=lifting_settings.settings,
    solve="bsb_explorer.sweeps_op3:solve_lifting",
    module="bsb_explorer.registry",
    points=tuple(LiftingCondition(task=t, constraint=c).key()
                 for t, c in (("hold", "bsb"), ("hold", "cop-margin"), ("release", "bsb"))),
    chains="bsb_explorer.sweeps_op3:basin_suite",  # Fig. 9's basins, drawn beside the lifts (Fig. 10, 13)
    routes="bsb_explorer.api.routes_lifting",
    scene="bsb_explorer.viewer:op3_scene",  # a motion of the OP3
    # A solve is its own threshold (6 stabilisation BSB points) and 6 optima, each with its
    # stabilisation: 2 to 4 CPU-minutes, which a starved worker at load 20 stretched past 900 s.
    time_limits={"solve": 3600.0},
    constants=constants,
)
