"""A problem family registered from outside the package (tests/pendulum_family.py) is solved through the
engine and through the job queue's worker processes, and stored and read back like the built-in ones."""

import dataclasses
import importlib

import orjson
import pytest

from bsb_explorer import engine, registry
from bsb_explorer.conditions import stable_hash
from bsb_explorer.jobs import JobQueue, LocalExecutor
from bsb_explorer.precompute import precompute
from bsb_explorer.store import Store


@pytest.fixture
def pendulum():
    """The family's module, registered for one test only (imported here, not at collection, so no
    other test file sees a fourth family)."""
    module = importlib.import_module("pendulum_family")
    registry.register(module.FAMILY)  # the import registered it once; an earlier test removed it again
    yield module
    registry.unregister(module.FAMILY.name)


def condition(pendulum):
    return pendulum.PendulumCondition(com_height=0.3, half_sole=0.05, mass=0.2, direction="backward")


def test_the_engine_solves_a_registered_family(pendulum):
    push = condition(pendulum)
    result = engine.solve(push)
    assert result["success"]
    assert result["velocity"] == pytest.approx(-pendulum.capture_bound(push), rel=1e-6)
    assert result["settings_hash"] == stable_hash(pendulum.settings()) == engine.settings_hash("pendulum")
    assert result["condition"] == push.key()


def test_the_queue_solves_and_stores_a_registered_family(pendulum, tmp_path):
    store = Store(tmp_path / "family.sqlite")  # after registration: the family's parameters get columns
    queue = JobQueue(store, poll_s=0.05)
    push = condition(pendulum)
    job, created = queue.submit_solve(push)
    assert created and job["payload"]["family"] == "pendulum_family"
    queue.start(LocalExecutor(1))  # a fresh process that has to import the family to know it
    try:
        (done,) = queue.wait([job["id"]], timeout_s=120)
    finally:
        queue.stop()
    assert done["state"] == "done", done["error"]
    stored = store.get_result(push)
    assert stored["velocity"] == pytest.approx(-pendulum.capture_bound(push), rel=1e-6)
    points = store.points("pendulum", {"com_height": 0.3}, order_by="mass", axes=("mass", "half_sole"))
    assert [(p["mass"], p["half_sole"]) for p in points] == [(0.2, 0.05)]
    store.close()


def test_an_unregistered_family_is_unknown_everywhere(pendulum, tmp_path):
    push = condition(pendulum)
    registry.unregister("pendulum")
    with pytest.raises(registry.UnknownFamily):
        engine.solve(push)
    store = Store(tmp_path / "none.sqlite")
    assert not store.available("pendulum")
    store.close()


def test_precompute_builds_a_registered_familys_suite_through_the_queue(pendulum, tmp_path):
    family = registry.register(dataclasses.replace(pendulum.FAMILY, points=(
        {"com_height": 0.3, "half_sole": 0.05}, {"com_height": 0.5, "half_sole": 0.05})))
    manifest = precompute(tmp_path / "built.sqlite", suite=family.name, workers=1, progress=False)
    assert manifest["counts"]["results"] == {"pendulum": 2} and manifest["failed"] == []
    assert manifest["pendulum"] == list(family.points)
    store = Store(tmp_path / "built.sqlite", readonly=True)
    assert store.jobs() == []  # shipped without its queue
    tall = store.get_result(family.parse({"com_height": 0.5, "half_sole": 0.05}))
    assert tall["velocity"] == pytest.approx(pendulum.capture_bound(family.parse(tall["condition"])), rel=1e-6)
    store.close()


def test_precompute_describe_solves_nothing_and_lists_what_is_not_stored(pendulum, tmp_path):
    points = ({"com_height": 0.3, "half_sole": 0.05}, {"com_height": 0.5, "half_sole": 0.05})
    family = registry.register(dataclasses.replace(pendulum.FAMILY, points=points))
    db = tmp_path / "built.sqlite"
    store = Store(db)
    store.put_results([engine.solve(family.parse(points[0]))])
    store.close()
    simulated = {"counts": {}, "built": "earlier", "last_build": {"conditions": 3}}
    (tmp_path / "MANIFEST.json").write_bytes(orjson.dumps({"simulations": simulated}))
    manifest = precompute(db, suite=family.name, progress=False, describe=True)
    assert manifest["simulations"] == simulated  # a BSB build keeps what a simulation build recorded
    assert manifest["counts"]["results"] == {"pendulum": 1}
    assert manifest["failed"] == [{"condition": family.parse(points[1]).key(), "error": "not stored"}]
    assert orjson.loads((tmp_path / "MANIFEST.json").read_bytes())["failed"] == manifest["failed"]
