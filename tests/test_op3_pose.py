"""Initial poses by inverse kinematics satisfy their conditions (paper Sec. 7.2)."""

import math

import numpy as np
import pinocchio as pin
import pytest

from bsb_explorer.dynamics import plane
from bsb_explorer.models import op3, op3_pose
from bsb_explorer.problems import op3_settings

MARGIN = op3.POSE_MARGIN - 1e-3  # rad left to every widened bound (see op3.LIMITS), less rounding


def check(pose, com_x):
    model = op3.build_model("paper")
    data = model.createData()
    q = np.array(pose["q"])
    names = pose["joint_names"]
    assert tuple(names) == op3.JOINT_NAMES
    pin.framesForwardKinematics(model, data, q)
    hip = data.oMi[model.getJointId("r_hip_pitch")].translation
    assert plane.to_paper(hip)[1] == pytest.approx(pose["hip_height"], abs=1e-12)
    assert q[names.index("base_pitch")] == 0.0 and q[names.index("head_tilt")] == 0.0
    for arm in op3.ARMS:  # arm orientation = torso angle + shoulder - pi/2 = 0
        assert q[names.index(arm)] == pytest.approx(math.pi / 2)
    for side, x in zip(op3_pose.STANCE_ORDER, op3_pose.sole_positions(pose["step_length"])):
        sole = data.oMf[model.getFrameId(op3.SOLE_FRAMES[side])]
        assert plane.to_paper(sole.translation) == pytest.approx([x, 0.0], abs=1e-12)
        assert plane.angle_of(sole.rotation) == pytest.approx(0.0, abs=1e-12)
    loaded = op3.with_object(model, pose["mass"])
    com = pin.centerOfMass(loaded, loaded.createData(), q)
    assert com[0] == pytest.approx(com_x, abs=1e-10)
    assert pose["com"] == pytest.approx(plane.to_paper(com), abs=1e-12)
    for name, (low, high) in op3.JOINT_LIMITS.items():
        assert low + MARGIN <= q[names.index(name)] <= high - MARGIN or name in op3.ARMS


@pytest.mark.parametrize("step_length", [0.0, 0.0635])
@pytest.mark.parametrize("mass", [0.0, 0.7, 1.5])
def test_sweep_poses_exist_over_the_whole_height_range(step_length, mass):
    for height in op3_settings.HIP_HEIGHTS:
        check(op3_pose.initial_pose(height, step_length, mass), step_length / 2)


@pytest.mark.parametrize("mass", [0.0, 0.6])
def test_basin_poses_put_the_com_where_asked(mass):
    for com_x in op3_settings.BASIN_COM_X:
        check(op3_pose.initial_pose(0.19, 0.0, mass, com_x=com_x), com_x)


def test_unreachable_pose_is_refused():
    with pytest.raises(ValueError):
        op3_pose.initial_pose(0.19, 0.0, 0.0, com_x=0.2)
