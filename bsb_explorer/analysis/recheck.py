"""Re-checking a reduced-order BSB solution outside the NLP, on a finer time grid, with Pinocchio.

The NLP samples its path constraints; this evaluates the solved B-spline independently (SciPy) and the
dynamics with Pinocchio's rnea and centre-of-mass algorithms, and reports the worst violation of every
constraint, normalised by its bound (0 or less means satisfied).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from scipy.interpolate import BSpline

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
