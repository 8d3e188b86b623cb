"""CasADi expressions of the reduced-order mechanism (`models.reduced`): point positions, CoM, inverse
dynamics and the contact wrench of its single support (paper Sec. 4.2).

The functions take CasADi symbols or numbers alike, so the NLP and the numerical re-checks share them.
"""

from __future__ import annotations

import casadi as ca

from ..models.reduced import GRAVITY, ReducedMechanism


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
