"""The REST API in-process: read routes, caching headers, the solve routes, tokens, and bad input."""

import warnings
from pathlib import Path

import orjson
import pytest

with warnings.catch_warnings():  # starlette's TestClient warns about its httpx dependency
    warnings.simplefilter("ignore")
    from fastapi.testclient import TestClient

from bsb_explorer import engine
from bsb_explorer.api.app import create_app
from bsb_explorer.api.schemas import POINT_KEYS
from bsb_explorer.conditions import ReducedCondition
from bsb_explorer.models import op3
from bsb_explorer.models.reduced import ReducedMechanism
from bsb_explorer.store import copy_database

SHIPPED = Path(__file__).parents[1] / "precomputed" / "bsb.sqlite"
CURVE = {"torque_scale": 1.0, "bos_scale": 1.0, "direction": "forward"}
SUMMARY = {"transition_mass": 0.3, "analytic_transition_mass": 0.31, "critical_mass": 0.5,
           "peak_velocity": 0.45, "max_feasible_mass": 1.0}


@pytest.fixture(scope="module")
def solved() -> list[dict]:
    return [engine.solve(ReducedCondition(mass=m)) for m in (0.0, 0.5, 1.0)]


def make_client(tmp_path, solved=(), **options) -> TestClient:
    """An app over a fresh file with `solved` stored as one finished sweep; workers=0 so jobs only queue."""
    app = create_app(tmp_path / "bsb.sqlite", workers=0, **options)
    if solved:
        app.state.store.put_sweep({"condition": {"model": "reduced", **CURVE}, "points": list(solved),
                                   "summary": SUMMARY})
    return TestClient(app, base_url="http://127.0.0.1")


@pytest.fixture
def client(tmp_path, solved):
    with make_client(tmp_path, solved) as c:
        yield c


def jobs_written(client) -> int:
    return sum(client.get("/api/health").json()["jobs"].values())


def test_health_and_models(client):
    health = client.get("/api/health").json()
    assert health["status"] == "ok" and health["results"] == 3 and health["jobs"]["queued"] == 0
    models = {m["name"]: m for m in client.get("/api/models").json()["models"]}
    # the page draws with these instead of its own copies
    assert models["reduced"]["constants"]["tau_ref"] == ReducedMechanism().tau_ref
    assert models["op3"]["constants"]["foot_length"] == op3.FOOT_LENGTH
    assert set(models) == {"reduced", "op3", "lifting"} and models["reduced"]["available"]
    torque = models["reduced"]["parameters"]["torque_scale"]
    assert (torque["min"], torque["max"], torque["default"], torque["step"]) == (0.1, 3.0, 1.0, 0.1)
    assert torque["grid"][0] == 0.2 and torque["grid"][-1] == 2.0
    assert models["reduced"]["parameters"]["direction"]["values"] == ["forward", "backward"]
    assert models["reduced"]["parameters"]["mass"]["step"] == 0.05


def test_curve_with_summary_and_etag(client):
    r = client.get("/api/bsb/curve", params=CURVE)
    assert r.status_code == 200
    body = r.json()
    assert body["stored"] and body["summary"] == SUMMARY
    assert [p["mass"] for p in body["points"]] == [0.0, 0.5, 1.0]
    assert set(body["points"][0]) >= {"mass", "velocity", "success", "status", "active", "momentum_rates"}
    again = client.get("/api/bsb/curve", params=CURVE, headers={"If-None-Match": r.headers["etag"]})
    assert again.status_code == 304 and again.headers["etag"] == r.headers["etag"]


def test_unknown_things_are_404_with_a_hint(client):
    r = client.get("/api/bsb/curve", params={**CURVE, "torque_scale": 2.5})
    assert r.status_code == 404 and r.json()["hint"] == "POST /api/solves"
    assert client.get("/api/bsb/point", params={**CURVE, "mass": 0.25}).status_code == 404
    assert client.get("/api/solves/12345").status_code == 404
    for path in ("/api/op3/height-curve", "/api/op3/mass-curve", "/api/op3/basin", "/api/op3/point", "/api/lifting"):
        assert client.get(path).status_code == 404, path


