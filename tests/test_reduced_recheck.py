"""Solved trajectories satisfy every constraint on a 10x finer grid, re-checked with Pinocchio."""

import pytest

from bsb_explorer.analysis.recheck import recheck_reduced

# Path constraints are sampled 4 times per knot interval; between samples the smooth spline can exceed
# a bound by a fraction of a percent (measured worst 0.7%). Speeds are bounded exactly (convex hull).
PATH_TOL = 0.01
EXACT_TOL = 1e-6


@pytest.mark.parametrize(
    "torque_scale,bos_scale,mass,direction",
    [(1.0, 1.0, 0.5, "forward"), (1.0, 1.0, 2.3, "forward"), (0.2, 1.0, 0.1, "forward"),
     (2.0, 2.0, 3.0, "forward"), (1.0, 0.5, 2.5, "forward"), (1.0, 1.0, 1.0, "backward")],
)
def test_solution_holds_on_fine_grid(reduced, torque_scale, bos_scale, mass, direction):
    mech = reduced.mech
    sol = reduced.solve(torque_scale * mech.tau_ref, bos_scale * mech.bos_ref, mass, direction)
    assert sol.success
    worst = recheck_reduced(reduced, sol, refine=10)
    for name in ("torque", "cop", "normal", "friction"):
        assert worst[name] <= PATH_TOL, (name, worst[name])
    for name in ("speed", "final_com_x"):
        assert worst[name] <= EXACT_TOL, (name, worst[name])
    for name in ("initial_rest_y", "final_rest", "start_pose"):
        assert worst[name] <= 1e-6, (name, worst[name])


def test_backward_boundary_is_negative(reduced):
    sol = reduced.solve(reduced.mech.tau_ref, reduced.mech.bos_ref, 1.0, "backward")
    assert sol.success and reduced.result(sol)["velocity"] < 0
