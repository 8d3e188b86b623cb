"""What a job of each family needs, for the queue's wall-time limits (each family's
`Family.time_limits`): each job runs through JobQueue on one fresh local worker process, so its time
includes the worker's imports and the NLP's build, as a user's first request of that family does.
Prints the wall time of each job and the limit it runs under.

    python benchmarks/limits.py [--families reduced op3 reduced-sweep lifting]

The lifting family (a basin of 28 OP3 NLPs when not cached, then two phase NLPs) takes minutes; leave
it out for a quick run.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from bsb_explorer.conditions import LiftingCondition, Op3Condition, ReducedCondition
from bsb_explorer.jobs import KINDS, JobQueue, LocalExecutor
from bsb_explorer.store import Store

FAMILIES = {
    "reduced": ("solve", lambda q: q.submit_solve(ReducedCondition(mass=0.4))),
    "op3": ("solve", lambda q: q.submit_solve(Op3Condition(mass=0.7, hip_height=0.15))),
    "reduced-sweep": ("sweep", lambda q: q.submit_sweep("reduced", {"torque_scale": 1.3, "bos_scale": 1.25,
                                                                    "direction": "forward"})),
    "lifting": ("solve", lambda q: q.submit_solve(LiftingCondition(task="hold", mass=0.45))),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--families", nargs="+", choices=list(FAMILIES), default=["reduced", "op3", "reduced-sweep"])
    args = parser.parse_args()
    print(f"machine: {os.cpu_count()} cores; load {os.getloadavg()[0]:.1f}")
    for family in args.families:
        kind, submit = FAMILIES[family]
        with tempfile.TemporaryDirectory() as tmp:
            store = Store(Path(tmp) / "bsb.sqlite")
            queue = JobQueue(store, poll_s=0.05)
            queue.start(LocalExecutor(1))  # a fresh worker: imports and builds count, as for a first request
            start = time.perf_counter()
            job, _ = submit(queue)
            (done,) = queue.wait([job["id"]], timeout_s=3600)
            seconds = time.perf_counter() - start
            queue.stop()
            store.close()
        model = family.split("-")[0]
        print(f"  {family}: {done['state']} in {seconds:.1f} s (limit {KINDS[kind].limit(model):g} s); "
              f"load {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
