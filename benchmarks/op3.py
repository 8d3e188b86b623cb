"""Benchmark of the OP3 BSB NLP: build time, median solve time cold and warm on one core, the Fig. 6
suite's time estimated from them, and optionally the suite itself.

    python benchmarks/op3.py                      # one core: build, 6 cold solves, 2 Fig. 6 chains (30 warm)
    python benchmarks/op3.py --fig6 --workers 2   # and the whole Fig. 6 sweep (672 NLPs), timed

The process is pinned to one CPU, so the medians are one core's however many the machine has; each
solve's CPU time is printed beside its wall time, since on a shared machine the wall time also counts
the waits for the core. The estimate is what 2 x 21 chains of 16 masses cost when each chain's first
point is solved cold and the rest warm, shared by `--workers` processes (from the wall medians, and
from the CPU medians: the figure a quiet machine would give).
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

from bsb_explorer import native
from bsb_explorer.conditions import Op3Condition
from bsb_explorer.problems import op3_bsb
from bsb_explorer.problems.op3_settings import HIP_HEIGHTS, STEP_LENGTHS
from bsb_explorer.sweeps_op3 import MASS_GRID, height_chains, run


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fig6", action="store_true", help="also time the whole Fig. 6 sweep")
    parser.add_argument("--workers", type=int, default=2, help="processes of the estimate and of --fig6")
    args = parser.parse_args()
    if args.workers < 1:
        parser.error("--workers: must be at least 1")
    cores = sorted(os.sched_getaffinity(0))
    os.sched_setaffinity(0, {cores[0]})

    start = time.perf_counter()
    op3_bsb.problem(0.0)
    print(f"build (sl = 0): {time.perf_counter() - start:.2f} s, on CPU {cores[0]} of {len(cores)}")

    def timed(solve):
        """(result, CPU seconds of this process, the result's post-processing included): on a shared
        machine the wall time also counts the waits for the core."""
        cpu = time.process_time()
        result = solve()
        return result, time.process_time() - cpu

    cold, cold_cpu = zip(*(timed(lambda h=h, m=m: op3_bsb.solve_op3(Op3Condition(mass=m, hip_height=h)))
                          for h in (0.12, 0.19) for m in (0.0, 0.7, 1.4)))
    cold_median = statistics.median(r["solve_time_s"] for r in cold)
    print(f"cold: median {cold_median:.3f} s wall, {statistics.median(cold_cpu):.3f} s CPU, median "
          f"{statistics.median(r['iterations'] for r in cold)} iterations, "
          f"{sum(r['success'] for r in cold)}/{len(cold)} solved")
    stats = op3_bsb.problem(0.0).solver.stats()  # the last cold solve's
    per_call = {name: 1e3 * stats[f"t_wall_nlp_{name}"] / max(stats[f"n_call_nlp_{name}"], 1)
                for name in ("hess_l", "jac_g")}
    print(f"derivatives per call (last cold solve): Hessian {per_call['hess_l']:.2f} ms, Jacobian "
          f"{per_call['jac_g']:.2f} ms ({'compiled' if native.enabled() and native._compiler() else 'CasADi VM'})")
    # two chains of the Fig. 6 sweep as they run: along the mass in 0.1 kg steps, each point started
    # from the last one's primal and dual solution (`sweeps_op3.solve_chain`, here one solve at a time)
    warm, warm_cpu = [], []
    for chain in height_chains(0.0, hip_heights=(0.12, 0.19)):
        last = None
        for condition in chain:
            result, cpu = timed(lambda c=condition, w=last: op3_bsb.solve_op3(c, w, keep_multipliers=True))
            if last is not None:
                warm.append(result)
                warm_cpu.append(cpu)
            last = result if result["success"] else last
    warm_median = statistics.median(r["solve_time_s"] for r in warm)
    print(f"warm (continuation along the mass): median {warm_median:.3f} s wall, "
          f"{statistics.median(warm_cpu):.3f} s CPU, "
          f"median {statistics.median(r['iterations'] for r in warm)} iterations, "
          f"{sum(r['success'] for r in warm)}/{len(warm)} solved")
    n_chains = len(STEP_LENGTHS) * len(HIP_HEIGHTS)

    def suite(cold_s: float, warm_s: float) -> str:
        seconds = n_chains * (cold_s + (len(MASS_GRID) - 1) * warm_s) / args.workers
        return f"{seconds:.0f} s = {seconds / 60:.1f} min"

    print(f"Fig. 6 suite estimate ({n_chains} chains x {len(MASS_GRID)} masses, first point cold, {args.workers} "
          f"workers): {suite(cold_median, warm_median)} from the wall medians, "
          f"{suite(statistics.median(cold_cpu), statistics.median(warm_cpu))} from the CPU medians")
    if args.fig6:
        os.sched_setaffinity(0, set(cores))
        start = time.perf_counter()
        points = run([c for sl in STEP_LENGTHS for c in height_chains(sl)], workers=args.workers)
        print(f"Fig. 6 sweep: {len(points)} NLPs in {time.perf_counter() - start:.0f} s on {args.workers} workers, "
              f"{sum(p['success'] for p in points)} solved")


if __name__ == "__main__":
    main()
