"""Speed of the MuJoCo validation: wall time per simulated second of one push (target <= 0.1 s on one
core), for both models and variants, and the time of the plans a push needs. CPU time is printed
beside wall time because the machine may be shared (pin the process to one core: taskset -c 0).

Run: taskset -c 0 python benchmarks/simulation.py [--repeats N]   (prints the figures recorded in docs/BENCHMARKS.md)
     python benchmarks/simulation.py --suite simulation[-FAMILY] [--workers 2]
         (the precomputed validation sweeps built into a copy of the shipped database: wall time, and
         the workers' wall and CPU seconds per family, which on a shared machine tell what a quiet one
         would take)
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from bsb_explorer.conditions import Op3Condition, ReducedCondition
from bsb_explorer.problems.op3_bsb import solve_op3
from bsb_explorer.problems.reduced_bsb import reduced_problem
from bsb_explorer.simulation import reference, robots, run


def pushes() -> dict[str, tuple]:
    """(spec, {k: push}) per model at the paper's conditions, with the time to plan each push."""
    out = {}
    mech = reduced_problem().mech
    cond = ReducedCondition(mass=0.5)
    spec = robots.reduced_spec(mech, cond.mass, mech.bos_ref)
    out["reduced (1, 1), 0.5 kg"] = (spec, {k: _timed(reference.reduced_push, cond, k) for k in (0.8, 1.5)})
    op3 = Op3Condition(mass=0.6, hip_height=0.19)
    bsb = solve_op3(op3)
    out["op3 sl 0, hip 0.19 m, 0.6 kg"] = (robots.op3_spec(op3.mass),
                                           {k: _timed(reference.op3_push, op3, k, bsb) for k in (0.8, 1.5)})
    return out


def _timed(fn, *args):
    start = time.perf_counter()
    push = fn(*args)
    return push, time.perf_counter() - start


def suite_build(suite: str, workers: int) -> None:
    """Build `suite` into a copy of the shipped database and print its timings."""
    import tempfile
    from pathlib import Path

    from bsb_explorer import paths
    from bsb_explorer.precompute import precompute
    from bsb_explorer.store import copy_database

    with tempfile.TemporaryDirectory() as tmp:
        db = Path(tmp) / "bsb.sqlite"
        copy_database(paths.shipped_db(), db)
        start = time.perf_counter()
        built = precompute(db, suite=suite, workers=workers, progress=False)["simulations"]["last_build"]
        wall = time.perf_counter() - start
    print(f"{suite}: {built['conditions']} conditions, wall {wall:.0f} s with {workers} workers")
    for family, seconds in built["worker_s"].items():
        print(f"  {family:<8} workers' wall {seconds:7.0f} s, CPU {built['worker_cpu_s'][family]:7.0f} s")
    cpu = sum(built["worker_cpu_s"].values())
    print(f"  total CPU {cpu:.0f} s: {cpu / workers / 60:.1f} min on {workers} idle cores")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--suite", help="time the build of this precompute suite instead (simulation[-family])")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    if args.suite:
        return suite_build(args.suite, args.workers)
    for name, (spec, by_k) in pushes().items():
        for k, (push, plan_s) in by_k.items():
            for variant in ("ideal", "servo"):
                run.simulate_push(spec, push, variant)  # compile the model once
                walls, cpus, simulated, outcome = [], [], 0.0, ""
                for _ in range(args.repeats):
                    start, cpu = time.perf_counter(), time.process_time()
                    result = run.simulate_push(spec, push, variant)
                    walls.append(time.perf_counter() - start)
                    cpus.append(time.process_time() - cpu)
                    # the settling before the push is simulated too
                    simulated = result["t"][-1] + run.SETTLE_TIME
                    outcome = result["outcome"]
                wall, cpu = float(np.median(walls)), float(np.median(cpus))
                print(f"{name:<30} k={k:<4} {variant:<6} plan {plan_s:5.2f} s  {simulated:4.2f} s simulated: "
                      f"wall {wall / simulated:6.3f} s, CPU {cpu / simulated:6.3f} s per simulated s  [{outcome}]")


if __name__ == "__main__":
    main()
