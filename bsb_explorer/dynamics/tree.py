"""Planar whole-body dynamics as CasADi expressions, read from a Pinocchio model.

`PlanarTree` reads the joint tree, joint placements, axes, link inertias, frames and gravity of a
sagittal `pinocchio.Model` (revolute joints about the lateral axis, prismatic joints in the plane)
into the paper frame once; `PlanarTree.motion(q, qd, qdd)` then runs the forward recursion of
Newton-Euler in world coordinates on CasADi symbols (or numbers), and its `Motion` answers joint
torques (the backward recursion), CoM, centroidal momentum and frame positions, velocities and
accelerations. Point masses at frames (the object, paper Sec. 4.1) and external wrenches (the
contacts) enter as arguments, so the object mass can be a symbolic NLP parameter.

Two-vectors are tuples of scalars: CasADi SX graphs stay small that way.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np
import pinocchio as pin

from bsb_explorer.dynamics import plane


def cross(a, b):
    """Z component of the planar cross product of two 2-vectors."""
    return a[0] * b[1] - a[1] * b[0]


def spin(w, r):
    """w x r for a scalar angular rate w about Z and a 2-vector r."""
    return (-w * r[1], w * r[0])


def add(*vs):
    return (sum(v[0] for v in vs), sum(v[1] for v in vs))


def sub(a, b):
    return (a[0] - b[0], a[1] - b[1])


def scale(s, v):
    return (s * v[0], s * v[1])


def rotate(angle, v):
    c, s = ca.cos(angle), ca.sin(angle)
    return (c * v[0] - s * v[1], s * v[0] + c * v[1])


@dataclass(frozen=True)
class PlanarJoint:
    """One joint with the body it carries, in the paper frame of its parent joint."""

    name: str
    parent: int  # index into PlanarTree.joints, -1 for the fixed world
    origin: tuple[float, float]
    angle: float  # rotation of the joint frame in its parent at q = 0
    revolute: bool
    axis: object  # revolute: +1/-1 (counterclockwise/clockwise); prismatic: direction (X, Y)
    mass: float
    com: tuple[float, float]
    inertia: float  # about the CoM, about Z


@dataclass(frozen=True)
class PlanarFrame:
    joint: int
    origin: tuple[float, float]
    angle: float


class PlanarTree:
    """The sagittal tree of a Pinocchio model; coordinates q in the model's joint order."""

    def __init__(self, model: pin.Model):
        self.names = tuple(model.names[1:])
        data = model.createData()
        pin.forwardKinematics(model, data, pin.neutral(model))
        joints = []
        for i in range(1, model.njoints):
            jmodel = model.joints[i]
            if jmodel.nq != 1 or jmodel.nv != 1:
                raise ValueError(f"joint {model.names[i]} is not a 1-DoF joint")
            motion = np.asarray(data.joints[i].S).ravel()  # (linear, angular), constant for 1-DoF joints
            revolute = np.linalg.norm(motion[3:]) > 0.5
            axis = plane.revolute_sign(motion[3:]) if revolute else tuple(plane.prismatic_direction(motion[:3]))
            placement, inertia = model.jointPlacements[i], model.inertias[i]
            joints.append(PlanarJoint(
                name=model.names[i], parent=model.parents[i] - 1,
                origin=tuple(plane.to_paper(placement.translation)), angle=plane.angle_of(placement.rotation),
                revolute=revolute, axis=axis, mass=float(inertia.mass),
                com=tuple(plane.to_paper(inertia.lever)),
                inertia=float(plane.PAPER_Z_IN_URDF @ inertia.inertia @ plane.PAPER_Z_IN_URDF),
            ))
        self.joints = tuple(joints)
        self.frames = {
            f.name: PlanarFrame(f.parentJoint - 1, tuple(plane.to_paper(f.placement.translation)),
                                plane.angle_of(f.placement.rotation))
            for f in model.frames if f.parentJoint > 0
        }
        self.gravity = tuple(plane.to_paper(model.gravity.linear))
        self.mass = sum(j.mass for j in self.joints)

    @property
    def nq(self) -> int:
        return len(self.joints)

    def index(self, joint: str) -> int:
        """Coordinate index of a joint."""
        return self.names.index(joint)

    def chain(self, frame: str) -> list[int]:
        """Indices of the joints from the root to the joint carrying `frame`."""
        out, i = [], self.frames[frame].joint
        while i >= 0:
            out.append(i)
            i = self.joints[i].parent
        return out[::-1]

    def motion(self, q, qd=None, qdd=None) -> Motion:
        """The forward Newton-Euler recursion at (q, qd, qdd); zero rates where omitted."""
        return Motion(self, q, qd, qdd)