def test_point_has_the_full_result(client, solved):
    body = client.get("/api/bsb/point", params={**CURVE, "mass": 0.5}).json()
    assert body["velocity"] == solved[1]["velocity"]
    assert len(body["trajectory"]["t"]) == len(solved[1]["trajectory"]["t"])


def test_a_missed_point_is_404_naming_the_stored_grid(client):
    r = client.get("/api/bsb/point", params={**CURVE, "mass": 0.6000001})
    assert r.status_code == 404 and r.json()["hint"] == "POST /api/solves"
    assert r.json()["stored_grid"] == {"mass": [0.0, 0.5, 1.0]}
    missed_torque = client.get("/api/bsb/point", params={**CURVE, "mass": 0.5, "torque_scale": 1.05}).json()
    assert missed_torque["stored_grid"] == {"torque_scale": [1.0]}


def test_nearest_answers_the_nearest_stored_point_and_its_distance(client, solved):
    exact = client.get("/api/bsb/point", params={**CURVE, "mass": 0.5, "nearest": "true"}).json()
    assert exact["nearest"] == {"condition": exact["condition"], "distance": 0.0}
    assert exact["velocity"] == solved[1]["velocity"]
    assert client.get("/api/bsb/point", params={**CURVE, "mass": 0.5}).json()["nearest"] is None
    near = client.get("/api/bsb/point", params={**CURVE, "mass": 0.6000001, "nearest": "true"}).json()
    assert near["condition"]["mass"] == 0.5 and near["velocity"] == solved[1]["velocity"]
    assert near["nearest"] == {"condition": near["condition"], "distance": pytest.approx(0.1000001)}
    # the largest difference over the numeric fields: torque 0.2 away outweighs mass 0.1 away
    far = client.get("/api/bsb/point", params={**CURVE, "mass": 0.4, "torque_scale": 1.2, "nearest": "true"}).json()
    assert far["nearest"]["distance"] == pytest.approx(0.2)
    # text fields match exactly: nothing is stored backward
    assert client.get("/api/bsb/point", params={**CURVE, "direction": "backward", "mass": 0.5,
                                                "nearest": "true"}).status_code == 404
    # a point stored nearer afterwards is the new answer (the cached one is dropped)
    client.app.state.store.put_results([engine.solve(ReducedCondition(mass=0.6))])
    nearer = client.get("/api/bsb/point", params={**CURVE, "mass": 0.6000001, "nearest": "true"}).json()
    assert nearer["condition"]["mass"] == 0.6 and nearer["nearest"]["distance"] == pytest.approx(1e-7)


def test_reduced_and_op3_points_share_one_shape(tmp_path):
    copy_database(SHIPPED, tmp_path / "bsb.sqlite")
    with TestClient(create_app(tmp_path / "bsb.sqlite", workers=0), base_url="http://127.0.0.1") as c:
        reduced = c.get("/api/bsb/point", params={**CURVE, "mass": 0.6}).json()
        op3_point = c.get("/api/op3/point", params={"mass": 0.33, "hip_height": 0.19, "nearest": "true"}).json()
    assert list(reduced) == list(op3_point) == list(POINT_KEYS)
    assert reduced["com_y"] is None and op3_point["mass"] is None and op3_point["com_y"] > 0
    assert op3_point["nearest"]["condition"] == op3_point["condition"] and op3_point["condition"]["mass"] == 0.3
    assert op3_point["nearest"]["distance"] == pytest.approx(0.03)


