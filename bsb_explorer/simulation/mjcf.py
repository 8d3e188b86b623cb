"""MuJoCo models (MJCF text) built from the project's own planar descriptions.

The joints, masses, centres of mass and inertias are read from the same `PlanarJoint` tree the NLP
uses (`dynamics.tree.PlanarTree` for the OP3; the `ReducedMechanism` numbers for the 2-DoF
mechanism), so the simulated robot is the NLP's robot. Paper frame (X forward, Y up, angles
counterclockwise about Z) maps to MuJoCo's world as (X, Y) -> (x, z) and Z -> -y: every hinge turns
about (0, -1, 0), as every revolute joint of the URDFs does (`dynamics.plane`). The root is planar,
slide x, slide z and hinge pitch, in one body, in the NLP's coordinate order, so MuJoCo's qpos and
qvel are the NLP's q and qdot number for number.

Contact: the soles (the reduced mechanism's support link) are boxes whose bottom face is the sole
plane, on a ground plane, with the NLP's friction coefficient; every other body carries coarse
capsules/spheres that only serve to notice a fall. Robot geoms collide with the ground only (a
planar model's limbs overlap side by side).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Literal

if TYPE_CHECKING:  # the tree loads CasADi and Pinocchio; `simulation.settings` reads this module without them
    from bsb_explorer.dynamics.tree import PlanarJoint

Variant = Literal["ideal", "servo"]
TIMESTEP = 0.0005
"""Integration step (s). Half the 1 ms the design allows: the contact time constant below must be at
least two steps, and the light reduced support link stays well resolved."""
CONTACT_SOLREF = (0.004, 1.0)
"""Contact time constant and damping ratio (MuJoCo Menagerie OP3, shared/op3/mujoco_facts.md): stiff
enough that quiet standing sinks about 0.2 mm, soft enough for the step above."""
NOSLIP_ITERATIONS = 20
"""MuJoCo's friction is soft like its normal contact, so a sole under a tangential load creeps
(0.6 mm in 2 s of quiet standing with the reduced mechanism, measured); the no-slip post-pass
removes that creep inside the friction cone and leaves sliding outside it."""
SOLE_THICKNESS = 0.008
"""Sole box thickness (m), the Menagerie foot box (half-height 0.004 m)."""
SOLE_WIDTH = 0.056
"""Sole box width (m), the Menagerie foot box 1 (0.127 m x 0.056 m)."""
POINT_INERTIA = 1e-10
"""Rotational inertia (kg m^2) given to point masses: MuJoCo needs a positive one; this changes the
mass matrix by 1e-10, far below the 1e-6 the Pinocchio comparison asks."""


@dataclass(frozen=True)
class Servo:
    """Joint-side servo properties added to every actuated joint (zero in the `ideal` variant)."""

    armature: float = 0.0  # kg m^2, reflected rotor inertia
    damping: float = 0.0  # N m s/rad
    frictionloss: float = 0.0  # N m


VARIANTS: dict[str, Servo] = {
    "ideal": Servo(),
    # the MuJoCo Menagerie OP3 servos (XM430-W350), shared/op3/mujoco_facts.md
    "servo": Servo(armature=0.045, damping=1.084, frictionloss=0.03),
}


@dataclass(frozen=True)
class Geom:
    """A collision shape on the body of joint `body`: a box (centre, half sizes X, Y), a capsule
    (segment ends a, b and radius) or a sphere (centre a, radius), in that joint's paper frame."""

    name: str
    body: int
    kind: Literal["box", "capsule", "sphere"]
    a: tuple[float, float]
    b: tuple[float, float] = (0.0, 0.0)
    radius: float = 0.0
    lateral: float = 0.0


@dataclass(frozen=True)
class Sole:
    """A flat contact surface: its centre (paper frame of joint `body`) and length along X."""

    name: str
    body: int
    centre: tuple[float, float]
    length: float
    lateral: float = 0.0


@dataclass(frozen=True)
class PlanarSpec:
    """Everything the MJCF needs: the joint tree (the first three joints are the planar root),
    point masses welded to bodies (the object), contact geometry and the actuated joints."""

    name: str
    joints: Sequence[PlanarJoint]
    actuated: Sequence[str]
    soles: Sequence[Sole]
    geoms: Sequence[Geom] = ()
    point_masses: Sequence[tuple[str, int, float, tuple[float, float]]] = ()  # (name, body, kg, (X, Y))
    limits: dict[str, tuple[float, float]] = field(default_factory=dict)
    friction: float = 1.0


def _v(x: float, y: float, lateral: float = 0.0) -> str:
    """A paper point (X, Y) as MuJoCo 'x y z'."""
    return f"{x:.12g} {lateral:.12g} {y:.12g}"


def _inertial(mass: float, com, inertia: float) -> str:
    # only the pitch inertia acts in the plane; the other two equal it so the tensor is valid
    i = max(inertia, POINT_INERTIA)
    return f'<inertial pos="{_v(*com)}" mass="{mass:.12g}" diaginertia="{i:.12g} {i:.12g} {i:.12g}"/>'


