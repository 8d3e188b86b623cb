"""What a reduced-order BSB result depends on besides its condition, as pure data: the mechanism, the
discretisation and the solver options. No CasADi here, so the storage key is known without building
the NLP (which takes about 0.3 s); `problems.reduced_bsb` builds its NLP from these.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

from ..models.reduced import ReducedMechanism

SQP_OPTIONS = {
    "qpsol": "qpoases",
    "qpsol_options": {"printLevel": "none", "sparse": False, "enableRegularisation": True, "error_on_fail": False},
    "print_header": False,
    "print_iteration": False,
    "print_time": False,
    "print_status": False,
    "tol_pr": 1e-9,
    "tol_du": 1e-9,
    "max_iter": 15,  # from a neighbour it needs 3 to 6; a long run means IPOPT will do better
}
# CasADi's qpOASES interface hot-starts every QP from the one its solver instance solved last, across
# NLP solves too, and never re-initialises: a solver kept for the life of a process carried the working
# set (and, after a failed QP, a broken state) from one NLP into the next, and the SQP converged less
# often with every sweep (issue 18). So an SQP solver lives for one chain of neighbouring solves (a
# sweep, `SQP_CHAIN`) or one solve, built from derivative functions made once; without the `nlp_grad`
# function (only needed for parameter multipliers, which nothing reads) the build costs about 0.2 ms.
FRESH_SQP = {"no_nlp_grad": True, "calc_lam_p": False}
SQP_CHAIN = "one solver per sweep, replaced after an SQP attempt that did not converge"
"""How long an SQP solver lives (`reduced_bsb.SqpChain`): a new solver's first QP starts cold, about
1.8 ms more than one hot-started from the neighbour's last QP, and a sweep's hundred solves paid it
every time (a fifth of the widest curve, (1.5, 1): 0.93-0.98 s with a solver per solve, 0.72-0.76 s
with one per sweep, the same summaries over six conditions, measured). A failed SQP attempt can leave
the QP solver broken, so the chain then starts a new one. Part of the key: the hot start changes SQP
paths. A sweep's path still depends only on its own inputs: each sweep starts its own chain."""
# IPOPT runs where SQP did not converge, often near the largest feasible mass: expecting infeasibility
# there makes it detect it in about a third of the iterations, with the same verdicts (measured).
IPOPT_OPTIONS = {"print_level": 0, "sb": "yes", "tol": 1e-8, "mu_strategy": "adaptive",
                 "expect_infeasible_problem": "yes"}
MAX_ITER = 200  # IPOPT's iteration limit
MAX_CPU_S = 10.0
"""CPU seconds one IPOPT solve may take (`max_cpu_time`); a quiet core needs 0.03 s, and 0.08 s to detect an
infeasible mass (measured). Not in the key: it stops only a solve that would not end. CPU time, not wall time: a
wall-time cap failed an infeasible point (2.8125 kg) as `Maximum_WallTime_Exceeded` on a stalled CI
machine where a quiet one detects the infeasibility, so a result depended on the machine's load."""
# A sweep's refined point more than this (relative) below the chord of its grid neighbours is taken for
# a worse local optimum and solved again by IPOPT from the same neighbour (`sweeps`); part of the key,
# since it changes the stored curves.
CHORD_TOL = 1e-3
MAX_FEASIBLE_SQP = False
"""Whether the bisection for the largest feasible mass tries the warm SQP first (`sweeps`): it does not,
IPOPT from the neighbour and then cold decide there. Part of the key: where the edge is thin the two
paths can stop on different sides of it (over Table I, 0.3 tau_ref moved from 0.6375 to 0.64375 kg)."""


@dataclass(frozen=True)
class Discretisation:
    """Trajectory parameterisation of one BSB NLP."""

    n_ctrl: int = 10
    samples_per_interval: int = 4
    duration: float = 0.8  # T, the paper's terminal time for the reduced mechanism
    final_com_range: float = 0.25  # |CoM X(T)| <= this x BoS_ref


def settings(mech: ReducedMechanism = ReducedMechanism(), disc: Discretisation = Discretisation(),
             max_iter: int = MAX_ITER) -> dict:
    """Everything that changes a solution besides the condition; hashed into the storage key."""
    return {
        "model": "reduced",
        "mechanism": mech.as_dict(),
        "discretisation": asdict(disc),
        "solver": {"sqp": SQP_OPTIONS, "ipopt": IPOPT_OPTIONS, "max_iter": max_iter, "sqp_options": FRESH_SQP,
                   "sqp_chain": SQP_CHAIN},
        "formulation": 1,
        "sweep": {"second_opinion_below_chord": CHORD_TOL, "max_feasible_sqp": MAX_FEASIBLE_SQP},
    }
