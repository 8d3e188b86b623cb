"""The same queue on a Dask cluster (a 2-worker LocalCluster; in threads for a quick start, which the
executor's per-process lock keeps from running two solves at once): solves, progress, failures and
the wall-time limit."""

import pytest

distributed = pytest.importorskip("distributed")

import queue_helpers  # noqa: E402

from bsb_explorer.conditions import ReducedCondition  # noqa: E402
from bsb_explorer.jobs import DaskExecutor, JobQueue  # noqa: E402
from bsb_explorer.store import Store  # noqa: E402

queue_helpers.register()


@pytest.fixture(scope="module")
def running(tmp_path_factory):
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None)
    store = Store(tmp_path_factory.mktemp("dask") / "bsb.sqlite")
    queue = JobQueue(store, poll_s=0.1)
    executor = DaskExecutor(cluster.scheduler_address)
    assert executor.slots == 2
    queue.start(executor)
    yield queue
    queue.stop()
    store.close()
    cluster.close()


def test_solves_run_on_the_cluster(running):
    ids = [running.submit_solve(ReducedCondition(mass=m))[0]["id"] for m in (0.2, 0.4, 0.6)]
    jobs = running.wait(ids, timeout_s=60)
    assert [j["state"] for j in jobs] == ["done"] * 3, [j["error"] for j in jobs]
    assert jobs[0]["worker"].startswith("dask ")
    assert running.store.get_result(ReducedCondition(mass=0.4))["success"] is True


def test_progress_comes_back_from_the_workers(running):
    job, _ = running.submit("sleep", "dask-progress", {"seconds": 1.5})
    assert queue_helpers.wait_for(lambda: 0 < running.store.job(job["id"])["progress"] < 1, timeout_s=10)
    assert running.wait([job["id"]], timeout_s=30)[0]["state"] == "done"


def test_a_failing_task_and_a_slow_one_fail_alone(running):
    failing, _ = running.submit("fail", "dask-fail", {})
    slow, _ = running.submit("sleep", "dask-slow", {"seconds": 3}, timeout_s=0.5)
    solve, _ = running.submit_solve(ReducedCondition(mass=0.8))
    failed, timed_out, solved = running.wait([failing["id"], slow["id"], solve["id"]], timeout_s=60)
    assert failed["state"] == "failed" and "this task always fails" in failed["error"]
    assert timed_out["state"] == "failed" and "wall-time limit" in timed_out["error"]
    assert solved["state"] == "done"
