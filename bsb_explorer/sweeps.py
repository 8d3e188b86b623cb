"""BSB-versus-object-mass sweeps of the reduced-order mechanism, and the paper's Table I.

A sweep walks the mass grid upward by continuation until the NLP becomes infeasible (each solve falls
back to IPOPT from the neighbour and then cold where SQP does not converge), and
re-solves cold wherever a point dips below both neighbours (the NLPs have several local optima).
A downward walk as well was measured over Table I: it bettered 1 of 1038 solves, by 2e-5 m/s, for
a third of the time, so it is not run. It then refines the critical mass (golden section), the
transition mass and the largest feasible mass (bisection, IPOPT first) below the grid, all with real
solves; a refined point below the chord of the grid gets IPOPT's second opinion
(`reduced_settings.CHORD_TOL`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict

import numpy as np

from .analysis.curve import bisect, first_true_bracket, golden_max, spurious_dips
from .analysis.transition import analytic_transition_mass, static_holding_mass
from .conditions import ReducedCondition, stamp
from .family import MASS_STEP
from .problems.reduced_bsb import RawSolution, ReducedBSB, SqpChain, reduced_problem
from .problems.reduced_settings import CHORD_TOL, MAX_FEASIBLE_SQP, Discretisation

Progress = Callable[[int, int], None]
TABLE1 = [(0.2, 1.0), (0.3, 1.0), (0.5, 1.0), (1.0, 1.0), (2.0, 1.0), (1.0, 0.5), (1.0, 2.0), (2.0, 2.0)]
MASS_CEILING = 10.0  # kg; the largest object mass a condition may name
REFINE_STEPS = 5  # bisection halvings below the grid step


class _Curve:
    """Solutions of one (torque, BoS, direction) condition, keyed by mass."""

    def __init__(self, problem: ReducedBSB, torque_scale: float, bos_scale: float, direction: str):
        self.problem = problem
        self.torque_ub = torque_scale * problem.mech.tau_ref
        self.bos = bos_scale * problem.mech.bos_ref
        self.direction = direction
        self.sign = 1.0 if direction == "forward" else -1.0
        self.best: dict[float, RawSolution] = {}
        self.solve_times: list[float] = []
        self.chain = SqpChain(problem)  # this curve's own: nothing passes between sweeps

    def solve(self, mass: float, warm: RawSolution | None = None, sqp: bool = True) -> RawSolution:
        sol = self.problem.solve(self.torque_ub, self.bos, mass, self.direction, warm, sqp=sqp, chain=self.chain)
        self.solve_times.append(sol.solve_time_s)
        self._keep(mass, sol)
        return sol

    def _keep(self, mass: float, sol: RawSolution) -> None:
        old = self.best.get(mass)
        if old is None or (sol.success and (not old.success or sol.objective < old.objective)):
            self.best[mass] = sol

    def capability(self, sol: RawSolution | None) -> float | None:
        """The BSB velocity magnitude in the swept direction, None where infeasible."""
        return -sol.objective if sol is not None and sol.success else None

    def nearest_feasible(self, mass: float) -> RawSolution | None:
        feasible = [m for m, s in self.best.items() if s.success]
        return self.best[min(feasible, key=lambda m: abs(m - mass))] if feasible else None


def sweep_reduced(
    torque_scale: float,
    bos_scale: float,
    direction: str = "forward",
    mass_step: float = MASS_STEP,
    progress: Progress | None = None,
    disc: Discretisation = Discretisation(),
) -> dict:
    """BSB velocity over the object-mass grid and its summary (see docs/CONTRACTS.md)."""
    if not 0.0 < mass_step <= 1.0:
        raise ValueError("mass_step must be in (0, 1] kg")
    problem = reduced_problem(disc)
    curve = _Curve(problem, torque_scale, bos_scale, direction)
    expected = max(2, math.ceil(1.2 * static_holding_mass(problem.mech, curve.torque_ub) / mass_step))
    report = progress or (lambda done, total: None)

    grid, first_infeasible, prev = [], None, None
    for i in range(int(MASS_CEILING / mass_step) + 1):
        mass = round(i * mass_step, 10)
        sol = curve.solve(mass, prev)
        report(i + 1, max(expected, i + 2))
        if not sol.success:
            first_infeasible = mass
            break
        grid.append(mass)
        prev = sol
    upward = [curve.capability(curve.best[m]) for m in grid]
    for i in spurious_dips(upward):
        curve.solve(grid[i])  # a cold start as a second opinion
    report(len(grid) + 1, len(grid) + 1)
    summary = _summarise(curve, grid, first_infeasible, mass_step)
    points = [_point(curve, m) for m in sorted(curve.best)]
    condition = {"model": "reduced", "torque_scale": torque_scale, "bos_scale": bos_scale, "direction": direction}
    return {"condition": condition, "points": points, "summary": summary, "solve_times_s": curve.solve_times}


def sweep_over_mass(fixed: dict, progress: Progress | None = None) -> dict:
    """The reduced family's sweep: `sweep_reduced` of a fixed condition on the precomputed mass grid."""
    return sweep_reduced(fixed["torque_scale"], fixed["bos_scale"], fixed["direction"], MASS_STEP, progress)


def _point(curve: _Curve, mass: float) -> dict:
    result = curve.problem.result(curve.best[mass])
    condition = ReducedCondition(
        torque_scale=curve.torque_ub / curve.problem.mech.tau_ref,
        bos_scale=curve.bos / curve.problem.mech.bos_ref,
        mass=mass,
        direction=curve.direction,
    )
    return {"mass": mass, **stamp(result, condition, curve.problem.settings())}


