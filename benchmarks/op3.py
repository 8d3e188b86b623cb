"""Benchmark of the OP3 BSB NLP: build time, median solve time cold and warm, optional Fig. 6 sweep.

    python benchmarks/op3.py                 # one core: build, 6 cold solves, 2 Fig. 6 chains (30 warm)
    python benchmarks/op3.py --fig6 --workers 2   # the whole Fig. 6 sweep (672 NLPs)
"""

from __future__ import annotations

import argparse
import statistics
import time

from bsb_explorer.conditions import Op3Condition
from bsb_explorer.problems import op3_bsb
from bsb_explorer.sweeps_op3 import STEP_LENGTHS, height_chains, run


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fig6", action="store_true", help="also time the whole Fig. 6 sweep")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()

    start = time.perf_counter()
    op3_bsb.problem(0.0)
    print(f"build (sl = 0): {time.perf_counter() - start:.2f} s")

    cold = [op3_bsb.solve_op3(Op3Condition(mass=m, hip_height=h))
            for h in (0.12, 0.19) for m in (0.0, 0.7, 1.4)]
    print(f"cold: median {statistics.median(r['solve_time_s'] for r in cold):.3f} s, "
          f"median {statistics.median(r['iterations'] for r in cold)} iterations, "
          f"{sum(r['success'] for r in cold)}/{len(cold)} solved")
    # two chains of the Fig. 6 sweep as it runs: along the mass in 0.1 kg steps, each point started
    # from the last one's primal and dual solution
    chains = height_chains(0.0, hip_heights=(0.12, 0.19))
    warm = [r for r in run(chains, workers=1, progress=False) if r["condition"]["mass"] > 0]
    print(f"warm (continuation along the mass): median {statistics.median(r['solve_time_s'] for r in warm):.3f} s, "
          f"median {statistics.median(r['iterations'] for r in warm)} iterations, "
          f"{sum(r['success'] for r in warm)}/{len(warm)} solved")
    if args.fig6:
        start = time.perf_counter()
        points = run([c for sl in STEP_LENGTHS for c in height_chains(sl)], workers=args.workers)
        print(f"Fig. 6 sweep: {len(points)} NLPs in {time.perf_counter() - start:.0f} s on {args.workers} workers, "
              f"{sum(p['success'] for p in points)} solved")


if __name__ == "__main__":
    main()
