"""The reduced-order 2-DoF mechanism's BSB points and sweeps over the object mass (paper Sec. 4.2, 7.1)."""

from __future__ import annotations

from ..conditions import ReducedCondition
from ..family import Family, steps
from ..problems import reduced_settings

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
)