def test_summary_and_export(client):
    rows = client.get("/api/summary").json()["rows"]
    assert rows == [{"model": "reduced", **CURVE, **SUMMARY}]
    csv = client.get("/api/export", params={"format": "csv", **CURVE})
    assert csv.headers["content-type"].startswith("text/csv")
    lines = csv.text.strip().splitlines()
    assert len(lines) == 4 and "active.cop" in lines[0]
    as_json = client.get("/api/export", params={"format": "json", "mass": 1.0}).json()
    assert [r["mass"] for r in as_json["rows"]] == [1.0]
    ndjson = client.get("/api/export", params={"format": "ndjson", **CURVE})
    assert ndjson.headers["content-type"] == "application/x-ndjson"
    assert [orjson.loads(line)["mass"] for line in ndjson.text.splitlines()] == [0.0, 0.5, 1.0]
    assert client.get("/api/export", params={"format": "json", "mass": 7.0}).json() == {"rows": []}


def test_export_is_streamed_with_an_etag_that_moves_with_writes(client, solved):
    first = client.get("/api/export", params={"format": "json"})
    assert "content-length" not in first.headers  # streamed: the length is not known up front
    etag = first.headers["etag"]
    assert client.get("/api/export", params={"format": "json"}, headers={"If-None-Match": etag}).status_code == 304
    assert client.get("/api/export", params={"format": "csv"}).headers["etag"] != etag
    client.app.state.store.put_results([solved[0]])
    assert client.get("/api/export", params={"format": "json"}, headers={"If-None-Match": etag}).status_code == 200


def test_exports_beyond_the_cap_wait_then_get_503(client, monkeypatch):
    import asyncio

    from bsb_explorer.api import routes_bsb

    monkeypatch.setattr(routes_bsb, "EXPORT_WAIT_S", 0.05)
    client.app.state.exports = asyncio.Semaphore(0)  # every slot taken
    busy = client.get("/api/export")
    assert busy.status_code == 503 and busy.headers["retry-after"]
    client.app.state.exports = asyncio.Semaphore(1)
    assert client.get("/api/export").status_code == 200
    assert client.get("/api/export").status_code == 200  # the slot came back


def test_head_of_an_export_reads_no_rows_and_takes_no_slot(client, monkeypatch):
    import asyncio

    get = client.get("/api/export", params={"format": "csv"})
    monkeypatch.setattr(client.app.state.store, "export_batches", lambda *a: pytest.fail("HEAD read the rows"))
    client.app.state.exports = asyncio.Semaphore(0)  # every slot taken: a GET would wait for one
    head = client.head("/api/export", params={"format": "csv"})
    assert head.status_code == 200 and head.content == b""
    keep = ("etag", "content-type", "content-disposition", "cache-control")
    assert {k: head.headers[k] for k in keep} == {k: get.headers[k] for k in keep}
    assert "content-length" not in head.headers


def test_submit_dedupe_and_stored_answer(client):
    body = {"model": "reduced", "condition": {**CURVE, "mass": 0.25}}
    first = client.post("/api/solves", json=body)
    second = client.post("/api/solves", json=body)
    assert first.status_code == second.status_code == 202
    assert first.json()["id"] == second.json()["id"] and first.json()["state"] == "queued"
    job = client.get(f"/api/solves/{first.json()['id']}").json()
    assert job["condition"]["mass"] == 0.25 and job["sweep"] is False and job["result"] is None
    secret = first.json()["owner_secret"]
    assert secret and second.json()["owner_secret"] is None  # the second POST is not its owner
    mine = client.get("/api/solves", headers={"X-Owner-Secret": secret}).json()["jobs"]
    assert [j["id"] for j in mine] == [first.json()["id"]] and "owner_secret" not in mine[0]
    assert client.get("/api/solves").json()["jobs"] == []  # no secret, no one's jobs

    stored = client.post("/api/solves", json={"model": "reduced", "condition": {**CURVE, "mass": 0.5}})
    assert stored.status_code == 200 and stored.json()["id"] is None and stored.json()["result"]["velocity"]
    swept = client.post("/api/solves", json={"model": "reduced", "sweep": True, "condition": CURVE})
    assert swept.status_code == 200 and swept.json()["result"]["summary"] == SUMMARY
    sweep = client.post("/api/solves", json={"model": "reduced", "sweep": True, "condition": {**CURVE, "bos_scale": 2}})
    assert sweep.status_code == 202 and sweep.json()["sweep"] is True


