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

Collision primitives (`Capsule`: chest, head, thighs, shanks, arms and the object at the hands) are
fixed in their joints' frames; `planar_urdf` writes them as `<collision>` elements and
`op3_collision` gives their planar clearances, which the NLPs keep non-negative.

Masses: the ROBOTIS URDF totals 3.147 kg. `masses="paper"` (default) scales the links of each group
uniformly (mass and inertia, CoM kept) to the paper's breakdown: torso with head 1.74 kg, each arm
0.23 kg, each leg 0.59 kg (hip servos, thigh, shank, foot), 3.38 kg in all. `masses="urdf"` keeps
the ROBOTIS values. Only the in-plane inertia (mass, CoM x/z, Iyy) enters the planar dynamics;
the URDF's ixx and izz are set equal to Iyy so that the tensor is physically valid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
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

ROBOTIS_LIMITS = {
    "head_tilt": (-0.5 * math.pi, 0.5 * math.pi),
    "r_sho_pitch": (-0.5 * math.pi, 0.5 * math.pi),
    "l_sho_pitch": (-0.5 * math.pi, 0.5 * math.pi),
    "r_hip_pitch": (-0.4 * math.pi, 0.4 * math.pi),
    "l_hip_pitch": (-0.4 * math.pi, 0.4 * math.pi),
    "r_knee": (-0.7 * math.pi, 0.1 * math.pi),
    "l_knee": (-0.7 * math.pi, 0.1 * math.pi),
    "r_ank_pitch": (-0.45 * math.pi, 0.45 * math.pi),
    "l_ank_pitch": (-0.45 * math.pi, 0.45 * math.pi),
}
"""ROBOTIS's software joint limits (shared/op3, op3_kinematics_dynamics.cpp) in this model's convention."""
POSE_MARGIN = 0.1
"""Room (rad) a widened bound leaves beyond the deepest initial pose, for the balancing motion."""
HIP_FLEXION, KNEE_FLEXION, ANKLE_DORSIFLEXION = 1.86, -2.41, 1.52
"""The three widened bounds of the default ranges (rad); see LIMITS."""
Limits = Literal["default", "wide"]


def _sides(joint: str, low: float, high: float) -> dict[str, tuple[float, float]]:
    """The same range for the right and the left `joint` (e.g. "hip_pitch")."""
    return {f"{s}_{joint}": (low, high) for s in ("r", "l")}


LIMITS: dict[str, dict[str, tuple[float, float]]] = {
    "default": {
        **ROBOTIS_LIMITS,
        **_sides("hip_pitch", ROBOTIS_LIMITS["r_hip_pitch"][0], HIP_FLEXION),
        **_sides("knee", KNEE_FLEXION, ROBOTIS_LIMITS["r_knee"][1]),
        **_sides("ank_pitch", ROBOTIS_LIMITS["r_ank_pitch"][0], ANKLE_DORSIFLEXION),
    },
    "wide": {
        **ROBOTIS_LIMITS,
        **_sides("sho_pitch", -0.9 * math.pi, 0.9 * math.pi),
        **_sides("hip_pitch", ROBOTIS_LIMITS["r_hip_pitch"][0], 0.65 * math.pi),
        **_sides("knee", -0.8 * math.pi, ROBOTIS_LIMITS["r_knee"][1]),
        **_sides("ank_pitch", ROBOTIS_LIMITS["r_ank_pitch"][0], 0.5 * math.pi),
    },
}
"""Joint ranges in this model's convention (rad), by variant (a condition's `limits`).

"default": ROBOTIS's software limits (ROBOTIS_LIMITS: hip pitch +-0.4 pi, knee [-0.7 pi, 0.1 pi],
ankle pitch +-0.45 pi, shoulder pitch +-0.5 pi, head tilt +-0.5 pi), widened only where the paper's
initial poses (hip heights 0.12-0.19 m, Sec. 7.2) do not fit, and there only on the side they
need. The upright squat with the CoM over the feet needs, at hip 0.12 m (rear foot, sl = 0.5 fl),
hip flexion 1.758 rad (ROBOTIS 1.257), knee flexion 2.304 rad (ROBOTIS 2.199) and ankle
dorsiflexion 1.413 rad (ROBOTIS 1.414, no room left to move); under ROBOTIS's ranges the poses
exist only from a hip height of 0.176 m. Each of these three bounds is the deepest initial pose of
the Fig. 6-9 sweeps and the lifting tasks (0 to 1.5 kg, both step lengths) plus POSE_MARGIN,
rounded up to 0.01 rad: hip flexion 1.86 rad (0.59 pi), knee flexion 2.41 rad (0.77 pi), ankle
dorsiflexion 1.52 rad (0.48 pi). The shoulder keeps ROBOTIS's +-0.5 pi: the arms-forward pose needs
exactly +pi/2, at that bound. With it and the arm orientation bound (eq. 16, Phi >= -pi/4), the
trunk pitches forward by at most pi/4 plus what the shoulder's lower side allows.
`tests/test_op3_pose.py` checks the margin.

"wide": the ranges the project used before (issue 13), kept for comparison: hip flexion 0.65 pi,
knee flexion 0.8 pi, ankle dorsiflexion 0.5 pi, shoulder pitch +-0.9 pi (the URDF's placeholder).
With them the BSB solutions pitched the trunk forward by 1.35-2.04 rad, the hips at 0.65 pi.
"""
JOINT_LIMITS = LIMITS["default"]


