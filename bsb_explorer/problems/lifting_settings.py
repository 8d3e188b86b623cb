"""What a lifting result depends on besides its condition, as pure data: the paper's task
parameters (Sec. 8.1, 8.2), the discretisation and solver options, and the basin the BSB threshold is
built from. No CasADi here; `problems.lifting` builds its NLPs from these.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

from bsb_explorer.problems import op3_settings


@dataclass(frozen=True)
class TaskSpec:
    """The paper's parameters of one lifting task (Sec. 8.1, 8.2)."""

    squat_com_x: float
    stand_com_x: float
    t1: float
    t2: float
    release: bool  # the object leaves the hands at T1


TASKS: dict[str, TaskSpec] = {
    "hold": TaskSpec(squat_com_x=-0.045, stand_com_x=0.04, t1=1.0, t2=1.64, release=False),
    "release": TaskSpec(squat_com_x=0.0, stand_com_x=0.058, t1=1.5, t2=2.4, release=True),
}
SQUAT_HIP_HEIGHT = 0.12
STAND_HIP_HEIGHT = 0.19
FINAL_COM_Y_MIN = 0.21
"""Lower bound of the final CoM Y of the hold (eq. 22)."""
COP_MARGIN = 0.058
"""Baseline: |CoP X| <= 0.058 m from each sole centre (91.34 % of the half sole), Sec. 8.1."""
KNOT_SPACING = 1.0 / 12
"""Longest knot interval, s (the OP3 BSB problem: 0.095 s). Each phase gets as many intervals as it
needs for this spacing (hold 12 + 8, release 18 + 11): with one interval count for both tasks the
release's longer phases overshot the torque-velocity hexagon by 0.9 % between samples."""
KNOT_SPACINGS = (KNOT_SPACING, 2 * KNOT_SPACING)
"""The squat-to-stand is solved at both (the coarse one shows how much the cost owes to the spline
resolution); the solution is taken from the fine one. The stabilisation always uses KNOT_SPACING."""
GUESSES = ("blend", "quasi-static", "fast")
"""Initial guesses of the squat-to-stand (`lifting.guess_path`)."""
SAMPLES = 6
"""Path-constraint samples per knot interval. With the BSB problem's 4, the re-check found the
shoulder speed 2 % and a CoP 1.3 mm (2 %) past their bounds between samples in the stabilisation."""
REPORT_SAMPLES = 2 * SAMPLES
"""Points per knot interval in the returned trajectory: the NLP's samples and the midpoints between
them, so a re-check of the trajectory sees the constraints where the NLP did not impose them."""
IPOPT = {**op3_settings.IPOPT, "max_iter": 1000}

BASIN_OFFSETS = (-0.01, 0.0, 0.01)
"""Total CoM X of the basin's standing poses, from the task's standing CoM X (m). The threshold is
only ever judged at the task's own standing state (eq. 19 fixes the pose at T1), so a narrow range
around it keeps the linearisation close to the points."""
FEASIBLE_TOL = 1e-4
"""A start counts as reached when the nearest feasible start differs from it by at most this
(m/s for a CoM velocity, rad/s or m/s for the free coordinates' velocities)."""
GAP_WEIGHT = 100.0
"""Weight of the squared distance to a start ((10 x rad/s)^2: well scaled for IPOPT)."""
EFFORT_REGULARISATION = 1e-6
"""Weight of the effort beside that distance (picks one trajectory among equals). At a gap weight of
1 it moved the nearest start of the hold's arrival by 1e-4, FEASIBLE_TOL itself; at GAP_WEIGHT, by
about 1e-6."""
CHECK_MARGIN = 0.005
"""`check_basin` probes states this far (m/s) inside and outside each linearised boundary."""
CHECK_HULL = ((0.45, 0.45), (0.7, 0.25), (0.25, 0.7))
"""Mixtures (a, b) of the forward and backward BSB starts that `check_basin` also probes."""


def settings() -> dict:
    """Everything about the formulation and solvers that changes a lifting result (storage hash)."""
    return {"tasks": {k: asdict(v) for k, v in TASKS.items()}, "squat_hip_height": SQUAT_HIP_HEIGHT,
            "stand_hip_height": STAND_HIP_HEIGHT, "final_com_y_min": FINAL_COM_Y_MIN,
            "cop_margin": COP_MARGIN, "knot_spacings": list(KNOT_SPACINGS), "guesses": list(GUESSES),
            "degree": op3_settings.DEGREE, "samples": SAMPLES, "report_samples": REPORT_SAMPLES, "ipopt": IPOPT,
            "basin": {"stand_offsets": list(BASIN_OFFSETS), "hip_height": STAND_HIP_HEIGHT, "inner": True,
                      "phase": "stabilisation", "hull": "rest, forward and backward starts"},
            "feasible_tol": FEASIBLE_TOL, "gap_weight": GAP_WEIGHT, "effort_regularisation": EFFORT_REGULARISATION,
            "op3": op3_settings.settings()}