def _joint_xml(j: PlanarJoint, spec: PlanarSpec, servo: Servo) -> str:
    if j.revolute:
        axis = f"0 {-j.axis:g} 0"  # paper +Z is MuJoCo -y
        text = f'<joint name="{j.name}" type="hinge" axis="{axis}"'
    else:
        text = f'<joint name="{j.name}" type="slide" axis="{j.axis[0]:.12g} 0 {j.axis[1]:.12g}"'
    if j.name in spec.actuated:
        text += f' armature="{servo.armature:g}" damping="{servo.damping:g}" frictionloss="{servo.frictionloss:g}"'
    if j.name in spec.limits:
        lo, hi = spec.limits[j.name]
        text += f' range="{lo:.12g} {hi:.12g}"'
    return text + "/>"


def _geom_xml(g: Geom) -> str:
    if g.kind == "box":
        return (f'<geom name="{g.name}" type="box" pos="{_v(*g.a, g.lateral)}" '
                f'size="{g.b[0]:.12g} {SOLE_WIDTH / 2:.12g} {g.b[1]:.12g}"/>')
    if g.kind == "capsule":
        return (f'<geom name="{g.name}" type="capsule" size="{g.radius:.12g}" '
                f'fromto="{_v(*g.a, g.lateral)} {_v(*g.b, g.lateral)}"/>')
    return f'<geom name="{g.name}" type="sphere" size="{g.radius:.12g}" pos="{_v(*g.a, g.lateral)}"/>'


def _sole_xml(s: Sole) -> str:
    """The sole box (bottom face on the sole plane) and sites at its heel and toe edges."""
    half = s.length / 2
    x, y = s.centre
    box = Geom(s.name, s.body, "box", (x, y + SOLE_THICKNESS / 2), (half, SOLE_THICKNESS / 2), lateral=s.lateral)
    return (_geom_xml(box) + f'<site name="{s.name}_heel" pos="{_v(x - half, y, s.lateral)}"/>'
            f'<site name="{s.name}_toe" pos="{_v(x + half, y, s.lateral)}"/>'
            f'<site name="{s.name}_centre" pos="{_v(x, y, s.lateral)}"/>')


def _rotation(angle: float) -> str:
    """MuJoCo quaternion of a paper rotation `angle` about Z (= MuJoCo -y)."""
    return f"{math.cos(angle / 2):.12g} 0 {-math.sin(angle / 2):.12g} 0"


def mjcf(spec: PlanarSpec, variant: Variant = "ideal") -> str:
    """The MJCF text of `spec` in `variant`."""
    servo = VARIANTS[variant]
    joints = list(spec.joints)
    root = joints[:3]
    if [j.revolute for j in root] != [False, False, True] or any(j.mass for j in root[:2]):
        raise ValueError("the first three joints must be the planar root: slide, slide, hinge (massless slides)")
    children: dict[int, list[int]] = {}
    for i, j in enumerate(joints[3:], start=3):
        children.setdefault(j.parent, []).append(i)

    def body(i: int) -> str:
        j = joints[i]
        head = "".join(_joint_xml(r, spec, servo) for r in root) if i == 2 else _joint_xml(j, spec, servo)
        parts = [head, _inertial(j.mass, j.com, j.inertia) if j.mass > 0 else ""]
        parts += [_geom_xml(g) for g in spec.geoms if g.body == i]
        parts += [_sole_xml(s) for s in spec.soles if s.body == i]
        for name, b, mass, pos in spec.point_masses:
            if b == i and mass > 0:  # welded: no joint, so it moves with the body (the object at the hands)
                parts.append(f'<body name="{name}" pos="{_v(*pos)}">{_inertial(mass, (0, 0), 0.0)}</body>')
        parts += [body(c) for c in children.get(i, [])]
        pos = (0.0, 0.0) if i == 2 else j.origin
        return f'<body name="{j.name}" pos="{_v(*pos)}" quat="{_rotation(j.angle)}">{"".join(parts)}</body>'

    motors = "".join(f'<motor name="{n}" joint="{n}" gear="1"/>' for n in spec.actuated)
    mu = spec.friction
    return f"""<mujoco model="{spec.name}_{variant}">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="{TIMESTEP}" gravity="0 0 -9.8062" integrator="implicitfast" cone="elliptic"
    noslip_iterations="{NOSLIP_ITERATIONS}"/>
  <default><geom contype="1" conaffinity="0" condim="3" friction="{mu:g} 0.005 0.0001"
    solref="{CONTACT_SOLREF[0]:g} {CONTACT_SOLREF[1]:g}"/></default>
  <worldbody>
    <geom name="ground" type="plane" size="5 5 0.1" contype="0" conaffinity="1"/>
    {body(2)}
  </worldbody>
  <actuator>{motors}</actuator>
</mujoco>
"""
