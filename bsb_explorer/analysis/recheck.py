"""Re-checking BSB solutions outside the NLP, on a finer time grid than its constraint samples.

Reduced model: the solved B-spline evaluated independently (SciPy) and the dynamics with Pinocchio's
rnea and centre-of-mass algorithms. OP3: the exported trajectory (docs/CONTRACTS.md: joints, torques,
each foot's wrench) read against the servo, joint-range and contact limits. Both report the worst
violation of every constraint, normalised by its bound (0 or less means satisfied).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
from scipy.interpolate import BSpline

from ..conditions import Op3Condition
from ..models import op3, op3_pose
from ..models.reduced import GRAVITY, pinocchio_model
from ..problems.reduced_bsb import RawSolution, ReducedBSB


def recheck_reduced(problem: ReducedBSB, sol: RawSolution, refine: int = 10) -> dict[str, float]:
    """Worst normalised violation of each constraint on a grid `refine` times finer than the NLP's."""
    p = sol.params
    mech, disc = problem.mech, problem.disc
    model = pinocchio_model(mech, p["m_object"])
    data = model.createData()
    n_fine = refine * (problem.sample_times.size - 1) + 1
    times = np.linspace(0.0, disc.duration, n_fine)
    spline = BSpline(problem.spline.knots, problem.control_points(sol), problem.spline.degree)
    q, qd, qdd = spline(times), spline.derivative(1)(times), spline.derivative(2)(times)
    total = mech.total_mass(p["m_object"])
    worst = {k: -np.inf for k in ("torque", "cop", "normal", "friction", "speed")}
    com_end = None
    for k in range(times.size):
        tau = pin.rnea(model, data, q[k], qd[k], qdd[k])
        pin.centerOfMass(model, data, q[k], qd[k], qdd[k])
        com, vcom, acom = data.com[0][:2].copy(), data.vcom[0][:2].copy(), data.acom[0][:2].copy()
        ft, fn = total * acom[0], total * (acom[1] + GRAVITY)
        worst["torque"] = max(worst["torque"], np.max(np.abs(tau)) / p["torque_ub"] - 1.0)
        worst["cop"] = max(worst["cop"], (abs(tau[0]) - 0.5 * p["bos"] * fn) / (0.5 * p["bos"] * total * GRAVITY))
        worst["normal"] = max(worst["normal"], -fn / (total * GRAVITY))
        worst["friction"] = max(worst["friction"], (abs(ft) - mech.mu * fn) / (total * GRAVITY))
        worst["speed"] = max(worst["speed"], np.max(np.abs(qd[k])) / mech.qdot_max - 1.0)
        if k == 0:
            worst["initial_rest_y"] = max(abs(vcom[1]), abs(acom[1]))
            worst["start_pose"] = float(np.max(np.abs(q[0] - problem.control_points(sol)[0])))
        com_end = (com, vcom, acom)
    com, vcom, acom = com_end
    reach = disc.final_com_range * mech.bos_ref
    worst["final_com_x"] = (abs(com[0]) - reach) / reach
    worst["final_rest"] = float(max(np.max(np.abs(vcom)), np.max(np.abs(acom))))
    return {k: float(v) for k, v in worst.items()}


def recheck_op3(condition: Op3Condition, traj: dict) -> dict[str, float]:
    """The worst normalised violation of every OP3 limit (negative: inside) along an exported
    trajectory `traj`: torque, joint speed and the torque-speed hexagon (to their limits), joint
    ranges (rad) and the arm orientation of eq. 16 (rad), and per foot frame its normal force,
    friction and CoP (as a moment, the whole weight at the toe) relative to the weight."""
    tau, qd = np.array(traj["tau"]) / op3.TORQUE_LIMIT, np.array(traj["qdot"])[:, 3:] / op3.SPEED_LIMIT
    q = np.array(traj["q"])
    weight = (op3_pose.stance_model(condition.description)[0].mass + condition.mass) * op3.GRAVITY
    out = {"torque": np.abs(tau).max() - 1, "speed": np.abs(qd).max() - 1, "hexagon": np.abs(tau + qd).max() - 1}
    limits = [(q[:, op3.JOINT_NAMES.index(n)] - lo, hi - q[:, op3.JOINT_NAMES.index(n)])
              for n, (lo, hi) in op3.joint_limits(condition.limits).items()]
    out["joint_range"] = -min(float(np.min(s)) for pair in limits for s in pair)
    arm = q[:, op3.JOINT_NAMES.index("base_pitch")] + q[:, op3.JOINT_NAMES.index("r_sho_pitch")] - math.pi / 2
    out["arm_orientation"] = max(np.max(-math.pi / 4 - arm), np.max(arm - math.pi / 2))
    for c in traj["contacts"]:
        force, moment = np.array(c["force"]), np.array(c["moment"])
        out[f"{c['frame']} normal"] = -force[:, 1].min() / weight
        out[f"{c['frame']} friction"] = (np.abs(force[:, 0]) - op3.MU * force[:, 1]).max() / weight
        cop = np.maximum(moment - op3.SOLE_TOE * force[:, 1], op3.SOLE_HEEL * force[:, 1] - moment)
        out[f"{c['frame']} cop"] = cop.max() / (weight * op3.SOLE_TOE)
    return {k: float(v) for k, v in out.items()}
