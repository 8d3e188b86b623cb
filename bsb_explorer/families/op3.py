"""The sagittal OP3's BSB points (paper Sec. 4.1, 7.2): one sweep over the mass per hip height (Fig. 6-8),
then the basins over the initial CoM X (Fig. 9)."""

from __future__ import annotations

from ..conditions import Op3Condition
from ..family import Family
from ..problems import op3_settings

FAMILY = Family(
    name="op3",
    condition=Op3Condition,
    settings=op3_settings.settings,
    solve="bsb_explorer.problems.op3_bsb:solve_op3",
    module="bsb_explorer.registry",
    sweep="bsb_explorer.sweeps_op3:chain_sweep",
    suite={"hip_height": [round(h, 9) for h in op3_settings.HIP_HEIGHTS],
           "step_length": [round(sl, 9) for sl in op3_settings.STEP_LENGTHS],
           "direction": ["forward"], "masses": ["paper"]},
    chain="bsb_explorer.sweeps_op3:solve_chain",
    chains="bsb_explorer.sweeps_op3:basin_suite",
    routes="bsb_explorer.api.routes_op3",
    cli_solve=True,
)
