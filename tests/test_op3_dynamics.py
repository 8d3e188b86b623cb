"""CasADi planar dynamics against Pinocchio's own algorithms, at random states."""

import numpy as np
import pinocchio as pin
import pytest

from bsb_explorer.dynamics import plane
from bsb_explorer.dynamics.tree import PlanarTree, dynamics_function
from bsb_explorer.models import op3, op3_pose

TOL = 1e-9
OBJECT = 0.8


@pytest.fixture(scope="module", params=["paper", "urdf"])
def setup(request):
    model = op3.build_model(request.param)
    tree = PlanarTree(model)
    return model, tree, dynamics_function(tree, op3.HAND_FRAMES)


def states(n=5, seed=0):
    rng = np.random.default_rng(seed)
    return [rng.normal(size=(3, 12)) for _ in range(n)]


def test_inverse_dynamics_equals_pinocchio_rnea(setup):
    model, _, dyn = setup
    for mass in (0.0, OBJECT):
        ref = op3.with_object(model, mass)
        data = ref.createData()
        for q, v, a in states():
            tau = np.array(dyn(q, v, a, mass)[0]).ravel()
            assert np.max(np.abs(tau - pin.rnea(ref, data, q, v, a))) < TOL


def test_centroidal_momentum_and_com_equal_pinocchio(setup):
    model, _, dyn = setup
    ref = op3.with_object(model, OBJECT)
    data = ref.createData()
    for q, v, a in states(seed=1):
        _, com, com_vel, com_acc, linear, angular = (np.array(x).ravel() for x in dyn(q, v, a, OBJECT))
        hg = pin.computeCentroidalMomentum(ref, data, q, v)
        lin_ref, ang_ref = plane.momentum_to_paper(hg.linear, hg.angular)
        assert np.max(np.abs(linear - lin_ref)) < TOL
        assert abs(angular[0] - ang_ref) < TOL
        pin.centerOfMass(ref, data, q, v, a)
        for mine, theirs in ((com, data.com[0]), (com_vel, data.vcom[0]), (com_acc, data.acom[0])):
            assert np.max(np.abs(mine - plane.to_paper(theirs))) < TOL


def test_frame_kinematics_equal_pinocchio(setup):
    model, tree, _ = setup
    data = model.createData()
    for q, v, a in states(3, seed=2):
        motion = tree.motion(q, v, a)
        pin.forwardKinematics(model, data, q, v, a)
        pin.updateFramePlacements(model, data)
        for name in op3.HAND_FRAMES + op3.CLEARANCE_FRAMES + tuple(op3.SOLE_FRAMES.values()):
            fid = model.getFrameId(name)
            pos, vel, acc = (np.array([float(x[0]), float(x[1])]) for x in motion.frame(name))
            frame = pin.LOCAL_WORLD_ALIGNED
            assert np.max(np.abs(pos - plane.to_paper(data.oMf[fid].translation))) < TOL
            assert np.max(np.abs(vel - plane.to_paper(pin.getFrameVelocity(model, data, fid, frame).linear))) < TOL
            classical = pin.getFrameClassicalAcceleration(model, data, fid, frame).linear
            assert np.max(np.abs(acc - plane.to_paper(classical))) < TOL


def test_external_wrenches_equal_pinocchio_fext(setup):
    model, tree, _ = setup
    data = model.createData()
    rng = np.random.default_rng(3)
    for q, v, a in states(3, seed=4):
        wrenches = [(op3.SOLE_FRAMES[s], tuple(rng.normal(size=2)), float(rng.normal())) for s in "rl"]
        tau = np.array([float(t) for t in tree.motion(q, v, a).rnea(external=wrenches)])
        pin.framesForwardKinematics(model, data, q)
        fext = [pin.Force.Zero() for _ in range(model.njoints)]
        for name, force, moment in wrenches:
            fid = model.getFrameId(name)
            joint = model.frames[fid].parentJoint
            f3, m3 = plane.force_to_urdf(force, moment)
            world = pin.Force(f3, m3 + np.cross(data.oMf[fid].translation, f3))  # about the world origin
            fext[joint] += data.oMi[joint].actInv(world)
        assert np.max(np.abs(tau - pin.rnea(model, data, q, v, a, fext))) < TOL


def test_double_stance_keeps_soles_fixed_and_rates_consistent():
    tree, stance, _ = op3_pose.stance_model("paper")
    model = op3.build_model("paper")
    data = model.createData()
    soles = op3_pose.sole_positions(0.0635)
    pose = op3_pose.initial_pose(0.16, 0.0635)
    rng = np.random.default_rng(5)
    z0, zd, zdd = np.array(pose["z"]), rng.normal(size=5) * 0.3, rng.normal(size=5)
    h = 1e-5
    def at(t):
        return np.array(stance(z0 + zd * t + 0.5 * zdd * t * t, zd + zdd * t, zdd, soles)[0]).ravel()
    q, qd, qdd, _ = (np.array(x).ravel() for x in stance(z0, zd, zdd, soles))
    assert np.max(np.abs(qd - (at(h) - at(-h)) / (2 * h))) < 1e-6
    assert np.max(np.abs(qdd - (at(h) - 2 * at(0) + at(-h)) / h**2)) < 1e-3
    for t in (-0.05, 0.0, 0.05):
        pin.framesForwardKinematics(model, data, at(t))
        for side, x in zip(op3_pose.STANCE_ORDER, soles):
            placement = data.oMf[model.getFrameId(op3.SOLE_FRAMES[side])]
            assert plane.to_paper(placement.translation) == pytest.approx([x, 0.0], abs=1e-12)
            assert plane.angle_of(placement.rotation) == pytest.approx(0.0, abs=1e-12)
