"""The probes of issue 16 against a real uvicorn server on 127.0.0.1: oversized and malformed bodies,
canonical condition keys, trusted headers, the Host allow-list and the documented status codes."""

from __future__ import annotations

import os
import re
import socket

import httpx
import pytest
import queue_helpers

from bsb_explorer import engine
from bsb_explorer.api.deps import owner_hash
from bsb_explorer.api.guard import MAX_BODY
from bsb_explorer.conditions import ReducedCondition
from bsb_explorer.store import Store

CURVE = {"torque_scale": 1.0, "bos_scale": 1.0, "direction": "forward"}
TOKEN = "file-token-4a1f"
LENGTH = re.compile(rb"content-length:\s*(\d+)", re.IGNORECASE)


@pytest.fixture(scope="module")
def served(tmp_path_factory):
    """A server (no workers: jobs only queue) over a file holding the point at mass 0; yields (base, port, db)."""
    db = tmp_path_factory.mktemp("hardening") / "bsb.sqlite"
    store = Store(db)
    store.put_results([engine.solve(ReducedCondition(mass=0.0))])
    store.close()
    with queue_helpers.serving(db, workers=0) as (base, port, _):
        yield base, port, db


@pytest.fixture(scope="module")
def tokened(tmp_path_factory):
    """A server whose writes need the token of a --token-file; yields (base, port, process)."""
    folder = tmp_path_factory.mktemp("tokened")
    (folder / "token").write_text(TOKEN + "\n")
    with queue_helpers.serving(folder / "bsb.sqlite", workers=0, token_file=folder / "token") as served_:
        yield served_


@pytest.fixture(scope="module")
def working(tmp_path_factory):
    """A server with two workers; yields (base, db)."""
    db = tmp_path_factory.mktemp("working") / "bsb.sqlite"
    with queue_helpers.serving(db, workers=2) as (base, _, _):
        yield base, db


def raw(port: int, data: bytes) -> tuple[int, bytes, bytes]:
    """Send `data` as it is on a fresh connection; the status, head and body of the answer."""
    with socket.create_connection(("127.0.0.1", port), timeout=30) as s:
        s.sendall(data)
        got = b""
        while b"\r\n\r\n" not in got:
            chunk = s.recv(65536)
            assert chunk, f"connection closed after {got!r}"
            got += chunk
        head, _, body = got.partition(b"\r\n\r\n")
        length = int(LENGTH.search(head).group(1))
        while len(body) < length:
            body += s.recv(65536)
        return int(head[9:12]), head, body


def post_head(port: int, length: int, *headers: str) -> bytes:
    lines = ["POST /api/solves HTTP/1.1", f"Host: 127.0.0.1:{port}", "Content-Type: application/json",
             f"Content-Length: {length}", *headers]
    return ("\r\n".join(lines) + "\r\n\r\n").encode()


def jobs_written(base: str) -> int:
    return sum(httpx.get(f"{base}/api/health").json()["jobs"].values())


# -- 1: body limit before parsing, short error answers -------------------------------------------


def test_a_21_mb_body_is_413_from_its_declared_length_before_it_is_sent(served):
    _, port, _ = served
    # Only the head and 1 kB of the declared 21 MB go out: the answer cannot wait for the rest.
    status, head, body = raw(port, post_head(port, 21_000_000) + b"{" + b" " * 1023)
    assert status == 413 and b"connection: close" in head.lower() and len(body) < 200