def test_cancel_a_queued_or_running_job_with_its_owner_secret(client):
    job = client.post("/api/solves", json={"model": "reduced", "condition": {"mass": 2.0}}).json()
    owner = {"X-Owner-Secret": job["owner_secret"]}
    assert client.delete(f"/api/solves/{job['id']}").status_code == 403
    assert client.delete(f"/api/solves/{job['id']}", headers={"X-Owner-Secret": "x" * 32}).status_code == 403
    cancelled = client.delete(f"/api/solves/{job['id']}", headers=owner)
    assert cancelled.status_code == 200 and cancelled.json()["state"] == "cancelled"
    assert client.delete(f"/api/solves/{job['id']}", headers=owner).status_code == 409  # cancelled already
    # The same secret sent with a POST owns that job too.
    running = client.post("/api/solves", json={"model": "reduced", "condition": {"mass": 2.5}}, headers=owner).json()
    assert running["owner_secret"] == job["owner_secret"]
    client.app.state.store.claim_job("test")
    assert client.delete(f"/api/solves/{running['id']}", headers=owner).json()["state"] == "cancelled"
    assert client.delete("/api/solves/999", headers=owner).status_code == 404
    assert client.delete("/api/solves/1", headers={"X-Owner-Secret": "short"}).status_code == 422


def test_a_failure_is_remembered_until_forced(client):
    body = {"model": "reduced", "condition": {"mass": 3.0}}
    job = client.post("/api/solves", json=body).json()
    store = client.app.state.store
    store.claim_job("test")
    store.finish_job(job["id"], "failed", "exceeded the wall-time limit of 30 s")
    again = client.post("/api/solves", json=body)
    assert again.status_code == 200 and again.json()["id"] == job["id"] and again.json()["state"] == "failed"
    assert "wall-time" in again.json()["error"]
    forced = client.post("/api/solves", json={**body, "force": True})
    assert forced.status_code == 202 and forced.json()["id"] != job["id"] and forced.json()["state"] == "queued"
    assert client.post("/api/solves", json=body).json()["id"] == forced.json()["id"]  # the live re-run
    assert client.post("/api/solves", json={**body, "force": "yes"}).status_code == 422


def test_per_client_cap_on_queued_jobs(tmp_path):
    with make_client(tmp_path, max_queued_per_client=2) as c:
        codes = [c.post("/api/solves", json={"model": "reduced", "condition": {"mass": m}}).status_code
                 for m in (0.1, 0.2, 0.3)]
        assert codes == [202, 202, 429]
        assert c.post("/api/solves", json={"model": "reduced", "condition": {"mass": 0.1}}).status_code == 202


def test_writes_need_the_token_when_one_is_set(tmp_path):
    with make_client(tmp_path, token="s3cret") as c:
        body = {"model": "reduced", "condition": {"mass": 0.1}}
        assert c.post("/api/solves", json=body).status_code == 401
        assert c.post("/api/solves", json=body, headers={"Authorization": "Bearer wrong"}).status_code == 401
        assert c.delete("/api/solves/1").status_code == 401
        operator = {"Authorization": "Bearer s3cret"}
        ok = c.post("/api/solves", json=body, headers=operator)
        assert ok.status_code == 202
        assert c.get(f"/api/solves/{ok.json()['id']}").status_code == 200  # reads stay open
        # The server's token sees and cancels every job, with no owner secret.
        assert [j["id"] for j in c.get("/api/solves", headers=operator).json()["jobs"]] == [ok.json()["id"]]
        assert c.delete(f"/api/solves/{ok.json()['id']}", headers=operator).status_code == 200


