"""Lifting trajectory optimisation (paper Sec. 8): build and solve time of each phase, and the outcome.

Run: python benchmarks/lifting.py [--mass 0.6] [--json results.json] [--probe 0.0 0.2 0.4]
Solves the lift-and-hold with the BSB threshold and with the CoP margin, and the lift-and-release,
through the engine (so each result is stamped with its condition and settings hash). BSB points for
the basins are read from the store (yours or the shipped one) or solved first, and timed.
`--probe V...`: hold solves with the standing CoM X velocity pinned to each V instead of the
threshold, to see where the stabilisation stops being feasible against the basin's prediction.
"""

from __future__ import annotations

import argparse
import json
import time

from bsb_explorer import engine, paths, sweeps_op3
from bsb_explorer.conditions import LiftingCondition
from bsb_explorer.problems import lifting
from bsb_explorer.store import Store

CASES = (("hold", "bsb"), ("hold", "cop-margin"), ("release", "bsb"))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mass", type=float, default=0.6)
    parser.add_argument("--json", help="also write the full results to this file")
    parser.add_argument("--probe", type=float, nargs="*", default=[], help="standing CoM X velocities, m/s")
    args = parser.parse_args()
    store = Store(paths.readable_db(None), readonly=True)
    basins = {}
    for mass in sorted({0.0, args.mass}):
        start = time.perf_counter()
        points = basins[mass] = sweeps_op3.stored_basin(store, mass) or sweeps_op3.solve_basin(mass)
        print(f"basin BSB({mass:g} kg), {len(points['com_x'])} CoM X x 2 directions: "
              f"{time.perf_counter() - start:6.1f} s now, {points['solve_time_s']:6.1f} s of solves when computed")
    results = []
    for task, constraint in CASES:
        start = time.perf_counter()
        condition = LiftingCondition(task=task, mass=args.mass, constraint=constraint)
        r = engine.solve(condition, inputs={"points": basins[lifting.basin_mass(task, args.mass)]})
        wall = time.perf_counter() - start
        s = r["standing_state"] or {}
        print(f"\n{task} / {constraint}: feasible {r['feasible']}, cost {r['cost']:.4f} N^2 m^2 s, "
              f"CoP range [{r['cop_range'][0]:+.4f}, {r['cop_range'][1]:+.4f}] m, wall {wall:.1f} s")
        print(f"  standing ({s.get('com')} CoM): x {s.get('com_x'):+.4f} m, xdot {s.get('com_xdot'):+.4f} m/s, "
              f"inside BSB {s.get('inside_bsb')}, basin velocities at x {s.get('bsb_velocity_range')}")
        for p in r["phases"]:
            print(f"  {p['name']:<15} {p['status']:<28} {p['iterations']:4d} it  solve {p['solve_time_s']:6.2f} s  "
                  f"cost {p['cost']}")
        results.append(r)
    phases = lifting.built_phases().items()
    builds = ", ".join(f"{name} x{n}: {phase.build_time_s:.2f} s" for (name, n), phase in phases)
    print(f"\nbuilt phase NLPs (name x knot intervals): {builds}")
    for v in args.probe:
        r = lifting.solve_task("hold", args.mass, "bsb", basins[args.mass], probe_velocity=v)
        s = r["standing_state"]
        print(f"probe xdot(T1) {v:+.3f} m/s: inside BSB {s['inside_bsb'] if s else None}, "
              + ", ".join(f"{p['name']} {p['status']} (cost {p['cost']})" for p in r["phases"]))
        results.append(r)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f)


if __name__ == "__main__":
    main()
