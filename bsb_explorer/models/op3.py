"""The project's own planar (sagittal) ROBOTIS OP3 description, written from the numbers in shared/op3.

The model is what the paper's whole-body results use (Sec. 4.1): a trunk with a planar floating base
(prismatic x, prismatic z, revolute pitch at the torso origin), the head on its tilt joint, two
rigid arms on their shoulder pitch joints (elbows locked straight, the arm hanging in the sagittal
plane at zero angle, the hand tip at its far end where half the object mass sits) and two legs of
hip pitch, knee and ankle pitch. Yaw and roll joints are locked at zero and their links ride with
the trunk (hip yaw/roll servos) or with the foot (ankle pitch link).

Sign convention: every revolute axis is -y in the URDF (see `dynamics.plane`), so every angle is
counterclockwise in the paper frame for both sides: ROBOTIS mirrors the left side instead, and the
left hip, knee and shoulder and the right ankle of this model turn the other way from the hardware.
In this convention hip flexion, ankle dorsiflexion (toe up) and swinging the hand forward are
positive, knee flexion is negative, and the arms point forward and horizontal at q = pi/2.

Masses: the ROBOTIS URDF totals 3.147 kg. `masses="paper"` (default) scales the links of each group
uniformly (mass and inertia, CoM kept) to the paper's breakdown: torso with head 1.74 kg, each arm
0.23 kg, each leg 0.59 kg (hip servos, thigh, shank, foot), 3.38 kg in all. `masses="urdf"` keeps
the ROBOTIS values. Only the in-plane inertia (mass, CoM x/z, Iyy) enters the planar dynamics;
the URDF's ixx and izz are set equal to Iyy so that the tensor is physically valid.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Literal

import numpy as np

from bsb_explorer.dynamics.plane import PITCH_AXIS_URDF

if TYPE_CHECKING:
    import pinocchio as pin

Masses = Literal["paper", "urdf"]
GRAVITY = 9.8062
FOOT_LENGTH = 0.127
SOLE_TOE = 0.0635
"""Toe and heel of the sole, from the sole centre (0.0634 / -0.0636 from the ankle axis)."""
SOLE_HEEL = -0.0635
TORQUE_LIMIT = 3.56
SPEED_LIMIT = 4.82
MU = 1.0
"""Static friction coefficient of the soles. The paper gives none; ROBOTIS's Gazebo model uses
1.5 for the feet. 1.0 is the conservative choice. It binds in some solutions (e.g. 0.6 kg,
backward, hip 0.19 m), so it changes results there: the sweeps report it in `active["friction"]`."""
PAPER_MASSES = {"torso": 1.74, "arm": 0.23, "leg": 0.59}

BASE_JOINTS = ("base_x", "base_z", "base_pitch")
ACTUATED_JOINTS = (
    "head_tilt",
    "l_hip_pitch", "l_knee", "l_ank_pitch",
    "l_sho_pitch",
    "r_hip_pitch", "r_knee", "r_ank_pitch",
    "r_sho_pitch",
)
JOINT_NAMES = BASE_JOINTS + ACTUATED_JOINTS
"""The solver's coordinate order, which is Pinocchio's depth-first order of the URDF (tested)."""
LEGS = {side: (f"{side}_hip_pitch", f"{side}_knee", f"{side}_ank_pitch") for side in ("r", "l")}
ARMS = ("r_sho_pitch", "l_sho_pitch")
FOOT_LINKS = {"r": "r_foot_link", "l": "l_foot_link"}
SOLE_FRAMES = {"r": "r_sole", "l": "l_sole"}
HAND_FRAMES = ("r_hand", "l_hand")
CLEARANCE_FRAMES = ("r_hand", "l_hand", "torso_bottom_front", "torso_bottom_back")
"""Body points other than the soles that could reach the ground (paper eq. 14); the knees cannot
within the joint limits (the ankle stops the shank at the horizontal, above the ankle axis)."""

JOINT_LIMITS = {
    "head_tilt": (-0.5 * math.pi, 0.5 * math.pi),
    "r_sho_pitch": (-0.9 * math.pi, 0.9 * math.pi),
    "l_sho_pitch": (-0.9 * math.pi, 0.9 * math.pi),
    "r_hip_pitch": (-0.4 * math.pi, 0.65 * math.pi),
    "l_hip_pitch": (-0.4 * math.pi, 0.65 * math.pi),
    "r_knee": (-0.8 * math.pi, 0.1 * math.pi),
    "l_knee": (-0.8 * math.pi, 0.1 * math.pi),
    "r_ank_pitch": (-0.45 * math.pi, 0.5 * math.pi),
    "l_ank_pitch": (-0.45 * math.pi, 0.5 * math.pi),
}
"""Joint ranges in this model's convention (rad).

