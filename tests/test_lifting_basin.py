"""The threshold at T1 built from the stabilisation phase it guards (`problems.lifting_basin`).

A BSB point of the phase is itself a stabilisation: from its pose with its own starting velocities
the phase must be feasible, and slightly faster along the same direction it must not (the point is
the largest such velocity). `lift check-basin` probes the whole threshold (`-m slow` here).
"""

import numpy as np
import pytest

from bsb_explorer.problems import lifting_basin
from bsb_explorer.problems.lifting_settings import BASIN_OFFSETS

MASS = 0.6


@pytest.fixture(scope="module")
def hold():
    return lifting_basin.phase_basin("hold", MASS)


def test_the_hold_basin_is_solved_at_every_standing_pose_and_brackets_rest(hold):
    assert hold["com"] == "total" and hold["duration"] == pytest.approx(0.64)
    assert len(hold["com_x"]) == len(BASIN_OFFSETS) and np.all(np.diff(hold["com_x"]) > 0)
    assert all(v is not None and v > 0 for v in hold["forward"])
    assert all(v is not None and v < 0 for v in hold["backward"])
    ray = lifting_basin.rays(hold)
    assert ray.shape == (5, 2) and np.all(ray[3] == 0.0)  # the neck never moves


@pytest.mark.parametrize("direction", ["forward", "backward"])
def test_a_start_just_inside_a_basin_point_is_stabilisable_and_a_faster_one_is_not(hold, direction):
    after = lifting_basin.After("hold", MASS)
    k = 0 if direction == "forward" else 1  # rays(): columns forward, backward
    ray = lifting_basin.rays(hold)[:, k]
    z0 = after.stand()
    # 1 % inside the BSB point along its ray, and from the basin's own solutions at this pose too, as
    # `check_basin` and the lift do: at the boundary itself the feasible set is a point, and the
    # nearest start found there (1e-4 on the issue-13 model) is a solver tolerance, not a verdict.
    starts = hold["solutions"][BASIN_OFFSETS.index(0.0)]
    x, out = lifting_basin.stabilise(after, z0, 0.99 * ray, starts)
    assert x is not None and out["success"]
    assert after.start_state(x)[1] == pytest.approx(0.99 * hold[direction][BASIN_OFFSETS.index(0.0)], abs=1e-6)
    faster, out = lifting_basin.stabilise(after, z0, 1.03 * ray, starts)
    assert faster is None and out["status"] == "Infeasible_Start" and out["start_gap"] > 1e-3


@pytest.mark.slow
@pytest.mark.parametrize("task", ["hold", "release"])
def test_check_basin_comes_out_sufficient_and_tight(task):
    report = lifting_basin.check_basin(task, MASS)
    inside = [s for s in report["samples"] if s["inside_basin"]]
    outside = [s for s in report["samples"] if not s["inside_basin"]]
    assert len(report["samples"]) >= 20 and len(inside) >= 10 and len(outside) >= 4
    assert report["sufficient"] and report["tight"]
