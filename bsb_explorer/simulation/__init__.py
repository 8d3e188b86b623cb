"""Validation of the BSBs by forward simulation in MuJoCo (issue 14, DESIGN.md "Forward simulation").

- `mjcf`: MJCF models built from the NLPs' own planar descriptions (`ideal` and `servo` variants).
- `robots`: the reduced mechanism and the OP3 as such descriptions.
- `reference`: the push (k times the BSB's initial joint velocities) and the plan to track.
- `controller`: feed-forward plus PD at the servo rate, clipped to the torque limits.
- `run`: settle, push, track, record; `outcome`: the classification and its thresholds.
- `cases`: one call per condition (`simulate_reduced`, `simulate_op3`).

MuJoCo is imported by the modules that need it, not here.
"""

from __future__ import annotations


def __getattr__(name: str):
    if name in ("simulate_reduced", "simulate_op3"):
        from bsb_explorer.simulation import cases

        return getattr(cases, name)
    raise AttributeError(name)
