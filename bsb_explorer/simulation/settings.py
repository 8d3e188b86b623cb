"""What a simulated run depends on besides its condition, its push and the BSB it starts from, as pure
data (no MuJoCo, no CasADi): the model building, the controller, the run, its classification and the
validation sweep's pushes. Hashed with the BSB family's settings into the key of every stored
simulation row (`store.simulations`), so that a change here retires the rows it makes stale. The
constants of the modules that load MuJoCo or CasADi, or import them, live here; the others (the
controller, the MJCF and the outcome thresholds) are read from their own modules.
"""

from __future__ import annotations

from dataclasses import asdict

from bsb_explorer.simulation import controller, mjcf, outcome

# --- the run (`run`)
SETTLE_TIME = 0.3
"""s of quiet standing before the push: ten contact time constants, the contact forces have settled."""
HOLD_TIME = 1.5
"""s simulated after the plan ends, holding its final state: long enough for a fall to reach the ground
(the reduced mechanism topples in about 0.5 s) and for a recovery to come to rest."""
FALL_TAIL = 0.2
"""s simulated after a fall is detected, to show it, before the run stops early."""
RECORD_EVERY = 4
"""Servo ticks between recorded samples (500 Hz): events of a few milliseconds are still seen."""
OUTPUT_RATE = 100.0
"""Hz of the signals in a result (the classification uses every servo tick)."""

# --- the plan tracked (`reference`), and the OP3's widest-margin plan below the BSB (`op3_margin`)
OP3_BSB = "the stored solution"
"""The OP3 BSB a push is measured against: the stored solution itself, whose decision vector the
store keeps exact (`blobs.EXACT`); a condition with none is solved. The simulation used to re-solve
it from the stored (rounded) one, and two conditions of the suite ended with no row: the re-solve
reached the CPU cap (sl = 0.5 fl, hip 0.19 m, 0 kg) or failed (basin CoM X 0.043 m forward)."""
OP3_PLAN_START = "the BSB motion scaled by k"
"""Where the OP3's feasible solve from a push below the BSB (k < 1) starts: the BSB motion with every
control point's departure from the initial pose scaled by k (`op3_bsb.scaled`), which has the push's
initial rates and gentler accelerations. It used to start from the BSB motion with only its second
control point moved to those rates: a kink that put the first iterate 8.8 out of feasibility and
IPOPT into restoration; measured at 0.6 kg, hip 0.19 m, sl = 0, k = 0.8, that solve reached the CPU
cap (286 s of CPU, 41 iterations) where the scaled start solves in 11 iterations (0.5 s)."""
OP3_PLAN_FREE_ROW = "eq. 12's CoM Y velocity, unbounded while the initial rates are given"
"""How the OP3's plan from a push solves the BSB NLP with its initial rates given: that row is then a
constant, dependent on the lifting rows (why and what it cost: `op3_bsb.row_bounds`)."""
MARGIN_IMPLIED_ROWS = ("com_vel_y0", "com_vel_T", "com_acc_T")
"""The BSB NLP's rows (`op3_bsb`'s `boundary_rows`) the widest-margin NLP (`op3_margin`) leaves out:
with the initial rates given, eq. 12's CoM Y velocity is a constant (OP3_PLAN_FREE_ROW), and the rest
rows at T imply eq. 15's CoM velocity and acceleration. Kept, they were equality rows dependent on
others, and the singular KKT matrix made MUMPS delay up to 85,000 pivots (fronts of 6,300 rows, 1e11
operations and 100 s a factorisation, its memory re-allocated twice): measured at 1.2 kg, hip 0.12 m,
sl = 0.5 fl, k = 0.9, a solve stopped after 6 iterations and 158 s with no feasible plan (IPOPT checks
its CPU cap only between iterations), where without them it converges in 47 iterations and 3.2 s to a
margin of 0.109."""
MARGIN_BISECTIONS = 7
"""Bisection steps on the limit scale of a plan from the start (resolution 1/128 of [0, 1])."""
FREE_SPLIT = (0.5, 0.5, 0.5)
"""Contact split (alpha1, alpha2, alpha5) of the static torques that hold the pose before the push:
half the weight on foot 1, no friction, its CoP at the sole centre; foot 2 takes the rest."""
MARGIN_IPOPT = {"tol": 1e-4, "acceptable_tol": 1e-2, "acceptable_iter": 3, "max_iter": 150,
                "bound_push": 1e-8, "bound_frac": 1e-8, "slack_bound_push": 1e-8, "slack_bound_frac": 1e-8,
                "mu_init": 1e-4}