@pytest.mark.parametrize("params, field", [
    ({"torque_scale": "nan"}, "torque_scale"),
    ({"torque_scale": "inf"}, "torque_scale"),
    ({"bos_scale": "-1"}, "bos_scale"),
    ({"bos_scale": "3.5"}, "bos_scale"),
    ({"direction": "up"}, "direction"),
    ({"model": "humanoid"}, "model"),
    ({"colour": "red"}, "colour"),
])
def test_bad_curve_queries_are_422_naming_the_field(client, params, field):
    r = client.get("/api/bsb/curve", params=params)
    assert r.status_code == 422
    assert field in [e["loc"][-1] for e in r.json()["detail"]]


@pytest.mark.parametrize("body, field", [
    ({"model": "reduced", "condition": {"mass": -0.1}}, "mass"),
    ({"model": "reduced", "condition": {"mass": 11}}, "mass"),
    ({"model": "reduced", "condition": {"mass": "NaN"}}, "mass"),
    ({"model": "reduced", "condition": {"mass": 1, "colour": "red"}}, "colour"),
    ({"model": "reduced", "sweep": True, "condition": {"mass": 1}}, "mass"),
    ({"model": "reduced", "condition": {"mass": 1}, "priority": 0}, "priority"),
    ({"model": "op3", "condition": {"hip_height": 0.5}}, "hip_height"),
    ({"model": "lifting", "condition": {"task": "throw"}}, "task"),
])
def test_bad_bodies_are_422_naming_the_field_and_write_nothing(client, body, field):
    r = client.post("/api/solves", json=body)
    assert r.status_code == 422
    assert field in [e["loc"][-1] for e in r.json()["detail"]]
    assert jobs_written(client) == 0


@pytest.mark.parametrize("text, field", [
    ('{"model": "reduced", "condition": {"torque_scale": 1e400}}', "torque_scale"),
    ('{"model": "reduced", "condition": {"mass": NaN}}', "mass"),
    ('{"model": "reduced", "condition": {"mass": -Infinity}}', "mass"),
    ('{"model": "reduced", "condition": {"mass": [-18446744073709546496]}}', "mass"),
])
def test_non_finite_json_numbers_are_422(client, text, field):
    r = client.post("/api/solves", content=text, headers={"Content-Type": "application/json"})
    assert r.status_code == 422 and field in r.text
    assert jobs_written(client) == 0


@pytest.mark.parametrize("body", [{"condition": {"mass": 1}}, {"model": "humanoid", "condition": {}}, [], "x"])
def test_a_missing_or_unknown_model_is_422_naming_model(client, body):
    r = client.post("/api/solves", json=body)
    assert r.status_code == 422 and "model" in r.text
    assert jobs_written(client) == 0


def test_page_and_plotly_are_served(client):
    js = client.get("/static/plotly.min.js")
    assert js.status_code == 200 and "javascript" in js.headers["content-type"] and len(js.content) > 1e6
    assert client.get("/openapi.json").status_code == 200
    page = client.get("/")
    assert page.status_code == 200 and "viewer_frame" in page.text
    # Asks the browser to run the page apart from the 3D view's origin (see api.app.PageFiles).
    assert page.headers["origin-agent-cluster"] == "?1"
    # Its entry module, which the browser runs only when it is served as JavaScript.
    entry = client.get("/main.js")
    assert entry.status_code == 200 and entry.headers["content-type"].startswith("text/javascript")


def test_every_operation_has_a_written_summary_and_every_body_an_example(client):
    paths = client.get("/openapi.json").json()["paths"]
    assert len(paths) >= 15
    for path, operations in paths.items():
        for method, op in operations.items():
            # FastAPI's own summary is the handler's name (the operationId's start) in title case
            assert path.startswith("/api"), path
            generated = op["operationId"].split("_api")[0].replace("_", " ").title()
            assert op.get("summary") and op["summary"] != generated, (method, path)
            assert op.get("description"), (method, path)
            if "requestBody" in op:
                examples = op["requestBody"]["content"]["application/json"]["examples"]
                assert examples and all(e["value"] for e in examples.values()), (method, path)
