"""Validation of the BSBs by forward simulation in MuJoCo (issue 14, DESIGN.md "Forward simulation").

- `mjcf`: MJCF models built from the NLPs' own planar descriptions (`ideal` and `servo` variants).
- `robots`: the reduced mechanism and the OP3 as such descriptions.
- `reference`: the push (k times the BSB's initial joint velocities) and the plan to track.
- `controller`: feed-forward plus PD at the servo rate, clipped to the torque limits.
- `run`: settle, push, track, record; `outcome`: the classification and its thresholds.
- `cases`: one call per condition (`cases.simulate_reduced`, `cases.simulate_op3`).
- `validate`: the sweeps over k and conditions, the largest balancing k and the confusion table.

The package imports nothing itself (MuJoCo loads only where a simulation runs).
"""

