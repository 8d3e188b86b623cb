"""The project's planar OP3 description: structure, conventions and masses."""

import math
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

from bsb_explorer.dynamics import plane
from bsb_explorer.models import op3


@pytest.fixture(scope="module", params=["paper", "urdf"])
def urdf(request):
    return request.param, op3.planar_urdf(request.param)


def test_loads_in_pinocchio_with_twelve_dof_in_solver_order(urdf):
    model = op3.load_model(urdf[1])
    assert model.nq == model.nv == 12
    assert tuple(model.names[1:]) == op3.JOINT_NAMES
    assert np.allclose(model.gravity.linear, [0, 0, -9.8062])


def test_floating_base_is_prismatic_x_prismatic_z_revolute_pitch(urdf):
    joints = {j.get("name"): j for j in ET.fromstring(urdf[1]).iter("joint")}
    kinds = [(joints[n].get("type"), joints[n].find("axis").get("xyz")) for n in op3.BASE_JOINTS]
    assert kinds == [("prismatic", "1 0 0"), ("prismatic", "0 0 1"), ("revolute", "0 -1 0")]


def test_every_revolute_joint_uses_one_pitch_convention(urdf):
    for joint in ET.fromstring(urdf[1]).iter("joint"):
        if joint.get("type") == "revolute":
            axis = tuple(float(a) for a in joint.find("axis").get("xyz").split())
            assert axis == plane.PITCH_AXIS_URDF


def test_actuated_joints_carry_the_papers_servo_limits_as_pinocchio_reads_them(urdf):
    """The servo's stall torque and no-load speed are the paper's (Sec. 4.1: 3.56 N m, 4.82 rad/s), and
    Pinocchio's reading of the URDF's limits puts the flexion sides where the sweep's poses need them."""
    model = op3.load_model(urdf[1])
    for name in op3.ACTUATED_JOINTS:
        j = model.getJointId(name)
        iv, iq = model.joints[j].idx_v, model.joints[j].idx_q
        assert model.effortLimit[iv] == 3.56 and model.velocityLimit[iv] == 4.82, name
        assert model.lowerPositionLimit[iq] < model.upperPositionLimit[iq], name
    hip, knee, ankle, shoulder = (model.getJointId(n) for n in (*op3.LEGS["r"], "r_sho_pitch"))
    assert model.upperPositionLimit[model.joints[hip].idx_q] > 1.76  # hip flexion of the 0.12 m squat (1.76 rad)
    assert model.lowerPositionLimit[model.joints[knee].idx_q] < -2.3  # knee flexion 2.30 rad
    assert model.upperPositionLimit[model.joints[ankle].idx_q] > 1.41  # ankle dorsiflexion 1.41 rad
    assert model.upperPositionLimit[model.joints[shoulder].idx_q] == pytest.approx(math.pi / 2)  # ROBOTIS


def test_visuals_are_primitives_only(urdf):
    root = ET.fromstring(urdf[1])
    assert not list(root.iter("mesh"))
    massive = [link.get("name") for link in root.iter("link") if link.find("inertial") is not None]
    for link in root.iter("link"):
        if link.get("name") in massive:
            shapes = [g[0].tag for v in link.iter("visual") for g in v.iter("geometry")]
            assert shapes and set(shapes) <= {"box", "cylinder"}


def _body_mass(model, joint):
    return model.inertias[model.getJointId(joint)].mass


def test_paper_masses_by_group():
    model = op3.build_model("paper")
    seg = op3.segment_inertials("paper")
    hip_servos = 2 * (0.01181 + 0.17886) * 0.59 / 0.59445
    assert sum(i.mass for i in model.inertias) == pytest.approx(3.38, abs=1e-6)
    assert _body_mass(model, "base_pitch") - hip_servos + seg["head"][0] == pytest.approx(1.74, abs=1e-6)
    for side in ("r", "l"):
        assert _body_mass(model, f"{side}_sho_pitch") == pytest.approx(0.23, abs=1e-6)
        leg = sum(_body_mass(model, j) for j in op3.LEGS[side]) + hip_servos / 2
        assert leg == pytest.approx(0.59, abs=1e-6)


def test_urdf_masses_reproduce_the_robotis_numbers():
    """Reference numbers from shared/op3/op3_params.json (`derived`)."""
    model = op3.build_model("urdf")
    assert sum(i.mass for i in model.inertias) == pytest.approx(3.14747, abs=1e-5)
    seg = op3.segment_inertials("urdf")
    head_mass, head_com, head_iyy = seg["head"]
    trunk = op3.lump([seg["trunk"], (head_mass, np.add(op3.HEAD_TILT_ORIGIN, head_com), head_iyy)])
    hip_mid = np.array(op3.HIP_ORIGIN)
    assert trunk[0] == pytest.approx(1.87869, abs=1e-5)
    assert trunk[1] - hip_mid == pytest.approx([-0.0139028, 0.082824], abs=1e-6)
    assert trunk[2] == pytest.approx(0.0096271, abs=1e-7)
    # zero pose: legs straight, arms hanging; CoM 0.2648744 m above the sole, sole 0.27915 m below the trunk
    com = pin.centerOfMass(model, model.createData(), np.zeros(model.nq))
    assert com[2] == pytest.approx(0.2648744 - 0.27915, abs=1e-6)


def test_hand_and_sole_frames():
    model = op3.build_model()
    for name in op3.HAND_FRAMES + tuple(op3.SOLE_FRAMES.values()) + op3.CLEARANCE_FRAMES:
        assert model.existFrame(name)
    data = model.createData()
    q = np.zeros(model.nq)
    pin.framesForwardKinematics(model, data, q)
    sole = data.oMf[model.getFrameId("r_sole")].translation
    assert sole[2] == pytest.approx(-0.27915, abs=1e-9)
    q[op3.JOINT_NAMES.index("r_sho_pitch")] = math.pi / 2  # arm forward: the hand ahead of the shoulder
    pin.framesForwardKinematics(model, data, q)
    hand = data.oMf[model.getFrameId("r_hand")].translation
    shoulder = data.oMi[model.getJointId("r_sho_pitch")].translation
    assert hand[[0, 2]] - shoulder[[0, 2]] == pytest.approx([0.2504, 0.019], abs=1e-12)


def test_unknown_mass_option_is_refused():
    with pytest.raises(ValueError):
        op3.planar_urdf("cad")
