"""A solve depends only on its own inputs, never on what the process solved before (issue 18).

The server's queue workers live for hours, so a curve solved after many others must take the same
solver path as in a fresh interpreter: the same solver (SQP or its IPOPT fallback), iterations and
status at every point. Before the fix, CasADi's qpOASES instance hot-started each NLP's QPs from the
previous NLP's working set, and a third sweep of one condition fell back to IPOPT at 56 of 77 points.
"""

import json
import subprocess
import sys

import numpy as np
import pytest

from bsb_explorer.conditions import Op3Condition
from bsb_explorer.problems import lifting
from bsb_explorer.problems.op3_bsb import solve_op3
from bsb_explorer.problems.reduced_bsb import SqpChain
from bsb_explorer.sweeps import sweep_reduced

STEP = 0.1  # kg: a coarser grid than the shipped 0.05 keeps the test short and shows the same effect
OTHERS = [(2.0, 2.0), (0.3, 1.0), (1.0, 0.5)]


def _path(sweep: dict) -> list[tuple]:
    """What the solver did at each point of a sweep: mass, solver, iterations, status."""
    return [(p["mass"], p["solver"], p["iterations"], p["status"]) for p in sweep["points"]]


def _in_fresh_interpreter(code: str) -> list:
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=300)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_a_sweep_repeated_and_after_other_conditions_takes_the_fresh_path():
    fresh = _in_fresh_interpreter(
        "import json\nfrom bsb_explorer.sweeps import sweep_reduced\n"
        f"s = sweep_reduced(1.0, 1.0, mass_step={STEP})\n"
        "print(json.dumps([(p['mass'], p['solver'], p['iterations'], p['status']) for p in s['points']]))"
    )
    fresh = [tuple(p) for p in fresh]
    first = sweep_reduced(1.0, 1.0, mass_step=STEP)
    again = sweep_reduced(1.0, 1.0, mass_step=STEP)
    for torque_scale, bos_scale in OTHERS:
        sweep_reduced(torque_scale, bos_scale, mass_step=STEP)
    after_others = sweep_reduced(1.0, 1.0, mass_step=STEP)
    assert _path(first) == fresh
    assert _path(again) == fresh
    assert _path(after_others) == fresh
    assert [p["velocity"] for p in after_others["points"]] == [p["velocity"] for p in first["points"]]


def test_one_reduced_point_is_bitwise_the_same_between_other_solves(reduced):
    mech = reduced.mech
    before = reduced.solve(mech.tau_ref, mech.bos_ref, 0.6)
    warm = reduced.solve(mech.tau_ref, mech.bos_ref, 0.55)
    from_neighbour = reduced.solve(mech.tau_ref, mech.bos_ref, 0.6, warm=warm)
    for mass in (0.0, 1.5, 2.4, 3.0):  # 3.0 kg is infeasible at (1, 1): a failed QP along the way
        reduced.solve(2 * mech.tau_ref, 0.5 * mech.bos_ref, mass, "backward")
    after = reduced.solve(mech.tau_ref, mech.bos_ref, 0.6)
    again_from_neighbour = reduced.solve(mech.tau_ref, mech.bos_ref, 0.6, warm=warm)
    for a, b in ((before, after), (from_neighbour, again_from_neighbour)):
        assert (a.solver, a.iterations, a.status, a.attempts) == (b.solver, b.iterations, b.status, b.attempts)
        assert np.array_equal(a.x, b.x)


def test_a_sweeps_sqp_chain_is_renewed_after_a_failed_attempt(reduced):
    """A sweep keeps one SQP solver along its chain (its QPs hot-start from the neighbour's), but an SQP
    attempt that fails may leave it broken: the next solve then starts from a new solver, exactly as a
    solve of its own would."""
    mech = reduced.mech
    chain = SqpChain(reduced)
    warm = reduced.solve(mech.tau_ref, mech.bos_ref, 0.55, chain=chain)
    kept = chain.solver()
    reduced.solve(mech.tau_ref, mech.bos_ref, 0.6, warm=warm, chain=chain)
    assert chain.solver() is kept
    infeasible = reduced.solve(mech.tau_ref, mech.bos_ref, 3.0, warm=warm, chain=chain)  # infeasible at (1, 1)
    assert not infeasible.success and infeasible.attempts[0] != "Solve_Succeeded"
    after = reduced.solve(mech.tau_ref, mech.bos_ref, 0.6, warm=warm, chain=chain)
    assert chain.solver() is not kept
    alone = reduced.solve(mech.tau_ref, mech.bos_ref, 0.6, warm=warm)
    assert (after.solver, after.iterations, after.attempts) == (alone.solver, alone.iterations, alone.attempts)
    assert np.array_equal(after.x, alone.x)


def test_op3_points_cold_and_warm_do_not_depend_on_earlier_solves():
    a, b = Op3Condition(mass=0.6, hip_height=0.19), Op3Condition(mass=0.65, hip_height=0.19)

    def chain() -> list[tuple]:
        first = solve_op3(a, keep_multipliers=True)
        second = solve_op3(b, warm=first)
        return [(r["status"], r["iterations"], r["velocity"]) for r in (first, second)]

    before = chain()
    other = solve_op3(Op3Condition(mass=1.2, hip_height=0.12, direction="backward"), keep_multipliers=True)
    solve_op3(a, warm=other)
    assert chain() == before


@pytest.mark.slow
def test_a_lifting_task_after_the_others_takes_the_same_path():
    one = {"guesses": ("blend",), "spacings": (lifting.KNOT_SPACINGS[0],)}

    def hold() -> list:
        result = lifting.solve_task("hold", 0.6, "bsb", **one)
        return [(p["status"], p["iterations"]) for p in result["phases"]] + [result["cost"]]

    first = hold()
    lifting.solve_task("release", 0.6, "bsb", **one)
    lifting.solve_task("hold", 0.6, "cop-margin", **one)
    assert hold() == first
