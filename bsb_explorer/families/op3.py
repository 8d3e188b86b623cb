"""The sagittal OP3's BSB points (paper Sec. 4.1, 7.2): one sweep over the mass per hip height (Fig. 6-8),
then the basins over the initial CoM X (Fig. 9)."""

from __future__ import annotations

from ..conditions import Op3Condition
from ..family import Family
from ..models import op3
from ..problems import op3_settings


def constants() -> dict[str, float]:
    """The OP3's servo limits, sole and friction (paper Sec. 4.1) and gravity."""
    return {"gravity": op3.GRAVITY, "foot_length": op3.FOOT_LENGTH, "sole_toe": op3.SOLE_TOE,
            "sole_heel": op3.SOLE_HEEL, "torque_limit": op3.TORQUE_LIMIT, "speed_limit": op3.SPEED_LIMIT,
            "mu": op3.MU}


FAMILY = Family(
    name="op3",
    condition=Op3Condition,
    settings=op3_settings.settings,
    solve="bsb_explorer.sweeps_op3:solve_point",
    inputs="bsb_explorer.sweeps_op3:nearest_start",
    module="bsb_explorer.registry",
    sweep="bsb_explorer.sweeps_op3:chain_sweep",
    suite={"hip_height": [round(h, 9) for h in op3_settings.HIP_HEIGHTS],
           "step_length": [round(sl, 9) for sl in op3_settings.STEP_LENGTHS],
           "direction": ["forward"], "description": ["paper"]},
    chain="bsb_explorer.sweeps_op3:solve_chain",
    chains="bsb_explorer.sweeps_op3:basin_suite",
    readings="bsb_explorer.readings:op3_summary_rows",
    routes="bsb_explorer.api.routes_op3",
    cli_solve=True,
    scene="bsb_explorer.viewer:op3_scene",
    warm_up="bsb_explorer.problems.op3_bsb:warm_up",
    # A point 6.4 s at load 6 before issue 13; with its collision rows and 8 samples an NLP costs 2-3
    # times as much per iteration, and at load 15-20 a cold point took up to 290 s and chains of 16
    # warm points ran past 600 s (killed, so the suite rebuild failed them).
    time_limits={"solve": 600.0, "sweep": 3600.0},
    constants=constants,
)
