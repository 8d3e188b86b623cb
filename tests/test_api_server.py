"""A real uvicorn server on 127.0.0.1 over a real SQLite file: queued solves, dedupe, a worker killed
mid-job, the server itself killed with jobs queued, and many concurrent readers."""

import asyncio
import os
import signal
import socket
import sqlite3

import httpx
import pytest
import queue_helpers

from bsb_explorer.store import Store

CONDITION = {"torque_scale": 1.0, "bos_scale": 1.0, "direction": "forward"}


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    """One server with two workers for the module; yields (base url, database path)."""
    db = tmp_path_factory.mktemp("server") / "bsb.sqlite"
    port = free_port()
    proc = queue_helpers.start_server(db, port, workers=2)
    yield f"http://127.0.0.1:{port}", db
    proc.terminate()
    proc.wait(30)


def wait_job(base: str, job_id: int, timeout_s: float = 60) -> dict:
    return queue_helpers.wait_for(
        lambda: (j := httpx.get(f"{base}/api/solves/{job_id}").json())["state"] not in ("queued", "running") and j,
        timeout_s, interval_s=0.1)


def test_a_queued_solve_appears_and_the_same_request_is_one_job(server):
    base, _ = server
    body = {"model": "reduced", "condition": {**CONDITION, "mass": 0.65}}
    first = httpx.post(f"{base}/api/solves", json=body)
    second = httpx.post(f"{base}/api/solves", json=body)
    assert first.status_code == 202 and first.json()["id"] == second.json()["id"]
    job = wait_job(base, first.json()["id"])
    assert job["state"] == "done" and job["result"]["condition"]["mass"] == 0.65
    point = httpx.get(f"{base}/api/bsb/point", params={**CONDITION, "mass": 0.65})
    assert point.status_code == 200 and point.json()["velocity"] == job["result"]["velocity"]
    again = httpx.post(f"{base}/api/solves", json=body)
    assert again.status_code == 200 and again.json()["id"] is None


def test_a_worker_killed_mid_job_fails_only_that_job(server):
    base, db = server
    # A test-only slow job, queued straight into the file: the server notices it within its poll.
    slow, _ = Store(db).submit_job("sleep", "server-kill", {"seconds": 20})
    solve = httpx.post(f"{base}/api/solves", json={"model": "reduced", "condition": {"mass": 0.75}}).json()
    worker = queue_helpers.wait_for(lambda: httpx.get(f"{base}/api/solves/{slow['id']}").json()["worker"])
    os.kill(int(worker.split()[1]), signal.SIGKILL)
    killed = wait_job(base, slow["id"])
    assert killed["state"] == "failed" and "died" in killed["error"]
    assert wait_job(base, solve["id"])["state"] == "done"
    after = httpx.post(f"{base}/api/solves", json={"model": "reduced", "condition": {"mass": 0.85}}).json()
    assert wait_job(base, after["id"])["state"] == "done"  # the replaced worker takes jobs


def test_200_concurrent_gets_all_succeed(server):
    base, _ = server
    solve = httpx.post(f"{base}/api/solves", json={"model": "reduced", "condition": {"mass": 0.95}}).json()
    wait_job(base, solve["id"])

    async def hammer() -> list[int]:
        limits = httpx.Limits(max_connections=200)
        async with httpx.AsyncClient(base_url=base, limits=limits, timeout=30) as client:
            paths = ["/api/bsb/curve", "/api/bsb/point", "/api/summary", "/api/health"]
            params = [CONDITION, {**CONDITION, "mass": 0.95}, {}, {}]
            replies = await asyncio.gather(*(client.get(paths[i % 4], params=params[i % 4]) for i in range(200)))
            return [r.status_code for r in replies]

    assert asyncio.run(hammer()) == [200] * 200


def test_sigkill_with_jobs_queued_loses_nothing(tmp_path):
    db = tmp_path / "bsb.sqlite"
    port = free_port()
    base = f"http://127.0.0.1:{port}"
    proc = queue_helpers.start_server(db, port, workers=1)
    try:
        slow, _ = Store(db).submit_job("sleep", "restart-slow", {"seconds": 1.0})
        queue_helpers.wait_for(lambda: httpx.get(f"{base}/api/solves/{slow['id']}").json()["state"] == "running")
        ids = [httpx.post(f"{base}/api/solves", json={"model": "reduced", "condition": {"mass": m}}).json()["id"]
               for m in (0.1, 0.2, 0.3)]
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
    finally:
        proc.kill()

    with sqlite3.connect(db) as conn:
        assert conn.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
        states = dict(conn.execute("SELECT id, state FROM jobs").fetchall())
    assert states[slow["id"]] == "running" and all(states[i] == "queued" for i in ids)

    proc = queue_helpers.start_server(db, port, workers=1)
    try:
        assert all(wait_job(base, i)["state"] == "done" for i in [slow["id"], *ids])
    finally:
        proc.terminate()
        proc.wait(30)


def test_a_fresh_install_serves_a_user_copy_of_the_shipped_database(tmp_path, monkeypatch):
    from bsb_explorer import paths, server

    shipped = tmp_path / "site" / "bsb.sqlite"
    shipped.parent.mkdir()
    store = Store(shipped)
    store.set_meta("build_id", "build-1")
    store.submit_job("solve", "k", {})
    store.finalize()
    store.close()
    shipped.chmod(0o444)  # as in a read-only site-packages
    monkeypatch.setattr(paths, "shipped_db", lambda: shipped)
    monkeypatch.setenv("BSB_EXPLORER_DATA", str(tmp_path / "data"))

    path = server.prepare_db(None)
    assert path == tmp_path / "data" / "bsb.sqlite" and path.exists()
    assert Store(path).meta("shipped_build_id") == "build-1"
    assert server.prepare_db(None) == path  # the second start reuses the copy


def test_beyond_loopback_writes_need_a_token(monkeypatch, capsys):
    from bsb_explorer.server import TOKEN_ENV, is_loopback, write_token

    monkeypatch.delenv(TOKEN_ENV, raising=False)
    assert is_loopback("127.0.0.1") and is_loopback("::1") and is_loopback("localhost")
    assert not is_loopback("0.0.0.0") and not is_loopback("example.org")
    assert write_token("127.0.0.1", None) is None
    made = write_token("0.0.0.0", None)
    assert made and made in capsys.readouterr().err
    monkeypatch.setenv(TOKEN_ENV, "from-env")
    assert write_token("0.0.0.0", None) == "from-env" and write_token("0.0.0.0", "given") == "given"