def test_a_streamed_body_is_cut_off_at_the_limit(served):
    _, port, _ = served
    head = (f"POST /api/solves HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nContent-Type: application/json\r\n"
            "Transfer-Encoding: chunked\r\n\r\n").encode()
    chunks = b"".join(b"400\r\n" + b" " * 1024 + b"\r\n" for _ in range(MAX_BODY // 1024 + 2))
    status, _, body = raw(port, head + chunks)
    assert status == 413 and str(MAX_BODY).encode() in body


def test_an_unknown_padding_field_is_named_without_its_value(served):
    base, _, _ = served
    padding = "x" * (MAX_BODY - 200)
    r = httpx.post(f"{base}/api/solves", json={"model": "reduced", "condition": {"mass": 0.1}, "padding": padding})
    assert r.status_code == 422 and ["body", "reduced", "padding"] in [e["loc"] for e in r.json()["detail"]]
    assert len(r.content) < 1000 and "xxxx" not in r.text


def test_off_loopback_the_token_is_checked_before_the_body_is_read(tokened):
    base, port, proc = tokened
    status, _, _ = raw(port, post_head(port, 21_000_000) + b"{")
    assert status == 401  # not 413: the token was checked first, the length never looked at
    status, _, _ = raw(port, post_head(port, 21_000_000, f"Authorization: Bearer {TOKEN}") + b"{")
    assert status == 413


# -- 2: strict types, malformed bodies, repeated names -------------------------------------------


@pytest.mark.parametrize("text, loc", [
    ('{"model": "reduced", "condition": {"mass": true}}', ["body", "reduced", "condition", "mass"]),
    ('{"model": "reduced", "condition": {"mass": "0.5"}}', ["body", "reduced", "condition", "mass"]),
    ('{"model": "reduced", "sweep": true, "condition": {"torque_scale": "1"}}',
     ["body", "reduced-sweep", "condition", "torque_scale"]),
    ('{"model": "reduced", "condition": {"mass": 0.1, "mass": 0.2}}', ["body", "condition", "mass"]),
    ('{"model": "reduced", "model": "op3", "condition": {}}', ["body", "model"]),
    ('{"model": "reduced", "condition": ' + "[" * 1000 + "]" * 1000 + "}", ["body"]),
    ('{"model": "reduced", "condition": {"mass": ' + "1" * 5000 + "}}", ["body"]),
    ('{"model": "reduced", "condition": {"mass": 0.1}', ["body"]),
])
def test_bad_bodies_are_422_naming_where_and_write_nothing(served, text, loc):
    base, _, _ = served
    before = jobs_written(base)
    r = httpx.post(f"{base}/api/solves", content=text, headers={"Content-Type": "application/json"})
    assert r.status_code == 422
    locs = [e["loc"] for e in r.json()["detail"]]
    assert any(found[:len(loc)] == loc and (len(loc) > 1 or len(found) <= 2) for found in locs), locs
    assert jobs_written(base) == before


def test_integers_still_count_as_floats(served):
    base, _, _ = served
    r = httpx.post(f"{base}/api/solves", json={"model": "reduced", "condition": {**CURVE, "mass": 0}})
    assert r.status_code == 200 and r.json()["result"]["condition"]["mass"] == 0.0


@pytest.mark.parametrize("path, query, name", [
    ("/api/bsb/point", "mass=0&mass=1", "mass"),
    ("/api/bsb/curve", "direction=forward&torque_scale=1&direction=backward", "direction"),
    ("/api/export", "model=reduced&model=op3", "model"),
    ("/api/solves", "limit=1&limit=1000", "limit"),
])
def test_a_repeated_query_parameter_is_422_naming_it(served, path, query, name):
    base, _, _ = served
    r = httpx.get(f"{base}{path}?{query}")
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["query", name]


# -- 3: canonical keys -----------------------------------------------------------------------------


def test_minus_zero_then_zero_both_answer_the_stored_point(served):
    base, _, _ = served
    minus = httpx.get(f"{base}/api/bsb/point", params={**CURVE, "mass": "-0.0"})
    zero = httpx.get(f"{base}/api/bsb/point", params={**CURVE, "mass": "0"})
    assert minus.status_code == zero.status_code == 200 and minus.headers["etag"] == zero.headers["etag"]
    assert zero.json()["condition"]["mass"] == 0.0
    posted = httpx.post(f"{base}/api/solves", json={"model": "reduced", "condition": {**CURVE, "mass": -0.0}})
    assert posted.status_code == 200 and posted.json()["id"] is None  # the stored point, no duplicate solve
    curve = httpx.get(f"{base}/api/bsb/curve", params={**CURVE, "bos_scale": "1.0000000000001"})
    assert [p["mass"] for p in curve.json()["points"]] == [0.0]


# -- 5 (part): forwarded headers -------------------------------------------------------------------


def test_x_forwarded_for_from_loopback_does_not_lift_the_per_client_cap(served):
    base, _, _ = served
    ids, codes = [], []
    owner = {"X-Owner-Secret": "cap" * 8}
    try:
        with httpx.Client(base_url=base) as client:
            for i in range(51):
                r = client.post("/api/solves", json={"model": "reduced", "condition": {"mass": 5 + i / 100}},
                                headers={"X-Forwarded-For": f"10.0.{i // 250}.{i % 250 + 1}", **owner})
                codes.append(r.status_code)
                if r.status_code == 202:
                    ids.append(r.json()["id"])
    finally:
        for job_id in ids:
            httpx.delete(f"{base}/api/solves/{job_id}", headers=owner)
    assert codes == [202] * 50 + [429]


# -- 7: the Host allow-list ------------------------------------------------------------------------


@pytest.mark.parametrize("host, status", [
    ("rebind.attacker.example", 400), ("rebind.attacker.example:{port}", 400), ("127.0.0.1.nip.io", 400),
    ("localhost:{port}", 200), ("127.0.0.1:{port}", 200), ("[::1]:{port}", 200), ("LOCALHOST", 200),
])
def test_only_loopback_host_names_are_answered(served, host, status):
    base, port, _ = served
    r = httpx.get(f"{base}/api/health", headers={"Host": host.format(port=port)})
    assert r.status_code == status


def test_a_rebound_page_cannot_write(served):
    base, _, _ = served
    before = jobs_written(base)
    r = httpx.post(f"{base}/api/solves", json={"model": "reduced", "condition": {"mass": 3.3}},
                   headers={"Host": "rebind.attacker.example"})
    assert r.status_code == 400 and jobs_written(base) == before


# -- 9: the documented status codes, health, --token-file ------------------------------------------


def test_delete_of_a_cancelled_job_is_409(served):
    base, _, _ = served
    job = httpx.post(f"{base}/api/solves", json={"model": "reduced", "condition": {"mass": 4.4}}).json()
    owner = {"X-Owner-Secret": job["owner_secret"]}
    assert httpx.delete(f"{base}/api/solves/{job['id']}", headers=owner).status_code == 200
    again = httpx.delete(f"{base}/api/solves/{job['id']}", headers=owner)
    assert again.status_code == 409 and "cancelled" in again.json()["detail"]


@pytest.mark.parametrize("path, params", [
    ("/api/health", {}), ("/api/models", {}), ("/api/bsb/curve", CURVE), ("/api/bsb/point", {**CURVE, "mass": 0}),
    ("/api/export", {"format": "csv"}), ("/api/solves", {}), ("/", {}),
])
def test_head_answers_every_get_route_without_a_body(served, path, params):
    base, _, _ = served
    get = httpx.get(f"{base}{path}", params=params)
    head = httpx.head(f"{base}{path}", params=params)
    assert get.status_code == head.status_code == 200 and head.content == b""
    assert head.headers.get("content-length") == get.headers.get("content-length")  # none when streamed


def test_the_bearer_scheme_is_case_insensitive_and_the_token_file_stays_out_of_the_process_list(tokened):
    base, _, proc = tokened
    body = {"model": "reduced", "condition": {"mass": 0.2}}
    assert httpx.post(f"{base}/api/solves", json=body).status_code == 401
    assert httpx.post(f"{base}/api/solves", json=body, headers={"Authorization": "Bearer nope"}).status_code == 401
    for scheme in ("bearer", "BEARER", "Bearer"):
        r = httpx.post(f"{base}/api/solves", json=body, headers={"Authorization": f"{scheme} {TOKEN}"})
        assert r.status_code == 202, scheme
    with open(f"/proc/{proc.pid}/cmdline", "rb") as f:
        assert TOKEN.encode() not in f.read()


def test_health_names_the_database_without_its_path(served):
    base, _, _ = served
    assert httpx.get(f"{base}/api/health").json()["db"] == "bsb.sqlite"


# -- 4, 5, 6: remembered failures, cancelling a running job, owners -------------------------------


def test_a_failure_is_the_answer_to_a_repeat_post_until_forced(served):
    base, _, db = served
    body = {"model": "reduced", "condition": {**CURVE, "mass": 9.5}}
    job = httpx.post(f"{base}/api/solves", json=body).json()
    owner = {"X-Owner-Secret": job["owner_secret"]}
    store = Store(db)  # this server runs no workers: fail the job in the file as its worker would
    assert store.claim_job("test")["id"] == job["id"]
    store.finish_job(job["id"], "failed", "exceeded the wall-time limit of 30 s; its worker was killed")
    store.close()
    again = httpx.post(f"{base}/api/solves", json=body)
    assert again.status_code == 200 and again.json()["id"] == job["id"] and again.json()["state"] == "failed"
    forced = httpx.post(f"{base}/api/solves", json={**body, "force": True}, headers=owner)
    assert forced.status_code == 202 and forced.json()["id"] != job["id"]
    assert httpx.delete(f"{base}/api/solves/{forced.json()['id']}", headers=owner).status_code == 200


def test_only_the_owner_or_the_token_cancels_and_lists_are_private(working):
    base, _ = working
    mine = httpx.post(f"{base}/api/solves", json={"model": "reduced", "sweep": True,
                                                 "condition": {**CURVE, "torque_scale": 2.9}}).json()
    theirs = httpx.post(f"{base}/api/solves", json={"model": "reduced", "sweep": True,
                                                   "condition": {**CURVE, "torque_scale": 2.8}}).json()
    assert mine["owner_secret"] != theirs["owner_secret"]
    assert abs(theirs["id"] - mine["id"]) > 1000  # ids are not counted up: none to guess from another's
    me = {"X-Owner-Secret": mine["owner_secret"]}
    listed = httpx.get(f"{base}/api/solves", headers=me).json()["jobs"]
    assert [j["id"] for j in listed] == [mine["id"]]
    assert httpx.get(f"{base}/api/solves").json()["jobs"] == []
    assert httpx.delete(f"{base}/api/solves/{theirs['id']}", headers=me).status_code == 403
    assert httpx.delete(f"{base}/api/solves/{theirs['id']}").status_code == 403
    for job in (mine, theirs):
        httpx.delete(f"{base}/api/solves/{job['id']}", headers={"X-Owner-Secret": job["owner_secret"]})


def test_a_running_job_is_cancelled_and_its_worker_stopped(working):
    base, db = working
    secret = "s" * 32
    # A test-only slow job, queued straight into the file with an owner: the server takes it at its poll.
    slow, _ = Store(db).submit_job("sleep", "cancel-running", {"seconds": 30}, owner=owner_hash(secret))
    worker = queue_helpers.wait_for(lambda: httpx.get(f"{base}/api/solves/{slow['id']}").json()["worker"])
    pid = int(worker.split()[1])
    r = httpx.delete(f"{base}/api/solves/{slow['id']}", headers={"X-Owner-Secret": secret})
    assert r.status_code == 200 and r.json()["state"] == "cancelled"

    def gone() -> bool:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return True
        return False

    queue_helpers.wait_for(gone, timeout_s=10)
    after = httpx.post(f"{base}/api/solves", json={"model": "reduced", "condition": {"mass": 0.15}}).json()
    assert queue_helpers.wait_for(lambda: httpx.get(f"{base}/api/solves/{after['id']}").json()["state"] == "done",
                                  timeout_s=60)


def test_export_streams_in_chunks_with_an_etag(served):
    base, _, _ = served
    for fmt in ("csv", "json", "ndjson"):
        r = httpx.get(f"{base}/api/export", params={"format": fmt})
        assert r.status_code == 200 and r.headers["transfer-encoding"] == "chunked"
        assert "content-length" not in r.headers and r.headers["etag"]
        assert httpx.get(f"{base}/api/export", params={"format": fmt},
                         headers={"If-None-Match": r.headers["etag"]}).status_code == 304
    rows = httpx.get(f"{base}/api/export", params={"format": "ndjson"}).text.splitlines()
    assert len(rows) == 1 and '"mass":0.0' in rows[0]
