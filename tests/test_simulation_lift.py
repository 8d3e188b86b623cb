"""The lifting trajectories tracked in MuJoCo (paper Fig. 12): the stored plans, from rest in the squat."""

import numpy as np
import pytest

from bsb_explorer import paths
from bsb_explorer.conditions import LiftingCondition
from bsb_explorer.simulation import cases, reference, robots, run
from bsb_explorer.store import Store


@pytest.fixture(scope="module")
def store():
    return Store(paths.readable_db(None), readonly=True)


def test_release_plan_drops_the_object_at_t1(store):
    result = store.get_result(LiftingCondition(task="release", constraint="bsb"))
    push = reference.lift_push(result)
    assert push.reference.t[push.release_tick] > result["T1"] >= push.reference.t[push.release_tick - 1]
    sim = run.Simulation(robots.op3_spec(0.6))
    sim.reset(push.qpos)
    total = sim.model.body_subtreemass[0]
    shared = sim.model
    sim.release_object()
    assert sim.model.body_subtreemass[0] == pytest.approx(total - 0.6)
    assert shared.body_subtreemass[0] == pytest.approx(total)  # the cached model of other runs is untouched
    assert np.allclose(sim.data.qpos, push.qpos)


def test_hold_task_with_the_bsb_threshold_stands_up_and_balances(store):
    condition = LiftingCondition(task="hold", constraint="bsb")
    sim = cases.simulate_lift(condition, store.get_result(condition))
    assert sim["balanced"], sim["outcome"]
    assert sim["contact_changes"] == 0
    # it ends standing: the CoM rises from the squat to the plan's standing height
    assert sim["com"][-1][1] > sim["com"][0][1] + 0.02


def test_an_infeasible_task_has_nothing_to_track():
    with pytest.raises(ValueError, match="no trajectory"):
        reference.lift_push({"feasible": False, "status": "Infeasible_Problem", "trajectory": None})
