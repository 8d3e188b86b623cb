"""The job queue on local worker processes: real solves, dedupe, and failures that stay with their job."""

import os
import signal

import pytest
import queue_helpers

from bsb_explorer.conditions import ReducedCondition
from bsb_explorer.jobs import JobQueue, LocalExecutor
from bsb_explorer.store import Store

queue_helpers.register()


@pytest.fixture(scope="module")
def running(tmp_path_factory):
    """A queue with two worker processes over a fresh file, shared by the tests of this module."""
    store = Store(tmp_path_factory.mktemp("jobs") / "bsb.sqlite")
    queue = JobQueue(store, poll_s=0.1)
    executor = LocalExecutor(2)
    queue.start(executor)
    yield queue, executor
    queue.stop()
    store.close()


def test_a_queued_solve_is_stored_and_the_same_condition_is_one_job(running):
    queue, _ = running
    job, created = queue.submit_solve(ReducedCondition(mass=0.35))
    same, created_again = queue.submit_solve(ReducedCondition(mass=0.35))
    assert created and not created_again and same["id"] == job["id"]
    (done,) = queue.wait([job["id"]], timeout_s=60)
    assert done["state"] == "done", done["error"]
    assert done["progress"] == 1.0 and done["worker"].startswith("pid ")
    assert queue.store.get_result(ReducedCondition(mass=0.35))["success"] is True


def test_a_crashing_worker_fails_only_its_job_and_is_replaced(running):
    queue, executor = running
    before = set(executor.pids())
    crash, _ = queue.submit("crash", "crash-1", {})
    solve, _ = queue.submit_solve(ReducedCondition(mass=0.45))
    crashed, solved = queue.wait([crash["id"], solve["id"]], timeout_s=60)
    assert crashed["state"] == "failed" and "died (exit code 3)" in crashed["error"]
    assert solved["state"] == "done", solved["error"]
    assert len(set(executor.pids()) - before) == 1  # exactly the crashed one was replaced


def test_a_hanging_job_is_killed_at_its_wall_time_limit(running):
    queue, _ = running
    job, _ = queue.submit("sleep", "hang-1", {"seconds": 30}, timeout_s=1.0)
    (hung,) = queue.wait([job["id"]], timeout_s=30)
    assert hung["state"] == "failed" and "wall-time limit of 1 s" in hung["error"]
    again, _ = queue.submit_solve(ReducedCondition(mass=0.55))
    assert queue.wait([again["id"]], timeout_s=60)[0]["state"] == "done"


def test_an_exception_is_stored_with_its_traceback(running):
    queue, _ = running
    job, _ = queue.submit("fail", "fail-1", {})
    (failed,) = queue.wait([job["id"]], timeout_s=30)
    assert failed["state"] == "failed" and "RuntimeError: this task always fails" in failed["error"]


def test_a_worker_killed_from_outside_fails_only_its_job(running):
    queue, _ = running
    job, _ = queue.submit("sleep", "sleep-kill", {"seconds": 20})

    def worker_pid() -> int | None:
        # The claiming thread names itself first; the pid follows once the worker process has the job.
        parts = ((queue.store.job(job["id"]) or {}).get("worker") or "").split()
        return int(parts[1]) if len(parts) > 1 else None

    os.kill(queue_helpers.wait_for(worker_pid), signal.SIGKILL)
    (killed,) = queue.wait([job["id"]], timeout_s=30)
    assert killed["state"] == "failed" and "died" in killed["error"]


def test_progress_is_reported_while_running(running):
    queue, _ = running
    job, _ = queue.submit("sleep", "sleep-progress", {"seconds": 1.5})
    partial = queue_helpers.wait_for(lambda: 0 < queue.store.job(job["id"])["progress"] < 1, timeout_s=10)
    assert partial
    assert queue.wait([job["id"]], timeout_s=30)[0]["progress"] == 1.0


def test_stopping_returns_running_jobs_to_the_queue_and_a_restart_runs_them(tmp_path):
    store = Store(tmp_path / "bsb.sqlite")
    first = JobQueue(store, poll_s=0.1)
    first.start(LocalExecutor(1))
    job, _ = first.submit("sleep", "sleep-restart", {"seconds": 1.0})
    queue_helpers.wait_for(lambda: store.job(job["id"])["state"] == "running")
    first.stop()
    assert store.job(job["id"])["state"] == "queued"

    second = JobQueue(store, poll_s=0.1)
    second.start(LocalExecutor(1))
    try:
        assert second.wait([job["id"]], timeout_s=30)[0]["state"] == "done"
    finally:
        second.stop()
        store.close()


def test_a_running_job_is_cancelled_and_its_worker_replaced(running):
    queue, executor = running
    job, _ = queue.submit("sleep", "sleep-cancel", {"seconds": 20})
    pid = queue_helpers.wait_for(lambda: ((queue.store.job(job["id"]) or {}).get("worker") or "").startswith("pid ")
                                 and int(queue.store.job(job["id"])["worker"].split()[1]))
    cancelled, was = queue.cancel(job["id"])
    assert was == "running" and cancelled["state"] == "cancelled"
    queue_helpers.wait_for(lambda: pid not in executor.pids(), timeout_s=10)  # stopped, not left to sleep on
    assert queue.store.job(job["id"])["state"] == "cancelled"
    after, _ = queue.submit_solve(ReducedCondition(mass=0.65))
    assert queue.wait([after["id"]], timeout_s=60)[0]["state"] == "done"


def test_wall_time_limits_are_per_model():
    from bsb_explorer import registry
    from bsb_explorer.jobs import KINDS

    reduced = registry.get("reduced").time_limits["solve"]
    assert KINDS["solve"].limit("reduced") == reduced < KINDS["solve"].limit("lifting")
    assert KINDS["chain"].limit("op3") == KINDS["sweep"].limit(None) == KINDS["sweep"].timeout_s


def test_a_cancel_from_another_process_stops_the_running_worker(running):
    queue, executor = running
    job, _ = queue.submit("sleep", "sleep-cancel-elsewhere", {"seconds": 20})
    pid = queue_helpers.wait_for(lambda: ((queue.store.job(job["id"]) or {}).get("worker") or "").startswith("pid ")
                                 and int(queue.store.job(job["id"])["worker"].split()[1]))
    elsewhere = Store(queue.store.path)  # what a server over the same file holds
    try:
        cancelled, was = JobQueue(elsewhere).cancel(job["id"])
    finally:
        elsewhere.close()
    assert was == "running" and cancelled["state"] == "cancelled"
    queue_helpers.wait_for(lambda: pid not in executor.pids(), timeout_s=10)
    assert queue.store.job(job["id"])["state"] == "cancelled"
