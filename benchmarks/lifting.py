"""Lifting trajectory optimisation (paper Sec. 8): every local optimum of each task, timed.

Run: python benchmarks/lifting.py [--mass 0.6] [--json results.json]
Solves the lift-and-hold with the BSB threshold and with the CoP margin, and the lift-and-release,
through the engine (so each result is stamped with its condition and settings hash), and prints the
optima table of docs/RESULTS.md: per initial guess and knot spacing, the squat-to-stand's cost, the
CoM X velocity it arrives with, whether that state is inside the threshold's basin and in its hull,
and whether the stabilisation from it is feasible. The thresholds (each task's phase basin) are
solved first and timed.
"""

from __future__ import annotations

import argparse
import json
import time

from bsb_explorer import engine
from bsb_explorer.conditions import LiftingCondition
from bsb_explorer.problems import lifting, lifting_phases

CASES = (("hold", "bsb"), ("hold", "cop-margin"), ("release", "bsb"))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mass", type=float, default=0.6)
    parser.add_argument("--json", help="also write the full results to this file")
    args = parser.parse_args()
    for task in ("hold", "release"):
        start = time.perf_counter()
        b = lifting.task_basin(task, args.mass)["points"]
        wall = time.perf_counter() - start
        print(f"{task} threshold: {len(b['com_x'])} standing poses x 2 directions, {wall:.1f} s; CoM X {b['com_x']}, "
              f"forward {b['forward']}, backward {b['backward']}")
    results = []
    print("| task / threshold | guess | knot intervals on [0, T1] | cost (N^2 m^2 s) | CoM X vel. at T1 (m/s) "
          "| inside basin | in hull | stabilisation | chosen | solve (s) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for task, constraint in CASES:
        start = time.perf_counter()
        r = engine.solve(LiftingCondition(task=task, mass=args.mass, constraint=constraint))
        wall = time.perf_counter() - start
        for o in r["optima"]:
            cost = "—" if o["cost"] is None else f"{o['cost']:.4f}"
            print(f"| {task} / {constraint} | {o['guess']} | {o['intervals']} | {cost} ({o['status']}) "
                  f"| {o['arrival_com_xdot']:+.4f} | {'yes' if o['inside_basin'] else 'no'} "
                  f"| {'yes' if o['in_hull'] else 'no'} | {o['stabilisation_status']} | {'yes' if o['chosen'] else ''} "
                  f"| {o['solve_time_s']:.1f} |")
        print(f"<!-- {task} / {constraint}: wall {wall:.1f} s -->")
        results.append(r)
    built = lifting_phases.built_phases().items()
    builds = ", ".join(f"{name} x{n}: {ph.build_time_s:.2f} s" for (name, n), ph in built)
    print(f"\nbuilt phase NLPs (name x knot intervals): {builds}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f)


if __name__ == "__main__":
    main()
