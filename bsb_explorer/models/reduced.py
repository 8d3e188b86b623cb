"""The paper's 2-DoF reduced-order mechanism on a massless support link (Sec. 4.2, 7.1).

Frame: X forward, Y up, ground at Y = 0, origin at the centre of the support link where joint 1 sits.
Coordinates: q1 is the absolute angle of link 1 from the vertical, q2 the angle of link 2 relative to
link 1, both counter-clockwise about Z. Point mass m1 sits at the end of link 1; m2 and the object at
the end of link 2. Link 2 points forward (+X) when q1 + q2 = -pi/2.

Pure data and numbers: the mechanism's CasADi dynamics are `dynamics.reduced`.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

GRAVITY = 9.8062  # m/s^2, the paper's value (eq. 2)


@dataclass(frozen=True)
class ReducedMechanism:
    """Physical parameters; the defaults are the paper's (masses of the OP3 torso and arm)."""

    m1: float = 1.74
    m2: float = 0.23
    l1: float = 0.2
    l2: float = 0.13
    tau_ref: float = 3.56  # N m, servo stall torque
    qdot_max: float = 4.82  # rad/s, servo no-load speed
    bos_ref: float = 0.127  # m, the OP3 foot length
    mu: float = 0.8  # static friction; not given in the paper, chosen as a typical rubber sole value

    joint_names = ("q1", "q2")

    def total_mass(self, m_object):
        return self.m1 + self.m2 + m_object

    def as_dict(self) -> dict:
        return asdict(self)


def initial_pose(mech: ReducedMechanism, m_object: float) -> np.ndarray:
    """The BSB start pose: total CoM X at the support centre, link 2 horizontal and forward (Sec. 4.2)."""
    x1 = -(mech.m2 + m_object) * mech.l2 / mech.total_mass(m_object)
    q1 = float(np.arcsin(-x1 / mech.l1))
    q2 = -np.pi / 2 - q1
    return np.array([q1, q2])


def pinocchio_model(mech: ReducedMechanism, m_object: float, support: tuple[float, float] | None = None):
    """The same point-mass chain as a Pinocchio model: the reference the CasADi dynamics are tested against.

    With `support` = (mass, pitch inertia) the support link is a free planar body (X, Y, angle joints
    before q1), the reference of the simulation, where it is not held by the NLP's fixed contact.
    """
    import pinocchio as pin

    model = pin.Model()
    model.gravity.linear = np.array([0.0, -GRAVITY, 0.0])
    up = pin.SE3(np.eye(3), np.zeros(3))
    root = 0
    if support is not None:
        root = model.addJoint(root, pin.JointModelPX(), up, "base_x")
        root = model.addJoint(root, pin.JointModelPY(), up, "base_z")
        root = model.addJoint(root, pin.JointModelRZ(), up, "base_pitch")
        model.appendBodyToJoint(root, pin.Inertia(support[0], np.zeros(3), np.diag([0.0, 0.0, support[1]])), up)
    j1 = model.addJoint(root, pin.JointModelRZ(), up, "q1")
    model.appendBodyToJoint(j1, pin.Inertia(mech.m1, np.array([0.0, mech.l1, 0.0]), np.zeros((3, 3))), up)
    elbow = pin.SE3(np.eye(3), np.array([0.0, mech.l1, 0.0]))
    j2 = model.addJoint(j1, pin.JointModelRZ(), elbow, "q2")
    end = pin.Inertia(mech.m2 + m_object, np.array([0.0, mech.l2, 0.0]), np.zeros((3, 3)))
    model.appendBodyToJoint(j2, end, up)
    return model
