"""Served workers build the families' on-demand NLPs while idle (`Family.warm_up`), yielding to jobs."""

import queue_helpers

from bsb_explorer import registry
from bsb_explorer.jobs import LocalExecutor
from bsb_explorer.problems.op3_settings import STEP_LENGTHS


def _run(executor: LocalExecutor, target: str) -> dict:
    return executor.run(target, {}, 120, lambda done, total: None, lambda worker: None)


def test_a_job_arriving_during_the_warm_up_waits_one_piece_at_most_and_a_failing_one_is_skipped():
    executor = LocalExecutor(1, ("queue_helpers:failing_warm_up", "queue_helpers:warm_up_pieces"))
    try:
        first = _run(executor, "queue_helpers:warmed")
        assert len(first["warmed"]) <= 1
        everything = list(range(queue_helpers.WARM_PIECES))
        last = queue_helpers.wait_for(lambda: (r := _run(executor, "queue_helpers:warmed"))["warmed"] == everything
                                      and r)
        assert last["pid"] == first["pid"]  # the failing warm-up did not cost the worker
    finally:
        executor.close()


def test_served_workers_build_the_op3_and_reduced_nlps_before_any_job_asks():
    cold = LocalExecutor(1)  # without warm-up a worker builds only what its jobs need
    try:
        assert _run(cold, "queue_helpers:built_nlps") == {"op3": [], "reduced": 0}
    finally:
        cold.close()
    warm = LocalExecutor(1, registry.warm_ups())
    try:
        expected = sorted(round(s, 9) for s in STEP_LENGTHS)
        built = queue_helpers.wait_for(lambda: (r := _run(warm, "queue_helpers:built_nlps"))["op3"] == expected and r,
                                       timeout_s=120, interval_s=0.5)
        assert built["reduced"] == 1
    finally:
        warm.close()