def _summarise(curve: _Curve, grid: list[float], first_infeasible: float | None, step: float) -> dict:
    problem = curve.problem
    analytic = analytic_transition_mass(problem.mech, curve.torque_ub, curve.bos)
    if not grid:
        return {"transition_mass": None, "analytic_transition_mass": analytic, "critical_mass": None,
                "peak_velocity": None, "max_feasible_mass": None}

    values = [curve.capability(curve.best[m]) for m in grid]

    # Between grid points near the peak and the transition the curve lies above the chord: a refined
    # point that SQP left below it is a worse local optimum, and IPOPT from the same neighbour gives a
    # second opinion (the better of the two is kept, as for any repeated solve). Where SQP failed, the
    # solve has already asked IPOPT.
    def refined(mass: float) -> RawSolution:
        warm = curve.nearest_feasible(mass)
        sol = curve.solve(mass, warm)
        chord = float(np.interp(mass, grid, values))
        if sol.solver == "sqpmethod" and curve.capability(sol) < chord - CHORD_TOL * abs(chord):
            curve.solve(mass, warm, sqp=False)
        return curve.best[mass]

    def saturated(mass: float) -> bool:
        sol = refined(mass)
        return sol.success and _onset_limits(problem, sol)[0]

    onset = [_onset_limits(problem, curve.best[m]) for m in grid]
    bracket = first_true_bracket(grid, [torque for torque, _ in onset])
    lightest = curve.best[grid[0]]
    first = problem.active_constraints(lightest, problem.trajectory(lightest, problem.sample_times))
    if onset[0][0] or (first["torque_any"] and not first["cop"]):
        transition = 0.0  # torque governs from m = 0, the CoP bound is not the limit (paper's "N/A" rows)
    elif bracket is None:
        transition = None
    else:
        transition = bisect(saturated, *bracket, REFINE_STEPS)[1]

    i_peak = int(np.argmax(values))
    low, high = grid[max(i_peak - 1, 0)], grid[min(i_peak + 1, len(grid) - 1)]

    def capability(mass: float) -> float:
        value = curve.capability(refined(mass))
        return -math.inf if value is None else value

    critical, peak = golden_max(capability, low, high, step / 2**REFINE_STEPS) if high > low else (grid[0], values[0])
    if peak < values[i_peak]:
        critical, peak = grid[i_peak], values[i_peak]

    max_feasible = grid[-1]
    if first_infeasible is not None:
        # Past the last feasible grid mass the warm SQP mostly meets infeasible QPs and runs to its
        # iteration limit before IPOPT is asked anyway (at (1.5, 1): 30-160 ms of each 125-255 ms
        # verdict, measured), so these solves start with IPOPT from the neighbour (`MAX_FEASIBLE_SQP`).
        def infeasible(mass: float) -> bool:
            return not curve.solve(mass, curve.nearest_feasible(mass), sqp=MAX_FEASIBLE_SQP).success

        # Each step costs an infeasibility verdict, the slowest solve there is: stop at grid / 8.
        max_feasible = bisect(infeasible, grid[-1], first_infeasible, 3)[0]
    return {
        "transition_mass": transition,
        "analytic_transition_mass": analytic,
        "critical_mass": critical,
        "peak_velocity": curve.sign * peak,
        "max_feasible_mass": max_feasible,
    }


def _onset_limits(problem: ReducedBSB, sol: RawSolution) -> tuple[bool, bool]:
    """(torque limit saturated, CoP bound reached) at t = 0, where the normal force is exactly M g."""
    active = problem.active_constraints(sol, problem.trajectory(sol, problem.sample_times[:1]))
    return active["torque_t0"], active["cop"]


def table1_task(payload: dict, progress: Progress) -> dict:
    """One Table I row (a job target of the queue's executor): the sweep's summary and its solve times."""
    disc = Discretisation(**payload["disc"])
    sweep = sweep_reduced(payload["torque_scale"], payload["bos_scale"], payload["direction"], payload["mass_step"],
                          disc=disc)
    times = sweep["solve_times_s"]
    return {"torque_scale": payload["torque_scale"], "bos_scale": payload["bos_scale"], **sweep["summary"],
            "solves": len(times), "solve_times_s": times}


def table1(
    workers: int = 1,
    direction: str = "forward",
    mass_step: float = MASS_STEP,
    disc: Discretisation = Discretisation(),
    progress: Progress | None = None,
) -> list[dict]:
    """The summaries of the paper's eight Table I conditions, in the paper's order, solved on the job
    queue's local executor (`workers` fresh processes)."""
    from .jobs import LocalExecutor, run_tasks

    tasks = [("bsb_explorer.sweeps:table1_task", {"torque_scale": t, "bos_scale": b, "direction": direction,
                                                  "mass_step": mass_step, "disc": asdict(disc)})
             for t, b in TABLE1]
    report = progress or (lambda done, total: None)
    # Longest first: a condition's cost grows with its mass range, which scales with the torque limit, and
    # starting the two 2 tau_ref sweeps first halves the wall time on two processes (measured). Since every
    # sweep starts an SQP chain of its own (issue 18), the order changes no result.
    order = sorted(range(len(tasks)), key=lambda i: -TABLE1[i][0])
    finished = []

    def done(i: int, row: dict) -> None:
        finished.append(i)
        report(len(finished), len(tasks))

    executor = LocalExecutor(max(1, workers))
    try:
        rows = run_tasks(executor, [tasks[i] for i in order], done)
    finally:
        executor.close()
    by_index = dict(zip(order, rows))
    return [by_index[i] for i in range(len(tasks))]
