"""Speed of the MuJoCo validation: wall time per simulated second of one push (target <= 0.1 s on one
core), for both models and variants, and the time of the plans a push needs. CPU time is printed
beside wall time because the machine may be shared (pin the process to one core: taskset -c 0).

Run: taskset -c 0 python benchmarks/simulation.py [--repeats N]   (prints the figures recorded in docs/BENCHMARKS.md)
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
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
