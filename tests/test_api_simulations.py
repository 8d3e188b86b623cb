"""REST routes of the MuJoCo simulations: stored validation rows, stored runs, queued runs, bad input."""

import warnings

import pytest

with warnings.catch_warnings():  # starlette's TestClient warns about its httpx dependency
    warnings.simplefilter("ignore")
    from fastapi.testclient import TestClient

from bsb_explorer.api.app import create_app
from bsb_explorer.conditions import ReducedCondition
from bsb_explorer.simulation import cases, validate

CONDITION = {"torque_scale": 1.0, "bos_scale": 1.0, "mass": 0.5, "direction": "forward"}


@pytest.fixture
def client(tmp_path):
    with TestClient(create_app(tmp_path / "bsb.sqlite", workers=0), base_url="http://127.0.0.1") as c:
        yield c


@pytest.fixture(scope="module")
def run():
    """A real push above the BSB (1.2 x), simulated as a queued job would."""
    return cases.simulation_task({"condition": {"model": "reduced", **CONDITION}, "velocity_scale": 1.2,
                                  "variant": "ideal"})


def test_validation_rows_are_served_by_model_and_variant(client):
    assert client.get("/api/simulations", params={"model": "reduced"}).json() == {"model": "reduced", "rows": []}
    row = validate.largest_balancing(lambda k: {"balanced": k <= 1.0, "outcome": "balanced" if k <= 1.0 else "fell",
                                                "recovered": k <= 1.0, "reference": "boundary", "foot_tilt_max": 0.0,
                                                "contact_changes": 0, "settle_time": None, "initial_velocity": k,
                                                "bsb_velocity": 1.0})
    client.app.state.store.put_simulations([{"condition": {"model": "reduced", **CONDITION}, "variant": "ideal",
                                             **row}])
    rows = client.get("/api/simulations", params={"model": "reduced", "variant": "ideal"}).json()["rows"]
    assert len(rows) == 1 and rows[0]["limit"] == row["limit"] and rows[0]["mass"] == 0.5
    assert [p["k"] for p in rows[0]["pushes"]][: len(validate.K_GRID)] == list(validate.K_GRID)
    assert client.get("/api/simulations", params={"model": "reduced", "variant": "servo"}).json()["rows"] == []


def test_a_stored_run_is_answered_at_once_and_a_new_one_is_queued(client, run):
    assert run["outcome"] != "balanced" and run["t"] and len(run["q"]) == len(run["t"])
    client.app.state.store.put_simulation_run(run)
    body = {"model": "reduced", "condition": CONDITION, "velocity_scale": 1.2, "variant": "ideal"}
    stored = client.post("/api/simulations", json=body)
    assert stored.status_code == 200 and stored.json()["result"]["outcome"] == run["outcome"]
    assert stored.json()["result"]["com"][0] == pytest.approx(run["com"][0], rel=1e-3)
    queued = client.post("/api/simulations", json={**body, "variant": "servo"})
    assert queued.status_code == 202 and queued.json()["state"] == "queued" and queued.json()["owner_secret"]
    again = client.post("/api/simulations", json={**body, "variant": "servo"})
    assert again.json()["id"] == queued.json()["id"]  # the same run asked twice is one job
    assert client.get(f"/api/solves/{queued.json()['id']}").json()["state"] == "queued"


@pytest.mark.parametrize("body,field", [
    ({"model": "reduced", "condition": CONDITION, "variant": "ideal"}, "velocity_scale"),
    ({"model": "reduced", "condition": CONDITION, "velocity_scale": 5.0}, "velocity_scale"),
    ({"model": "reduced", "condition": CONDITION, "velocity_scale": 1.0, "variant": "soft"}, "variant"),
    ({"model": "lifting", "condition": {"task": "hold"}, "velocity_scale": 0.5}, "velocity_scale"),
    ({"model": "reduced", "condition": {**CONDITION, "mass": -1}, "velocity_scale": 1.0}, "mass"),
])
def test_bad_simulation_requests_are_422_naming_the_field(client, body, field):
    response = client.post("/api/simulations", json=body)
    assert response.status_code == 422
    assert any(field in map(str, e["loc"]) for e in response.json()["detail"]), response.json()


def test_bad_model_query_is_422(client):
    response = client.get("/api/simulations", params={"model": "walker"})
    assert response.status_code == 422 and "model" in str(response.json()["detail"])


def test_the_run_key_tells_pushes_and_variants_apart(tmp_path):
    from bsb_explorer.store import Store

    store = Store(tmp_path / "s.sqlite")
    condition = ReducedCondition(**CONDITION)
    keys = {store.simulation_run_key(condition, k, v) for k in (0.9, 1.2) for v in ("ideal", "servo")}
    assert len(keys) == 4 and store.simulation_run(condition, 0.9, "ideal") is None
