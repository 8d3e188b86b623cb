"""The paper's 2-DoF reduced-order mechanism on a massless support link (Sec. 4.2, 7.1).

Frame: X forward, Y up, ground at Y = 0, origin at the centre of the support link where joint 1 sits.
Coordinates: q1 is the absolute angle of link 1 from the vertical, q2 the angle of link 2 relative to
link 1, both counter-clockwise about Z. Point mass m1 sits at the end of link 1; m2 and the object at
the end of link 2. Link 2 points forward (+X) when q1 + q2 = -pi/2.

The functions take CasADi symbols or numbers alike, so the NLP and the numerical re-checks share them.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import casadi as ca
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


def point_positions(mech: ReducedMechanism, q) -> tuple:
    """Positions (x, y) of the link-1 mass and of the link-2 end (m2 and the object)."""
    a1, a2 = q[0], q[0] + q[1]
    p1 = (-mech.l1 * ca.sin(a1), mech.l1 * ca.cos(a1))
    p2 = (p1[0] - mech.l2 * ca.sin(a2), p1[1] + mech.l2 * ca.cos(a2))
    return p1, p2


def centre_of_mass(mech: ReducedMechanism, q, m_object):
    """Total CoM (x, y) of the mechanism and the object."""
    (x1, y1), (x2, y2) = point_positions(mech, q)
    m_end = mech.m2 + m_object
    total = mech.total_mass(m_object)
    return (mech.m1 * x1 + m_end * x2) / total, (mech.m1 * y1 + m_end * y2) / total


def symbolic_functions(mech: ReducedMechanism) -> dict[str, ca.Function]:
    """CasADi functions of (q, qd, qdd, m_object): joint torques, CoM state, contact wrench, Hdot_c.

    Inverse dynamics of point masses: tau = sum_i J_i^T m_i (a_i - g), with a_i = J_i qdd + dJ_i/dt qd.
    The support link is massless, so the ground wrench equals the joint-1 wrench: force = dL/dt - M g,
    and the moment about the origin is tau1, which puts the CoP at tau1 / Fn.
    """
    q, qd, qdd = ca.SX.sym("q", 2), ca.SX.sym("qd", 2), ca.SX.sym("qdd", 2)
    m_obj = ca.SX.sym("m_object")
    (x1, y1), (x2, y2) = point_positions(mech, q)
    points = [(ca.vertcat(x1, y1), mech.m1), (ca.vertcat(x2, y2), mech.m2 + m_obj)]
    gravity = ca.DM([0.0, -GRAVITY])
    tau = ca.SX.zeros(2)
    for pos, mass in points:
        jac = ca.jacobian(pos, q)
        vel = jac @ qd
        acc = jac @ qdd + ca.jacobian(vel, q) @ qd
        tau += jac.T @ (mass * (acc - gravity))
    total = mech.total_mass(m_obj)
    com = ca.vertcat(*centre_of_mass(mech, q, m_obj))
    j_com = ca.jacobian(com, q)
    com_vel = j_com @ qd
    com_acc = j_com @ qdd + ca.jacobian(com_vel, q) @ qd
    force = total * (com_acc - gravity)  # ground force on the mechanism: (Ft, Fn)
    # Rate of centroidal angular momentum = moment of the ground wrench about the CoM (eq. 3).
    hdot_c = tau[0] - com[0] * force[1] + com[1] * force[0]
    args = [q, qd, qdd, m_obj]
    names = ["q", "qd", "qdd", "m_object"]
    return {
        "tau": ca.Function("tau", args, [tau], names, ["tau"]),
        "com": ca.Function("com", args, [com, com_vel, com_acc], names, ["com", "com_vel", "com_acc"]),
        "contact": ca.Function("contact", args, [force, hdot_c], names, ["force", "hdot_c"]),
    }


def initial_pose(mech: ReducedMechanism, m_object: float) -> np.ndarray:
    """The BSB start pose: total CoM X at the support centre, link 2 horizontal and forward (Sec. 4.2)."""
    x1 = -(mech.m2 + m_object) * mech.l2 / mech.total_mass(m_object)
    q1 = float(np.arcsin(-x1 / mech.l1))
    q2 = -np.pi / 2 - q1
    return np.array([q1, q2])


def pinocchio_model(mech: ReducedMechanism, m_object: float):
    """The same point-mass chain as a Pinocchio model: the reference the CasADi dynamics are tested against."""
    import pinocchio as pin

    model = pin.Model()
    model.gravity.linear = np.array([0.0, -GRAVITY, 0.0])
    up = pin.SE3(np.eye(3), np.zeros(3))
    j1 = model.addJoint(0, pin.JointModelRZ(), up, "q1")
    model.appendBodyToJoint(j1, pin.Inertia(mech.m1, np.array([0.0, mech.l1, 0.0]), np.zeros((3, 3))), up)
    elbow = pin.SE3(np.eye(3), np.array([0.0, mech.l1, 0.0]))
    j2 = model.addJoint(j1, pin.JointModelRZ(), elbow, "q2")
    end = pin.Inertia(mech.m2 + m_object, np.array([0.0, mech.l2, 0.0]), np.zeros((3, 3)))
    model.appendBodyToJoint(j2, end, up)
    return model
