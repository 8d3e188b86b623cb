"""Benchmark of the OP3 BSB NLP: build time, median solve time cold and warm on one core, the Fig. 6
suite's time estimated from them, and optionally the suite itself.

    python benchmarks/op3.py                      # one core: build, 6 cold solves, 2 Fig. 6 chains (30 warm)
    python benchmarks/op3.py --fig6 --workers 2   # and the whole Fig. 6 sweep (672 NLPs), timed
    python benchmarks/op3.py --off-grid           # and points between the shipped grid's, as queued

`--off-grid` solves conditions the shipped database lacks (between its Fig. 6 and Fig. 9 grid points)
as a queued job does: from the nearest stored neighbour's motion and multipliers (`sweeps_op3.
nearest_start`, `solve_point`), and cold for comparison.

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

from bsb_explorer import engine, native, paths, sweeps_op3
from bsb_explorer.conditions import Op3Condition
from bsb_explorer.problems import op3_bsb
from bsb_explorer.problems.op3_settings import HIP_HEIGHTS, STEP_LENGTHS
from bsb_explorer.store import Store
from bsb_explorer.sweeps_op3 import MASS_GRID, height_chains, run


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fig6", action="store_true", help="also time the whole Fig. 6 sweep")
    parser.add_argument("--workers", type=int, default=2, help="processes of the estimate and of --fig6")
    parser.add_argument("--off-grid", action="store_true", help="also solve points between the shipped grid's")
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
    if args.off_grid:
        off_grid(timed)
    if args.fig6:
        os.sched_setaffinity(0, set(cores))
        start = time.perf_counter()
        points = run([c for sl in STEP_LENGTHS for c in height_chains(sl)], workers=args.workers)
        print(f"Fig. 6 sweep: {len(points)} NLPs in {time.perf_counter() - start:.0f} s on {args.workers} workers, "
              f"{sum(p['success'] for p in points)} solved")


OFF_GRID = [Op3Condition(mass=0.6, hip_height=0.19, com_x=x, direction=d)
            for x, d in ((0.015, "forward"), (0.0123, "forward"), (-0.009, "forward"), (-0.017, "backward"),
                         (0.007, "backward"))]
OFF_GRID += [Op3Condition(mass=m, hip_height=h, step_length=sl)
             for m, h, sl in ((0.65, 0.19, 0.0), (0.25, 0.1405, 0.0), (1.05, 0.1575, 0.0),
                              (0.45, 0.127, STEP_LENGTHS[1]), (0.85, 0.1685, STEP_LENGTHS[1]))]
"""Conditions between the shipped grid's points: five of Fig. 9 (0.6 kg, hip 0.19 m) and five of Fig. 6."""


def off_grid(timed) -> None:
    """Each OFF_GRID condition solved as a queued job solves it and cold, with the medians."""
    store = Store(paths.shipped_db(), readonly=True)
    rows = []
    for condition in OFF_GRID:
        inputs = sweeps_op3.nearest_start(store, condition)
        warm, warm_cpu = timed(lambda c=condition, i=inputs: engine.solve(c, inputs=i))
        cold, cold_cpu = timed(lambda c=condition: engine.solve(c))
        rows.append((warm, warm_cpu, cold, cold_cpu))
        start = (warm.get("warm_from") or {}).get("com_x" if condition.com_x is not None else "mass")
        print(f"  {condition.key()}: from the neighbour ({start}) {warm['solve_time_s']:.2f} s, "
              f"{warm['iterations']} it, v = {warm['velocity']}; cold {cold['solve_time_s']:.2f} s, "
              f"{cold['iterations']} it, v = {cold['velocity']}")
    for name, at in (("from the nearest stored neighbour", 0), ("cold", 2)):
        print(f"off the grid, {name}: median {statistics.median(r[at]['solve_time_s'] for r in rows):.3f} s wall, "
              f"{statistics.median(r[at + 1] for r in rows):.3f} s CPU, median "
              f"{statistics.median(r[at]['iterations'] for r in rows)} iterations, "
              f"{sum(r[at]['success'] for r in rows)}/{len(rows)} solved")


if __name__ == "__main__":
    main()