ROBOTIS's software limits are hip pitch +-0.4 pi, knee [-0.7 pi, 0.1 pi], ankle pitch +-0.45 pi,
shoulder pitch +-0.5 pi and head tilt +-0.5 pi. Under them an upright-torso squat with the CoM over
the feet does not exist below a hip height of about 0.14 m: at 0.12 m the sweep's poses need hip
flexion up to 1.76 rad, knee flexion 2.30 rad and ankle dorsiflexion 1.41 rad (rear foot, sl = 0.5
fl). The paper used encoder-measured ranges of motion, which it does not list, and computed poses
down to 0.12 m, so the flexion sides are widened to the smallest multiples of 0.05 pi that hold
every initial pose of its sweeps (0 to 1.5 kg, both step lengths) with at least 0.15 rad to spare
for the balancing motion: hip flexion 0.65 pi (2.04 rad), knee flexion 0.8 pi (2.51 rad), ankle
dorsiflexion 0.5 pi (1.57 rad). The other sides keep the ROBOTIS values. The shoulder gets the
URDF's +-0.9 pi because the arms-forward pose needs exactly +pi/2, the ROBOTIS bound; the task bound
on the arm orientation (-pi/4 to pi/2 from the horizontal, paper eq. 16) is the tighter constraint
in the problem. `tests/test_op3_pose.py` checks the margin.
"""

# Planar inertials (mass kg, CoM (x, z) m in the parent joint's frame, Iyy kg m^2 about the CoM),
# from shared/op3/op3_params.json: links of the ROBOTIS URDF, lumped per planar segment where
# the JSON's `planar_segments_for_sagittal_model` gives them (legs at zero, arm hanging straight).
_TRUNK_PARTS = (  # in body_link, each with its mass group
    ("torso", 1.34928, (-0.01501, 0.06582), 0.00296939),  # body_link
    ("torso", 0.01176, (0.00133, 0.14473), 1.65e-06),  # head_pan_link
    ("leg", 0.01181, (-0.00157, -0.00774), 4.3e-06),  # r_hip_yaw_link
    ("leg", 0.17886, (-0.02012, -0.04064), 0.00012523),  # r_hip_roll_link
    ("leg", 0.01181, (-0.00157, -0.00774), 4.3e-06),  # l_hip_yaw_link
    ("leg", 0.17886, (-0.02012, -0.04064), 0.00012523),  # l_hip_roll_link
)
_SEGMENTS = {  # segment -> (mass group, mass, CoM, Iyy)
    "head": ("torso", 0.13631, (0.0023, 0.0277), 8.721e-05),
    "arm": ("arm", 0.23061, (0.0004312, -0.0731329), 0.0008167),
    "thigh": ("leg", 0.11543, (0.00059, -0.08408), 9.613e-05),
    "shank": ("leg", 0.04015, (0.0, -0.055), 2.751e-05),
    "foot": ("leg", 0.2482, (-0.0146745, 0.0010378), 0.0003026),
}
_URDF_GROUP_MASS = {"torso": 1.49735, "arm": 0.23061, "leg": 0.59445}

# Joint origins (x, z) in the parent frame, m, with the lateral offsets (y) that only place the
# limbs side by side for a viewer. Hip, knee and ankle pitch axes are vertically aligned.
HEAD_TILT_ORIGIN = (0.009, 0.165)
SHOULDER_ORIGIN = (-0.001, 0.111)
HIP_ORIGIN = (0.0001, -0.0285)
KNEE_ORIGIN = (0.0, -0.11015)
ANKLE_ORIGIN = (0.0, -0.11)
SOLE_IN_FOOT = (-0.0001, -0.0305)
HAND_IN_ARM = (0.019, -0.2504)
"""Hand tip from the shoulder pitch axis with the arm hanging straight (elbow locked)."""
_LATERAL = {"arm": 0.0885, "leg": 0.054}
_TORSO_BOX = ((-0.06, 0.035), (-0.05, 0.14), 0.13)  # x range, z range, width


def lump(parts) -> tuple[float, np.ndarray, float]:
    """Mass, CoM and Iyy about the CoM of rigidly joined planar parts [(mass, (x, z), Iyy), ...]."""
    mass = sum(m for m, _, _ in parts)
    com = sum(m * np.asarray(c, dtype=float) for m, c, _ in parts) / mass
    iyy = sum(i + m * float(np.sum((np.asarray(c) - com) ** 2)) for m, c, i in parts)
    return mass, com, iyy


def segment_inertials(masses: Masses = "paper") -> dict[str, tuple[float, np.ndarray, float]]:
    """Planar inertial (mass, CoM (x, z) in the segment's joint frame, Iyy) of each segment."""
    if masses not in ("paper", "urdf"):
        raise ValueError(f"masses must be 'paper' or 'urdf', not {masses!r}")
    scale = {g: (PAPER_MASSES[g] / _URDF_GROUP_MASS[g] if masses == "paper" else 1.0) for g in PAPER_MASSES}
    out = {name: (scale[g] * m, np.array(c), scale[g] * i) for name, (g, m, c, i) in _SEGMENTS.items()}
    out["trunk"] = lump([(scale[g] * m, c, scale[g] * i) for g, m, c, i in _TRUNK_PARTS])
    return out


def _xyz(xz, lateral: float = 0.0) -> str:
    return f"{xz[0]:.9g} {lateral:.9g} {xz[1]:.9g}"


def _inertial(mass: float, com, iyy: float) -> str:
    return (
        f'<inertial><origin xyz="{_xyz(com)}" rpy="0 0 0"/><mass value="{mass:.9g}"/>'
        f'<inertia ixx="{iyy:.9g}" ixy="0" ixz="0" iyy="{iyy:.9g}" iyz="0" izz="{iyy:.9g}"/></inertial>'
    )


def _visual(shape: str, centre, lateral: float = 0.0) -> str:
    return f'<visual><origin xyz="{_xyz(centre, lateral)}" rpy="0 0 0"/><geometry>{shape}</geometry></visual>'


def _box(dx: float, dy: float, dz: float) -> str:
    return f'<box size="{dx:.9g} {dy:.9g} {dz:.9g}"/>'


def _cylinder(radius: float, length: float) -> str:
    return f'<cylinder radius="{radius:.9g}" length="{length:.9g}"/>'


def _link(name: str, body: str = "") -> str:
    return f'<link name="{name}">{body}</link>'


def _joint(name: str, kind: str, parent: str, child: str, origin, lateral: float = 0.0,
           axis=PITCH_AXIS_URDF, limits=(-1e3, 1e3), effort: float = 0.0, velocity: float = 0.0) -> str:
    text = f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
    text += f'<origin xyz="{_xyz(origin, lateral)}" rpy="0 0 0"/>'
    if kind != "fixed":
        text += f'<axis xyz="{" ".join(f"{a:g}" for a in axis)}"/>'
        text += f'<limit lower="{limits[0]:.9g}" upper="{limits[1]:.9g}" effort="{effort:g}" velocity="{velocity:g}"/>'
    return text + "</joint>"


def _actuated(name: str, parent: str, child: str, origin, lateral: float = 0.0) -> str:
    return _joint(name, "revolute", parent, child, origin, lateral, limits=JOINT_LIMITS[name],
                  effort=TORQUE_LIMIT, velocity=SPEED_LIMIT)


def planar_urdf(masses: Masses = "paper") -> str:
    """The planar OP3 exactly as the solver uses it, as a URDF string (joints in solver order)."""
    seg = segment_inertials(masses)
    (x0, x1), (z0, z1), width = _TORSO_BOX
    parts = [
        '<?xml version="1.0"?>',
        f'<robot name="op3_sagittal_{masses}">',
        _link("world"),
        _joint("base_x", "prismatic", "world", "base_x_link", (0, 0), axis=(1, 0, 0), limits=(-1, 1)),
        _link("base_x_link"),
        _joint("base_z", "prismatic", "base_x_link", "base_z_link", (0, 0), axis=(0, 0, 1), limits=(-1, 1)),
        _link("base_z_link"),
        _joint("base_pitch", "revolute", "base_z_link", "body_link", (0, 0), limits=(-math.pi, math.pi)),
        _link("body_link", _inertial(*seg["trunk"])
              + _visual(_box(x1 - x0, width, z1 - z0), ((x0 + x1) / 2, (z0 + z1) / 2))),
        _joint("torso_bottom_front_fixed", "fixed", "body_link", "torso_bottom_front", (x1, z0)),
        _link("torso_bottom_front"),
        _joint("torso_bottom_back_fixed", "fixed", "body_link", "torso_bottom_back", (x0, z0)),
        _link("torso_bottom_back"),
        _actuated("head_tilt", "body_link", "head_link", HEAD_TILT_ORIGIN),
        _link("head_link", _inertial(*seg["head"]) + _visual(_box(0.08, 0.09, 0.08), (0.005, 0.03))),
    ]
    for side, sign in (("l", 1.0), ("r", -1.0)):
        leg_y, arm_y = sign * _LATERAL["leg"], sign * _LATERAL["arm"]
        thigh, shank, foot, arm = (f"{side}_{p}_link" for p in ("thigh", "shank", "foot", "arm"))
        parts += [
            _actuated(f"{side}_hip_pitch", "body_link", thigh, HIP_ORIGIN, leg_y),
            _link(thigh, _inertial(*seg["thigh"])
                  + _visual(_cylinder(0.022, -KNEE_ORIGIN[1]), (0, KNEE_ORIGIN[1] / 2))),
            _actuated(f"{side}_knee", thigh, shank, KNEE_ORIGIN),
            _link(shank, _inertial(*seg["shank"])
                  + _visual(_cylinder(0.02, -ANKLE_ORIGIN[1]), (0, ANKLE_ORIGIN[1] / 2))),
            _actuated(f"{side}_ank_pitch", shank, foot, ANKLE_ORIGIN),
            _link(foot, _inertial(*seg["foot"])
                  + _visual(_box(FOOT_LENGTH, 0.08, 0.01), (SOLE_IN_FOOT[0], SOLE_IN_FOOT[1] + 0.005))),
            _joint(f"{side}_sole_fixed", "fixed", foot, f"{side}_sole", SOLE_IN_FOOT),
            _link(f"{side}_sole"),
            _actuated(f"{side}_sho_pitch", "body_link", arm, SHOULDER_ORIGIN, arm_y),
            _link(arm, _inertial(*seg["arm"])
                  + _visual(_cylinder(0.02, -HAND_IN_ARM[1]), (HAND_IN_ARM[0], HAND_IN_ARM[1] / 2))),
            _joint(f"{side}_hand_fixed", "fixed", arm, f"{side}_hand", HAND_IN_ARM),
            _link(f"{side}_hand"),
        ]
    parts.append("</robot>")
    return "\n".join(parts) + "\n"


def load_model(urdf: str) -> pin.Model:
    """A Pinocchio model of a planar URDF string (fixed root, base joints first), with g = 9.8062."""
    import pinocchio as pin  # here: the model's constants and URDF text are read without Pinocchio

    model = pin.buildModelFromXML(urdf)
    model.gravity.linear = np.array([0.0, 0.0, -GRAVITY])
    return model


def build_model(masses: Masses = "paper") -> pin.Model:
    """The Pinocchio model of `planar_urdf(masses)`."""
    return load_model(planar_urdf(masses))


def with_object(model: pin.Model, mass: float) -> pin.Model:
    """A copy of a Pinocchio model with the object, `mass` kg, as point masses split at the hands."""
    import pinocchio as pin

    model = model.copy()
    for name in HAND_FRAMES:
        frame = model.frames[model.getFrameId(name)]
        model.inertias[frame.parentJoint] += pin.Inertia(mass / len(HAND_FRAMES), frame.placement.translation,
                                                         np.zeros((3, 3)))
    return model
