"""The OP3's formulation in double support, shared by the BSB point problem (`problems.op3_bsb`) and
the lifting tasks (`problems.lifting`): everything at one instant (inverse dynamics with the object at
the hands and the alpha contact split, paper eq. 1-5), the sampled path constraints (eq. 6-8, 14),
which of them bind, and the trajectory a result carries. The friction coefficient is the model's
(`models.op3.MU`).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from bsb_explorer.models import op3, op3_collision, op3_pose
from bsb_explorer.problems.op3_settings import STRAIGHT_KNEE

ALPHAS = ("alpha1", "alpha2", "alpha5")
"""The contact distribution's variables (eq. 4-5): foot 1's share of the normal force, its friction
as a fraction of the cone, and its CoP along the sole."""
COLLISION_SCALE = 0.05
"""Length (m) the collision clearances are divided by in the NLP's rows, so they are of order one."""
ACTIVE_TOL = 1e-4
"""Slack below which a limit counts as binding, relative to the bound (forces: to the weight)."""


def moment_about(point, frame_pos, force, moment):
    """The moment about `point` of a planar wrench (force, moment) applied at `frame_pos`."""
    return moment + (frame_pos[0] - point[0]) * force[1] - (frame_pos[1] - point[1]) * force[0]


def contact_wrench_split(total, base_moment, base_pos, r1, r2, alpha):
    """The two soles' wrenches from the total contact force the motion needs (eq. 2-5 in the plane).

    Foot p = 1 (at r1) takes the share alpha1 of the normal force, the friction (2 alpha2 - 1) mu Fn
    and its CoP at heel + alpha5 fl; foot p = 2 (at r2) takes the rest of the force, and the moment
    that makes both feet's moments about the base equal `base_moment`, what the motion needs (the
    base pitch row of eq. 1). Returns (f1, m1, f2, m2), forces as (Ft, Fn), moments about each sole.
    """
    a1, a2, a5 = alpha
    fn1 = a1 * total[1]
    f1 = ((2 * a2 - 1) * op3.MU * fn1, fn1)
    m1 = (op3.SOLE_HEEL + a5 * (op3.SOLE_TOE - op3.SOLE_HEEL)) * fn1
    f2 = (total[0] - f1[0], total[1] - f1[1])
    m2 = base_moment - moment_about(base_pos, r1, f1, m1) - moment_about(base_pos, r2, f2, 0.0)
    return f1, m1, f2, m2


def instant(step_length: float, description: str) -> ca.Function:
    """(z, zd, zdd, alpha, m) -> everything at one instant: coordinates, torques, wrenches, CoM."""
    tree, stance, _ = op3_pose.stance_model(description)
    z, zd, zdd = (ca.SX.sym(s, stance.nz) for s in ("z", "zd", "zdd"))
    alpha = ca.SX.sym("alpha", len(ALPHAS))
    m = ca.SX.sym("m")
    soles = op3_pose.sole_positions(step_length)
    q, qd, qdd, cos_knee = stance(z, zd, zdd, soles)
    motion = tree.motion(ca.vertsplit(q), ca.vertsplit(qd), ca.vertsplit(qdd))
    objects = {f: m / len(op3.HAND_FRAMES) for f in op3.HAND_FRAMES}
    tau_free = motion.rnea(objects)
    bx, bz, bp = (tree.index(n) for n in op3.BASE_JOINTS)
    if not (tree.joints[bp].revolute and tree.joints[bp].axis == 1.0):
        raise ValueError("the floating base must end in a counterclockwise pitch joint")
    total = (tau_free[bx], tau_free[bz])  # contact force the motion needs (eq. 2)
    base_pos = motion.pos[bp]
    sole_frames = [op3.SOLE_FRAMES[s] for s in op3_pose.STANCE_ORDER]
    r1, r2 = (motion.frame(f)[0] for f in sole_frames)
    f1, m1, f2, m2 = contact_wrench_split(total, tau_free[bp], base_pos, r1, r2, ca.vertsplit(alpha))
    wrenches = [(sole_frames[0], f1, m1), (sole_frames[1], f2, m2)]
    tau = motion.rnea(objects, external=wrenches)
    c, cd, cdd = motion.com(objects)
    linear, angular = motion.centroidal_momentum(objects)
    hdot = moment_about(c, r1, f1, m1) + moment_about(c, r2, f2, m2)  # rate of H about the CoM
    actuated = [tree.index(n) for n in op3.ACTUATED_JOINTS]
    clearance = [motion.frame(f)[0][1] for f in op3.CLEARANCE_FRAMES]
    collision = collision_clearances(tree, motion)
    outputs = {
        "q": q, "qd": qd, "qdd": qdd, "cos_knee": cos_knee,
        "tau": ca.vertcat(*[tau[i] for i in actuated]),
        "base_residual": ca.vertcat(*[tau[i] for i in (bx, bz, bp)]),
        "force1": ca.vertcat(*f1), "force2": ca.vertcat(*f2), "moment1": m1, "moment2": m2,
        "com": ca.vertcat(*c), "com_vel": ca.vertcat(*cd), "com_acc": ca.vertcat(*cdd),
        "L": ca.vertcat(*linear), "H": angular, "Hdot": hdot, "clearance": ca.vertcat(*clearance),
        "collision": ca.vertcat(*collision),
    }
    return ca.Function("op3_instant", [z, zd, zdd, alpha, m], list(outputs.values()),
                       ["z", "zd", "zdd", "alpha", "m"], list(outputs.keys()))