"""Looser than the BSB's own tolerances, and an iteration cap: the margin need not be optimal, the plan
only feasible with a wide one, so the last iterate is kept if it is feasible (`FEASIBLE`). The cap was
60 while an iteration cost 0.2-2 s; with the assembled, compiled derivatives and one OpenBLAS thread
(about 60 ms an iteration) 150: measured at 0.6 kg, hip 0.19 m, sl = 0, k = 0.9, 0.95 and 0.97 then
converge in 80-104 iterations (margins 0.122, 0.062, 0.037), where at 60 the last two stopped at
infeasible iterates and their plans fell back to the bare feasible one. A cap on
iterations, not on time: a CPU-time limit (4 s, once) cut the same solve at different iterates on a
loaded and a quiet machine, and on the loaded one at an infeasible one. The start is a feasible plan,
so IPOPT is told not to push it off its bounds (its default push put the first iterate 73 N or
rad/s^2 out of feasibility, measured, and the solve took 27 iterations of 0.4 s to come back).
Measured at 0.6 kg, hip 0.19 m, sl = 0, on the model before issue 13: k = 0.5 and 0.9 converged in 18
and 25 iterations (margins 0.51, 0.05), k = 0.8 had a feasible margin of 0.19 after 30; k = 0.95,
where the push leaves little room, still iterated after 150 iterations (280 s) at a margin of 0.063.
On the issue-13 model k = 0.8 converges in 47 iterations (margin 0.22); after 30 its iterate was
not feasible, hence the cap of 60."""
FEASIBLE = 1e-6
"""Largest row or bound violation of a kept iterate (rows are scaled to the weight and the limits)."""

# --- the validation sweep's pushes (`validate`)
K_GRID = (0.8, 0.9, 0.95, 1.0, 1.05, 1.1, 1.2)
"""Push scales of every condition (the issue's grid)."""
BISECTIONS = 4
"""Bisection steps for the largest balancing k between two grid values (resolution <= 0.1 / 16)."""
K_CEILING = 2.0
"""Upper end of the bisection when every grid push balances."""

# --- the robots' MuJoCo-only parts (`robots`)
SUPPORT_MASS = 0.05
"""kg. The paper's support link is massless, but in MuJoCo a massless body on the planar root makes
the mass matrix singular (its pitch and joint 1 turn the same masses about the same point), and a
very light one (5 g, tried) makes quiet standing unstable on the soft contact. 50 g, 2.5 % of the
lightest mechanism, stands still; its weight would let the sole carry 2.5 % more moment than the
NLP's CoP bound, so the simulated sole is shortened by the same fraction (`sole_length`)."""
LIMB_RADIUS = 0.015
"""Radius (m) of the capsules that only detect a limb touching the ground."""


def settings() -> dict:
    """Everything besides the condition, the push and the BSB that changes a simulated run."""
    return {
        "mjcf": {"timestep": mjcf.TIMESTEP, "contact_solref": mjcf.CONTACT_SOLREF,
                 "noslip_iterations": mjcf.NOSLIP_ITERATIONS, "sole": [mjcf.SOLE_THICKNESS, mjcf.SOLE_WIDTH],
                 "point_inertia": mjcf.POINT_INERTIA, "variants": {k: asdict(v) for k, v in mjcf.VARIANTS.items()}},
        "robots": {"support_mass": SUPPORT_MASS, "limb_radius": LIMB_RADIUS},
        "controller": {"servo_rate": controller.SERVO_RATE, "kp": controller.KP},
        "run": {"settle": SETTLE_TIME, "hold": HOLD_TIME, "fall_tail": FALL_TAIL, "record_every": RECORD_EVERY,
                "output_rate": OUTPUT_RATE},
        "outcome": {"tip_height": outcome.TIP_HEIGHT, "slip_distance": outcome.SLIP_DISTANCE,
                    "fall_height": outcome.FALL_HEIGHT, "rest": [outcome.REST_COM_SPEED, outcome.REST_JOINT_SPEED,
                                                                 outcome.REST_WINDOW]},
        "reference": {"op3_bsb": OP3_BSB, "op3_plan_start": OP3_PLAN_START, "margin_bisections": MARGIN_BISECTIONS,
                      "free_split": FREE_SPLIT,
                      "op3_plan_free_row": OP3_PLAN_FREE_ROW,
                      "op3_margin": {"ipopt": MARGIN_IPOPT, "feasible": FEASIBLE, "implied_rows": MARGIN_IMPLIED_ROWS}},
        "validate": {"k_grid": K_GRID, "bisections": BISECTIONS, "k_ceiling": K_CEILING},
    }
