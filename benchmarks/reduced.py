"""Speed of the reduced-order BSB engine, in fresh and in long-lived processes.

The server's queue workers solve one curve after another for hours, so every figure that matters to
a user is taken in a process that has already solved: the same sweep three times in a row, a sweep
after other conditions, and the whole Table I twice in the same two worker processes.

Run: python benchmarks/reduced.py   (prints the figures recorded in docs/BENCHMARKS.md)
"""

from __future__ import annotations

import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context

import numpy as np

from bsb_explorer.problems.reduced_bsb import RawSolution, ReducedBSB, reduced_problem
from bsb_explorer.sweeps import TABLE1, sweep_reduced


def cold_solves(problem: ReducedBSB, masses: np.ndarray) -> list[float]:
    mech = problem.mech
    return [problem.solve(mech.tau_ref, mech.bos_ref, m).solve_time_s for m in masses]


def warm_solves(problem: ReducedBSB, masses: np.ndarray) -> list[float]:
    mech, prev, times = problem.mech, None, []
    for m in masses:
        prev = problem.solve(mech.tau_ref, mech.bos_ref, m, warm=prev)
        times.append(prev.solve_time_s)
    return times


def describe(name: str, times: list[float]) -> None:
    ms = 1e3 * np.asarray(times)
    print(f"{name:<44} n={ms.size:4d}  median {np.median(ms):6.2f} ms  p95 {np.percentile(ms, 95):7.2f} ms")


def timed_sweep(torque_scale: float, bos_scale: float) -> tuple[dict, float]:
    start = time.perf_counter()
    sweep = sweep_reduced(torque_scale, bos_scale)
    return sweep, time.perf_counter() - start


def sweep_row(label: str, sweep: dict, wall: float) -> None:
    """One row of issue 18's table: points solved by SQP / by the IPOPT fallback, medians, wall."""
    points = sweep["points"]
    solvers = Counter(p["solver"] for p in points)
    print(f"| {label:<28} | {solvers['sqpmethod']} / {solvers['ipopt']} (of {len(points)}) "
          f"| {np.median([p['iterations'] for p in points]):.0f} | {1e3 * np.median(sweep['solve_times_s']):.1f} ms "
          f"| {wall:.2f} s |")


def table1_row(condition: tuple[float, float]) -> tuple[float, int]:
    """One Table I sweep in a worker: its wall time and number of NLPs."""
    sweep, wall = timed_sweep(*condition)
    return wall, len(sweep["solve_times_s"])


def table1_twice_in_the_same_workers(workers: int = 2) -> None:
    # Longest first, as `sweeps.table1` orders them: the 2 tau_ref sweeps cover the widest mass range.
    order = sorted(TABLE1, key=lambda c: -c[0])
    with ProcessPoolExecutor(workers, mp_context=get_context("forkserver")) as pool:
        list(pool.map(time.sleep, [0.0] * workers))  # start the workers before the clock runs
        for run in (1, 2):
            start = time.perf_counter()
            rows = list(pool.map(table1_row, order))
            wall = time.perf_counter() - start
            print(f"Table I, run {run} in the same {workers} worker processes: {wall:6.2f} s "
                  f"({sum(n for _, n in rows)} NLPs, longest sweep {max(w for w, _ in rows):.2f} s)")


def where_the_time_goes() -> None:
    """Every NLP of a wide sweep and of Table I in this process, by how it ended: the SQP answer, an IPOPT
    fallback, or an infeasibility verdict (every attempt failed)."""
    problem, solves = reduced_problem(), []
    solve = problem.solve

    def recorded(*args, **kwargs) -> RawSolution:
        solves.append(solve(*args, **kwargs))
        return solves[-1]

    problem.solve = recorded  # the sweeps call the shared problem's solve
    try:
        for label, conditions in (("sweep_reduced(1.5, 1)", [(1.5, 1.0)]), ("Table I, one process", TABLE1)):
            solves.clear()
            for condition in conditions:
                sweep_reduced(*condition)
            kinds = Counter()
            seconds = Counter()
            for sol in solves:
                kind = "SQP" if sol.solver == "sqpmethod" else "IPOPT fallback" if sol.success else "verdict"
                kinds[kind] += 1
                seconds[kind] += sol.solve_time_s
            figures = ", ".join(f"{k} {kinds[k]} NLPs {seconds[k]:.2f} s" for k in ("SQP", "IPOPT fallback", "verdict"))
            print(f"{label}: {figures}")
        # A rescue: IPOPT from the neighbour said infeasible, IPOPT from rest then solved it.
        rescued = sum(1 for sol in solves if sol.success and len(sol.attempts) == 3)
        warm_infeasible = sum(1 for sol in solves if len(sol.attempts) >= 2 and sol.attempts[1] != "Solve_Succeeded")
        print(f"Table I: IPOPT from rest rescued {rescued} of {warm_infeasible} solves IPOPT from the neighbour failed")
    finally:
        del problem.solve


def main() -> None:
    start = time.perf_counter()
    problem = ReducedBSB()
    print(f"build (once per discretisation)             {time.perf_counter() - start:6.3f} s")
    masses = np.arange(0.0, 2.55, 0.05)
    warm_solves(problem, masses)  # first calls load the solver libraries
    describe("warm continuation, (1,1), 0-2.5 kg", warm_solves(problem, masses))
    describe("cold start, (1,1), 0-2.5 kg", cold_solves(problem, masses))

    print("\n| sweep_reduced(1, 1) in one process | SQP / IPOPT fallbacks | median iterations "
          "| median solve | sweep wall |")
    print("|---|---|---|---|---|")
    for run in (1, 2, 3):
        sweep_row(f"run {run}", *timed_sweep(1.0, 1.0))
    for condition in ((2.0, 2.0), (0.3, 1.0), (1.0, 0.5)):
        timed_sweep(*condition)
    sweep_row("after (2,2), (0.3,1), (1,0.5)", *timed_sweep(1.0, 1.0))
    print("\nA new curve in a warm process (each condition new to it):")
    for condition in ((1.5, 1.0), (1.0, 1.5), (0.7, 0.8)):
        sweep, wall = timed_sweep(*condition)
        print(f"  sweep_reduced{condition}: {wall:5.2f} s, {len(sweep['solve_times_s'])} NLPs")
    print()
    where_the_time_goes()
    print()
    table1_twice_in_the_same_workers()


if __name__ == "__main__":
    main()