def collision_clearances(tree, motion) -> list:
    """The collision clearances (`models.op3_collision.clearances`, m, in its NAMES order) of a
    `dynamics.tree.Motion` of the OP3, as CasADi expressions: the instant function's `collision`."""
    def place(joint: str, local):
        return motion.body_point(tree.index(joint), local)[0]

    return op3_collision.clearances(place, ca.fmin, ca.fmax, ca.sqrt)


def path_rows(out: dict, weight: float, limits: str = "default", collision: bool = True):
    """Sampled path constraints g with bounds: (rows, lower, upper) as lists. `limits` names the leg
    joints' ranges (`models.op3.LIMITS`); the collision clearances (`out["collision"]`) stay >= 0,
    unless `collision` is False (a sample where only the other limits are imposed)."""
    rows, lo, hi = [], [], []

    def add(expr, lower, upper):
        n = expr.shape[0]
        rows.append(expr)
        lo.extend(np.broadcast_to(lower, n))
        hi.extend(np.broadcast_to(upper, n))

    names = list(op3.JOINT_NAMES)
    unique = [n for n in op3.ACTUATED_JOINTS if n != op3.ARMS[1]]  # identical arms: one suffices
    tau_rows = [op3.ACTUATED_JOINTS.index(n) for n in unique]
    tau = out["tau"][tau_rows] / op3.TORQUE_LIMIT
    speed = ca.vertcat(*[out["qd"][names.index(n)] for n in unique]) / op3.SPEED_LIMIT
    add(tau, -1.0, 1.0)
    add(speed, -1.0, 1.0)
    add(tau + speed, -1.0, 1.0)  # the hexagon: motoring quadrants cut by stall-to-no-load lines
    legs = [n for side in op3_pose.STANCE_ORDER for n in op3.LEGS[side]]
    ranges = op3.joint_limits(limits)
    add(ca.vertcat(*[out["q"][names.index(n)] for n in legs]), [ranges[n][0] for n in legs],
        [ranges[n][1] for n in legs])
    add(out["cos_knee"], -1.0, math.cos(STRAIGHT_KNEE))
    ft2, fn2 = out["force2"][0] / weight, out["force2"][1] / weight
    m2 = out["moment2"] / weight
    add(ca.vertcat(fn2, ft2 + op3.MU * fn2, op3.MU * fn2 - ft2, m2 - op3.SOLE_HEEL * fn2, op3.SOLE_TOE * fn2 - m2),
        0.0, ca.inf)
    add(out["clearance"], 0.0, ca.inf)
    if collision:
        add(out["collision"] / COLLISION_SCALE, 0.0, ca.inf)
    return rows, lo, hi