def joint_limits(limits: str = "default") -> dict[str, tuple[float, float]]:
    """The joint ranges of a variant of LIMITS; ValueError for an unknown name."""
    if limits not in LIMITS:
        raise ValueError(f"limits must be one of {', '.join(LIMITS)}, not {limits!r}")
    return LIMITS[limits]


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


@dataclass(frozen=True)
class Capsule:
    """A segment `ends` (two (x, z) points in the joint's frame, m) swept by a disc of `radius`."""

    name: str
    joint: str
    link: str
    ends: tuple[tuple[float, float], tuple[float, float]]
    radius: float


OBJECT_RADIUS = 0.04
TORSO = Capsule("torso", "base_pitch", "body_link", ((-0.0125, 0.04), (-0.0125, 0.09)), 0.045)
"""The chest above the hip servos: the capsule that fits the torso box's depth (x -0.06 to 0.035 m)
and clears the thighs' hip ends (0.0697 m from its lower end, 0.067 m the sum of radii), so a thigh
meets it only when the hip flexes past about 110 degrees."""
HEAD = Capsule("head", "head_tilt", "head_link", ((0.005, 0.03), (0.005, 0.03)), 0.05)


def _side(side: str) -> dict[str, Capsule]:
    return {
        "thigh": Capsule(f"{side}_thigh", f"{side}_hip_pitch", f"{side}_thigh_link", ((0.0, 0.0), KNEE_ORIGIN),
                         0.022),
        "shank": Capsule(f"{side}_shank", f"{side}_knee", f"{side}_shank_link", ((0.0, 0.0), ANKLE_ORIGIN),
                         0.02),
        "arm": Capsule(f"{side}_arm", f"{side}_sho_pitch", f"{side}_arm_link", ((0.0, 0.0), HAND_IN_ARM), 0.02),
    }


CAPSULES = {side: _side(side) for side in ("r", "l")}
OBJECT = Capsule("object", "r_sho_pitch", "object_link", (HAND_IN_ARM, HAND_IN_ARM), OBJECT_RADIUS)
"""The object's section in the plane, at the hands (both arms share their angle, eq. 16). In the URDF
it is a cylinder across the hands on a link of its own, `object_link`, fixed at the right hand."""



def all_capsules() -> tuple[Capsule, ...]:
    """Every collision primitive of the robot and the object, once each."""
    return (TORSO, HEAD, *(c for side in CAPSULES.values() for c in side.values()), OBJECT)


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


def _collision(shape: str, centre, rpy=(0.0, 0.0, 0.0), lateral: float = 0.0) -> str:
    return (f'<collision><origin xyz="{_xyz(centre, lateral)}" rpy="{" ".join(f"{a:.9g}" for a in rpy)}"/>'
            f'<geometry>{shape}</geometry></collision>')


def _sphere(radius: float) -> str:
    return f'<sphere radius="{radius:.9g}"/>'


