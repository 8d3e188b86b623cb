"""The MuJoCo models are the NLPs' models: mass matrix and bias forces equal Pinocchio's, and quiet
standing carries exactly the weight without creeping."""

import numpy as np
import pinocchio as pin
import pytest

from bsb_explorer.models import op3
from bsb_explorer.models.reduced import ReducedMechanism, initial_pose, pinocchio_model
from bsb_explorer.simulation import mjcf, robots, run
from bsb_explorer.simulation.controller import TorqueLimits
from bsb_explorer.simulation.reference import Push, static_reference

MASS = 0.7
BOS = 0.127


def _cases():
    mech = ReducedMechanism()
    reduced_ref = pinocchio_model(mech, MASS, (robots.SUPPORT_MASS, robots.support_inertia(BOS)))
    return {
        "reduced": (robots.reduced_spec(mech, MASS, BOS), reduced_ref),
        "op3": (robots.op3_spec(MASS), op3.with_object(op3.build_model("paper"), MASS)),
    }


@pytest.mark.parametrize("name", ["reduced", "op3"])
def test_mass_matrix_and_bias_forces_equal_pinocchio(name):
    spec, ref = _cases()[name]
    sim = run.Simulation(spec, "ideal")
    data = ref.createData()
    assert [sim.model.joint(i).name for i in range(sim.model.njnt)] == list(ref.names)[1:]
    rng = np.random.default_rng(14)
    for _ in range(10):
        q, v = rng.uniform(-1.0, 1.0, sim.model.nq), rng.uniform(-3.0, 3.0, sim.model.nv)
        sim.reset(q, v)
        mass = pin.crba(ref, data, q)
        mass = np.triu(mass) + np.triu(mass, 1).T
        assert np.abs(run.full_mass_matrix(sim.model, sim.data) - mass).max() < 1e-6
        assert np.abs(sim.data.qfrc_bias - pin.rnea(ref, data, q, v, np.zeros(sim.model.nv))).max() < 1e-6


def test_servo_variant_adds_the_armature_on_the_actuated_joints_only():
    spec, _ = _cases()["op3"]
    q = np.zeros(12)
    matrices = {}
    for variant in ("ideal", "servo"):
        sim = run.Simulation(spec, variant)
        sim.reset(q)
        matrices[variant] = run.full_mass_matrix(sim.model, sim.data)
    added = np.diag(matrices["servo"] - matrices["ideal"])
    assert np.allclose(added, [0, 0, 0] + [mjcf.VARIANTS["servo"].armature] * 9)


def _hold(qpos, tau, limits, sensor):
    """A push of nothing: holding the pose `qpos` with its static torques `tau`."""
    hold = static_reference(sensor @ qpos, tau)
    return Push(qpos=qpos, qvel=np.zeros_like(qpos), reference=hold, hold=hold, limits=limits, sensor=sensor,
                bsb_velocity=0.0, initial_velocity=0.0)


def _quiet_cases():
    from bsb_explorer.models import op3_pose
    from bsb_explorer.problems import op3_bsb
    from bsb_explorer.problems.reduced_bsb import reduced_problem

    mech = ReducedMechanism()
    q0 = initial_pose(mech, MASS)
    gravity = np.asarray(reduced_problem().fns["tau"](q0, np.zeros(2), np.zeros(2), MASS)).ravel()
    sensor = np.array([[0.0, 0.0, 1.0, 1.0, 0.0], [0.0, 0.0, 0.0, 0.0, 1.0]])
    reduced = (robots.reduced_spec(mech, MASS, BOS), _hold(np.r_[np.zeros(3), q0], gravity, TorqueLimits(3.56), sensor))
    pose = op3_pose.initial_pose(0.16, 0.0635, MASS)
    prob = op3_bsb.problem(0.0635)
    z0 = np.asarray(pose["z"])
    out = dict(zip(prob.instant.name_out(), prob.instant(z0, np.zeros(5), np.zeros(5), (0.5, 0.5, 0.5), MASS)))
    spec = robots.op3_spec(MASS)
    opush = _hold(np.asarray(pose["q"]), np.asarray(out["tau"]).ravel(), TorqueLimits(3.56, 4.82, True),
                  np.eye(12)[3:])
    return {"reduced": reduced, "op3": (spec, opush)}


@pytest.mark.parametrize("name", ["reduced", "op3"])
@pytest.mark.parametrize("variant", ["ideal", "servo"])
def test_quiet_standing_carries_the_weight_and_stays_still(name, variant):
    spec, push = _quiet_cases()[name]
    sim = run.Simulation(spec, variant)
    sim.reset(push.qpos)
    sim.set_gains(push)
    sim.track(push.hold, 1000, push)  # 0.5 s to settle on the soft contact
    before = sim.data.qpos.copy()
    sim.track(push.hold, 2000, push)
    weight = sim.model.body_subtreemass[0] * 9.8062
    assert sim.normal_forces() == pytest.approx(weight, rel=1e-4)
    assert np.abs(sim.data.qpos[:2] - before[:2]).max() < 1e-5  # no creep or bounce of the root (m)
    assert np.abs(sim.data.qpos - push.qpos).max() < 2e-3  # still in the pose (m, rad)