def bound_excess(values: dict, weight: float, limits: str = "default") -> dict[str, float]:
    """How far each path constraint exceeds its bound over the instant function's outputs `values`
    (rows are times), relative to the bound (0 or less: it holds): torques and speeds to their
    limits, the hexagon to 1, joint ranges to their width, normal force, friction and CoP (as a
    moment, the whole weight at the toe) to the weight, and the collision clearances to
    COLLISION_SCALE. Both feet are checked, foot 1's through its alphas."""
    names = list(op3.JOINT_NAMES)
    tau = values["tau"] / op3.TORQUE_LIMIT
    speed = values["qd"][:, [names.index(n) for n in op3.ACTUATED_JOINTS]] / op3.SPEED_LIMIT
    out = {"torque": np.abs(tau).max() - 1.0, "speed": np.abs(speed).max() - 1.0,
           "hexagon": np.abs(tau + speed).max() - 1.0}
    ranges = op3.joint_limits(limits)
    out["joint_range"] = max(float(np.max(np.maximum(lo - values["q"][:, names.index(n)],
                                                     values["q"][:, names.index(n)] - hi))) / (hi - lo)
                             for n, (lo, hi) in ranges.items())
    out["normal"] = out["friction"] = out["cop"] = -np.inf
    for p in (1, 2):
        (ft, fn), moment = values[f"force{p}"].T, values[f"moment{p}"][:, 0]
        out["normal"] = max(out["normal"], float(np.max(-fn)) / weight)
        out["friction"] = max(out["friction"], float(np.max(np.abs(ft) - op3.MU * fn)) / weight)
        cop = np.maximum(moment - op3.SOLE_TOE * fn, op3.SOLE_HEEL * fn - moment)
        out["cop"] = max(out["cop"], float(np.max(cop)) / (weight * op3.SOLE_TOE))
    out["collision"] = -float(np.min(values["collision"])) / COLLISION_SCALE
    out["ground"] = -float(np.min(values["clearance"])) / COLLISION_SCALE
    return {k: float(v) for k, v in out.items()}


def active_flags(values: dict, weight: float) -> dict[str, bool]:
    """Which limits bind, at t = 0 and anywhere on the samples (slack below ACTIVE_TOL)."""
    def near(v, bound):
        return np.abs(np.abs(v) - bound) < ACTIVE_TOL * max(bound, 1.0)

    tau = values["tau"] / op3.TORQUE_LIMIT
    names = list(op3.JOINT_NAMES)
    speed = values["qd"][:, [names.index(n) for n in op3.ACTUATED_JOINTS]] / op3.SPEED_LIMIT
    torque = near(tau, 1.0) | near(tau + speed, 1.0)
    fn = np.stack([values["force1"][:, 1], values["force2"][:, 1]], axis=1)
    ft = np.stack([values["force1"][:, 0], values["force2"][:, 0]], axis=1)
    moment = np.stack([values["moment1"][:, 0], values["moment2"][:, 0]], axis=1)
    tol = ACTIVE_TOL * weight
    cop = ((np.abs(moment - op3.SOLE_TOE * fn) < tol * op3.SOLE_TOE)
           | (np.abs(moment - op3.SOLE_HEEL * fn) < tol * op3.SOLE_TOE))
    friction = np.abs(np.abs(ft) - op3.MU * fn) < tol
    return {"torque_t0": bool(torque[0].any()), "torque_any": bool(torque.any()),
            "cop": bool(cop[0].any()), "cop_any": bool(cop.any()),
            "velocity_limit": bool(near(speed, 1.0).any()), "friction": bool(friction.any())}


def trajectory(values: dict, times) -> dict:
    """The result's trajectory (docs/CONTRACTS.md) from the instant function's outputs at `times`
    (rows are times): joints, torques, CoM and each foot's force, moment and CoP."""
    names = list(op3.JOINT_NAMES)
    contacts = []
    for p, side in enumerate(op3_pose.STANCE_ORDER, start=1):
        force, moment = values[f"force{p}"], values[f"moment{p}"][:, 0]
        cop = np.where(np.abs(force[:, 1]) > 1e-12, moment / np.where(force[:, 1] == 0, 1, force[:, 1]), 0.0)
        contacts.append({"frame": op3.FOOT_LINKS[side], "force": force.tolist(), "moment": moment.tolist(),
                         "cop": cop.tolist()})
    return {"joint_names": names, "t": list(map(float, times)), "q": values["q"].tolist(),
            "qdot": values["qd"].tolist(), "qddot": values["qdd"].tolist(), "tau": values["tau"].tolist(),
            "tau_names": list(op3.ACTUATED_JOINTS), "com": values["com"].tolist(),
            "com_vel": values["com_vel"].tolist(), "contacts": contacts}