class Motion:
    """World-frame pose, velocity and acceleration of every joint frame of a `PlanarTree`."""

    def __init__(self, tree: PlanarTree, q, qd=None, qdd=None):
        self.tree = tree
        n = tree.nq
        qd = [0.0] * n if qd is None else qd
        qdd = [0.0] * n if qdd is None else qdd
        zero = (0.0, 0.0)
        self.angle, self.pos, self.omega, self.vel, self.alpha, self.acc = [], [], [], [], [], []
        for i, j in enumerate(tree.joints):
            if j.parent < 0:
                th0, p0, w0, v0, a0, acc0 = 0.0, zero, 0.0, zero, 0.0, zero
            else:
                k = j.parent
                th0, p0, w0 = self.angle[k], self.pos[k], self.omega[k]
                v0, a0, acc0 = self.vel[k], self.alpha[k], self.acc[k]
            base = add(p0, rotate(th0, j.origin))
            th = th0 + j.angle
            if j.revolute:
                pos, w, al = base, w0 + j.axis * qd[i], a0 + j.axis * qdd[i]
                slide_v = slide_a = zero
                th = th + j.axis * q[i]
            else:
                u = rotate(th, j.axis)
                pos, w, al = add(base, scale(q[i], u)), w0, a0
                slide_v = scale(qd[i], u)
                slide_a = add(scale(qdd[i], u), scale(2.0 * qd[i], spin(w0, u)))
            r = sub(pos, p0)
            self.angle.append(th)
            self.pos.append(pos)
            self.omega.append(w)
            self.alpha.append(al)
            self.vel.append(add(v0, spin(w0, r), slide_v))
            self.acc.append(add(acc0, spin(a0, r), scale(-w0 * w0, r), slide_a))

    def body_point(self, joint: int, local) -> tuple:
        """Position, velocity and acceleration of a point fixed in the body of `joint`."""
        d = rotate(self.angle[joint], local)
        w = self.omega[joint]
        return (add(self.pos[joint], d), add(self.vel[joint], spin(w, d)),
                add(self.acc[joint], spin(self.alpha[joint], d), scale(-w * w, d)))

    def frame(self, name: str) -> tuple:
        """Position, velocity and acceleration of a frame origin (joint names are frames too)."""
        f = self.tree.frames[name]
        return self.body_point(f.joint, f.origin)

    def frame_angle(self, name: str):
        f = self.tree.frames[name]
        return self.angle[f.joint] + f.angle

    def _masses(self, point_masses: Mapping[str, object] | None):
        """(joint, mass, position, velocity, acceleration, inertia) of every body and point mass."""
        out = []
        for i, j in enumerate(self.tree.joints):
            if j.mass > 0.0:
                out.append((i, j.mass, *self.body_point(i, j.com), j.inertia))
        for name, m in (point_masses or {}).items():
            out.append((self.tree.frames[name].joint, m, *self.frame(name), 0.0))
        return out

    def total_mass(self, point_masses: Mapping[str, object] | None = None):
        return self.tree.mass + sum((point_masses or {}).values())

    def com(self, point_masses: Mapping[str, object] | None = None) -> tuple:
        """Total CoM position, velocity and acceleration (robot and point masses)."""
        items = self._masses(point_masses)
        total = self.total_mass(point_masses)
        return tuple(scale(1.0 / total, add(*[scale(it[1], it[k]) for it in items])) for k in (2, 3, 4))

    def centroidal_momentum(self, point_masses: Mapping[str, object] | None = None) -> tuple:
        """Linear momentum (L_X, L_Y) and angular momentum H_Z about the total CoM (paper eq. 2-3)."""
        items = self._masses(point_masses)
        c = self.com(point_masses)[0]
        linear = add(*[scale(m, v) for _, m, _, v, _, _ in items])
        angular = sum(cross(sub(p, c), scale(m, v)) + inertia * self.omega[i] for i, m, p, v, _, inertia in items)
        return linear, angular

    def rnea(self, point_masses: Mapping[str, object] | None = None,
             external: Sequence[tuple[str, tuple, object]] = ()) -> list:
        """Generalised forces of the motion (backward Newton-Euler recursion).

        `external` lists wrenches applied by the environment: (frame, force (X, Y), moment about Z
        at the frame origin). Without them the floating-base rows are the wrench the environment
        must supply for this motion.
        """
        n = self.tree.nq
        force, moment = [(0.0, 0.0)] * n, [0.0] * n  # per body, moment about its joint origin
        g = self.tree.gravity
        for i, m, p, _, a, inertia in self._masses(point_masses):
            f = scale(m, sub(a, g))
            force[i] = add(force[i], f)
            moment[i] = moment[i] + cross(sub(p, self.pos[i]), f) + inertia * self.alpha[i]
        tau = self._backward(force, moment)
        if external:
            tau = [t - e for t, e in zip(tau, self.wrench_torques(external))]
        return tau

    def wrench_torques(self, external: Sequence[tuple[str, tuple, object]]) -> list:
        """Generalised forces J^T w of wrenches (frame, force (X, Y), moment at the frame origin)."""
        n = self.tree.nq
        force, moment = [(0.0, 0.0)] * n, [0.0] * n
        for name, f_ext, m_ext in external:
            i = self.tree.frames[name].joint
            force[i] = add(force[i], f_ext)
            moment[i] = moment[i] + m_ext + cross(sub(self.frame(name)[0], self.pos[i]), f_ext)
        return self._backward(force, moment)

    def _backward(self, force: list, moment: list) -> list:
        """Accumulate body loads towards the root and project them on the joint axes."""
        force, moment = list(force), list(moment)
        tau = [0.0] * self.tree.nq
        for i in reversed(range(self.tree.nq)):
            j = self.tree.joints[i]
            if j.revolute:
                tau[i] = j.axis * moment[i]
            else:
                u = rotate(self.angle[i], j.axis)
                tau[i] = u[0] * force[i][0] + u[1] * force[i][1]
            if j.parent >= 0:
                k = j.parent
                force[k] = add(force[k], force[i])
                moment[k] = moment[k] + moment[i] + cross(sub(self.pos[i], self.pos[k]), force[i])
        return tau

def dynamics_function(tree: PlanarTree, point_mass_frames: Sequence[str] = ()) -> ca.Function:
    """CasADi function (q, qd, qdd, m) -> (tau, com, com_vel, com_acc, L, H), where the scalar
    m is spread equally over `point_mass_frames` (the object at the hands)."""
    n = tree.nq
    q, qd, qdd = (ca.SX.sym(s, n) for s in ("q", "qd", "qdd"))
    m = ca.SX.sym("m")
    masses = {f: m / len(point_mass_frames) for f in point_mass_frames}
    mo = tree.motion(ca.vertsplit(q), ca.vertsplit(qd), ca.vertsplit(qdd))
    c, cd, cdd = mo.com(masses)
    linear, angular = mo.centroidal_momentum(masses)
    return ca.Function(
        "planar_dynamics", [q, qd, qdd, m],
        [ca.vertcat(*mo.rnea(masses)), ca.vertcat(*c), ca.vertcat(*cd), ca.vertcat(*cdd),
         ca.vertcat(*linear), angular],
        ["q", "qd", "qdd", "m"], ["tau", "com", "com_vel", "com_acc", "L", "H"],
    )
