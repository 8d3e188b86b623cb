"""What an OP3 BSB result depends on besides its condition, as pure data: the discretisation, the
solver options and the sweeps' grids (paper Sec. 7.2). No CasADi here, so the storage key and the
precomputed grid are known without building an NLP; `problems.op3_bsb` builds its NLP from these.
"""

from __future__ import annotations

import numpy as np

from bsb_explorer.models import op3, op3_collision

DEGREE = 3
INTERVALS = 10
SAMPLES = 10
"""Constraint samples per knot interval (at k/10 of it, plus t = T). Between them the limits can be
exceeded a little: every result's `recheck` measures it on a grid ten times finer, and issue 13 allows
1 %. With 4 samples (and the contact split a B-spline) the first 112 points of the suite exceeded a
speed bound by up to 4.4 %, the hexagon by 4.2 % and the CoP bound (as a moment, the whole weight at
the toe) by 5.8 %. With 8, the whole stored suite (728 points) had 152 over 1 %: 26 at sl = 0 (up to
1.52 % of the hexagon, 1.40 % of a speed bound, 1.24 % of the CoP bound, all at t = 0.03-0.34 s,
where the push is absorbed), 126 at sl = 0.5 fl (up to 5.5 % of the hexagon and 7.1 % of the CoP
bound, nearly all in the final interval, where three motions also put a leg out of reach: NaN on the
fine grid). With 10 (and FINAL_SAMPLES), seven of the worst of those points, re-solved from their
stored solutions and cold, stay within 0.62 %; 12 gave 0.75 % at worst (other local optima) for a
third more time per iteration."""
FINAL_SAMPLES = 16
"""Constraint samples in the final knot interval: the final rest (CoM velocity and acceleration zero
at T, eq. 15) bends the motion hardest there. With 8 there and 8 elsewhere, 16 kept seven of the worst
sl = 0.5 fl points within 0.97 % and every leg in reach; 32 gave no better (1.06 %)."""
COLLISION_EVERY = 2
"""The collision clearances are imposed at every COLLISION_EVERY-th constraint sample (and at T): they
are 39 of a sample's 80 rows and a third of its Hessian, but change slowly. On nine points (the seven
above and three 0.12 m squats), every second sample gave the same velocities to 1e-5 m/s, 56 against
70 ms per IPOPT iteration, and a worst clearance between samples of 0.08 % of COLLISION_SCALE (0.04 mm)
against 0.03 %."""
STRAIGHT_KNEE = 0.02
"""Smallest knee bend (rad): the closed-form leg IK is singular at a straight knee."""
IPOPT = {"sb": "yes", "tol": 1e-6, "constr_viol_tol": 1e-7, "acceptable_tol": 1e-4, "acceptable_iter": 5,
         "acceptable_obj_change_tol": 1e-6, "mu_strategy": "adaptive", "max_iter": 500, "print_level": 0,
         "linear_solver": "mumps", "mumps_scaling": 0, "mumps_permuting_scaling": 0}
"""Solver options; the tolerances hold the velocity to about 1e-5 m/s (looser ones stop early).
An acceptable point must also have stopped improving the objective: without that test, a cold start
at hip 0.1725 m (0 kg, sl = 0) stopped at 0.466 m/s, 0.012 below its neighbours, with the velocity
still rising. MUMPS's own scalings of the KKT matrix took 4-5 ms of each iteration's 11 for no fewer
iterations."""
MAX_CPU_S = 120.0
"""CPU seconds one NLP may take (IPOPT's `max_cpu_time`); a quiet core solves a cold point in about 18.
Not in the settings hash, as the job's wall-time limit is not: it changes no solve that ends, it only
stops one that would not (warm-started IPOPT in restoration among NaN evaluations, a leg out of reach,
spent minutes per iteration in MUMPS re-allocations), which is then stored as failed with IPOPT's
status `Maximum_CpuTime_Exceeded` and its sweep goes on. CPU time rather than wall time, so a loaded
machine does not fail solves a quiet one would finish."""
WARM_IPOPT = {"warm_start_init_point": "yes", "mu_init": 1e-4, "warm_start_bound_push": 1e-6,
              "warm_start_slack_bound_push": 1e-6, "warm_start_mult_bound_push": 1e-6}
"""Added for a solve started from a neighbour's primal and dual solution (continuation along a sweep):
a median of 60-68 iterations along a Fig. 6 chain against 93.5 from the primal solution alone, the
same optimum to 1e-8 m/s where both reach it (benchmarks/op3.py)."""
DUAL_FLOOR = 1e-6
"""Multipliers smaller than this in magnitude are not stored with a result (`op3_bsb.sparse_duals`): of
about 9,850, some 400-550 are kept. A warm start puts every bound multiplier at 1e-6 or more anyway
(`warm_start_mult_bound_push`); at three Fig. 9 points off the stored grid (0.6 kg, CoM X 0.0123,
0.015, 0.018 m), started from the chain's solution at 0.011 m, 1e-6 took 16, 15 and 69 iterations
against 15, 15 and 81 with every multiplier, the same velocities to 3e-9 m/s; 1e-4 moved one by
1.8e-6 m/s. Not in the settings hash: the stored results do not depend on it, only the starts it gives."""

HIP_HEIGHTS = tuple(float(h) for h in np.linspace(0.12, 0.19, 21))
"""Hip pitch axis heights of the sweep vs CoM height (paper Sec. 7.2)."""
STEP_LENGTHS = (0.0, 0.5 * op3.FOOT_LENGTH)
BASIN_COM_X = tuple(float(x) for x in np.linspace(-0.053, 0.051, 14))
"""Initial CoM X of the basin (paper Fig. 9), at hip height 0.19 m."""
BASIN_CHAIN_START = {"forward": "heel", "backward": "toe"}
"""Which end of BASIN_COM_X each direction's continuation starts from: where a push that way has the
most room, so warm starts carry the chain towards the edge it pushes over (`sweeps_op3.basin_chains`)."""


def horizon(step_length: float) -> float:
    """Terminal time T: 0.95 s at sl = 0 and 1.0 s at sl = 0.5 fl (paper Sec. 7.2), linear between."""
    return 0.95 + 0.05 * step_length / (0.5 * op3.FOOT_LENGTH)


def settings() -> dict:
    """Everything about the discretisation and solver that changes a result (for the storage hash).

    The horizon is given as its rule, so every condition of the model shares one settings hash.
    """
    return {"model": "op3", "degree": DEGREE, "intervals": INTERVALS, "samples": SAMPLES,
            "final_samples": FINAL_SAMPLES, "collision_every": COLLISION_EVERY, "mu": op3.MU,
            "horizon": {"sl_0": horizon(0.0), "sl_half_foot": horizon(0.5 * op3.FOOT_LENGTH)},
            "straight_knee": STRAIGHT_KNEE, "ipopt": IPOPT, "warm_ipopt": WARM_IPOPT,
            "limits": op3.LIMITS, "collision": op3_collision.settings(), "contact_split": "bspline",
            "speed_hull": ["head_tilt", "arms"]}
