"""Speed of the reduced-order BSB engine: per-NLP solve times and the whole Table I on 1 and 2 processes.

Run: python benchmarks/reduced.py   (prints the figures recorded in docs/BENCHMARKS.md)
"""

from __future__ import annotations

import time

import numpy as np

from bsb_explorer.problems.reduced_bsb import ReducedBSB
from bsb_explorer.sweeps import table1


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
    print(f"{name:<38} n={ms.size:4d}  median {np.median(ms):6.2f} ms  p95 {np.percentile(ms, 95):7.2f} ms")


def main() -> None:
    start = time.perf_counter()
    problem = ReducedBSB()
    print(f"build (once per discretisation)        {time.perf_counter() - start:6.3f} s")
    masses = np.arange(0.0, 2.55, 0.05)
    warm_solves(problem, masses)  # first calls load the solver libraries
    describe("warm continuation, (1,1), 0-2.5 kg", warm_solves(problem, masses))
    describe("cold start, (1,1), 0-2.5 kg", cold_solves(problem, masses))
    for workers in (1, 2):
        start = time.perf_counter()
        rows = table1(workers=workers)
        wall = time.perf_counter() - start
        times = [t for row in rows for t in row["solve_times_s"]]
        describe(f"Table I, every NLP ({workers} process{'es' if workers > 1 else ''})", times)
        print(f"Table I wall time, {workers} process{'es' if workers > 1 else ''}:     {wall:6.2f} s "
              f"({len(times)} NLPs)")


if __name__ == "__main__":
    main()