def capsule_collision(capsule: Capsule) -> str:
    """A capsule as URDF `<collision>` elements: a cylinder along its segment and a sphere at each end."""
    (ax, az), (bx, bz) = capsule.ends
    spheres = _collision(_sphere(capsule.radius), (ax, az))
    length = math.hypot(bx - ax, bz - az)
    if length == 0.0:
        return spheres
    pitch = math.atan2(bx - ax, bz - az)  # turns the cylinder's z axis onto the segment
    return (_collision(_cylinder(capsule.radius, length), ((ax + bx) / 2, (az + bz) / 2), (0.0, pitch, 0.0))
            + spheres + _collision(_sphere(capsule.radius), (bx, bz)))


def _object_collision() -> str:
    """The object: a cylinder across the hands (its axis lateral), from the right hand to the left."""
    return _collision(_cylinder(OBJECT.radius, 2 * _LATERAL["arm"]), (0.0, 0.0), (math.pi / 2, 0.0, 0.0),
                      _LATERAL["arm"])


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


def planar_urdf(masses: Masses = "paper", limits: Limits = "default") -> str:
    """The planar OP3 exactly as the solver uses it, as a URDF string (joints in solver order), with the
    joint ranges of `limits` and the collision primitives (`Capsule`) of the robot and the object."""
    seg = segment_inertials(masses)
    ranges = joint_limits(limits)

    def _actuated(name: str, parent: str, child: str, origin, lateral: float = 0.0) -> str:
        return _joint(name, "revolute", parent, child, origin, lateral, limits=ranges[name],
                      effort=TORQUE_LIMIT, velocity=SPEED_LIMIT)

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
              + _visual(_box(x1 - x0, width, z1 - z0), ((x0 + x1) / 2, (z0 + z1) / 2)) + capsule_collision(TORSO)),
        _joint("torso_bottom_front_fixed", "fixed", "body_link", "torso_bottom_front", (x1, z0)),
        _link("torso_bottom_front"),
        _joint("torso_bottom_back_fixed", "fixed", "body_link", "torso_bottom_back", (x0, z0)),
        _link("torso_bottom_back"),
        _actuated("head_tilt", "body_link", "head_link", HEAD_TILT_ORIGIN),
        _link("head_link", _inertial(*seg["head"]) + _visual(_box(0.08, 0.09, 0.08), (0.005, 0.03))
              + capsule_collision(HEAD)),
    ]
    for side, sign in (("l", 1.0), ("r", -1.0)):
        leg_y, arm_y = sign * _LATERAL["leg"], sign * _LATERAL["arm"]
        thigh, shank, foot, arm = (f"{side}_{p}_link" for p in ("thigh", "shank", "foot", "arm"))
        capsules = CAPSULES[side]
        parts += [
            _actuated(f"{side}_hip_pitch", "body_link", thigh, HIP_ORIGIN, leg_y),
            _link(thigh, _inertial(*seg["thigh"])
                  + _visual(_cylinder(0.022, -KNEE_ORIGIN[1]), (0, KNEE_ORIGIN[1] / 2))
                  + capsule_collision(capsules["thigh"])),
            _actuated(f"{side}_knee", thigh, shank, KNEE_ORIGIN),
            _link(shank, _inertial(*seg["shank"])
                  + _visual(_cylinder(0.02, -ANKLE_ORIGIN[1]), (0, ANKLE_ORIGIN[1] / 2))
                  + capsule_collision(capsules["shank"])),
            _actuated(f"{side}_ank_pitch", shank, foot, ANKLE_ORIGIN),
            _link(foot, _inertial(*seg["foot"])
                  + _visual(_box(FOOT_LENGTH, 0.08, 0.01), (SOLE_IN_FOOT[0], SOLE_IN_FOOT[1] + 0.005))),
            _joint(f"{side}_sole_fixed", "fixed", foot, f"{side}_sole", SOLE_IN_FOOT),
            _link(f"{side}_sole"),
            _actuated(f"{side}_sho_pitch", "body_link", arm, SHOULDER_ORIGIN, arm_y),
            _link(arm, _inertial(*seg["arm"])
                  + _visual(_cylinder(0.02, -HAND_IN_ARM[1]), (HAND_IN_ARM[0], HAND_IN_ARM[1] / 2))
                  + capsule_collision(capsules["arm"])),
            _joint(f"{side}_hand_fixed", "fixed", arm, f"{side}_hand", HAND_IN_ARM),
            _link(f"{side}_hand"),
        ]
    parts += [_joint("object_fixed", "fixed", "r_arm_link", OBJECT.link, HAND_IN_ARM),
              _link(OBJECT.link, _object_collision()), "</robot>"]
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
