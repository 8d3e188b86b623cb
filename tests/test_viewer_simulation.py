"""The 3D view of a simulated run: the simulated motion with its plan as a ghost and the push's arrow,
and the route that shows a stored run."""

import dataclasses
import warnings

import numpy as np
import pytest

with warnings.catch_warnings():  # starlette's TestClient warns about its httpx dependency
    warnings.simplefilter("ignore")
    from fastapi.testclient import TestClient

from bsb_explorer import engine, viewer
from bsb_explorer.api.app import create_app
from bsb_explorer.conditions import ReducedCondition
from bsb_explorer.models.reduced import ReducedMechanism
from bsb_explorer.simulation import cases
from bsb_explorer.store import Store

CONDITION = ReducedCondition(torque_scale=1.0, bos_scale=1.0, mass=0.5)
KEY = "viewKeyForTests0123"


@pytest.fixture(scope="module")
def result():
    return engine.solve(CONDITION)


@pytest.fixture(scope="module")
def fall():
    return cases.simulate_reduced(CONDITION, 1.3)


def test_simulated_links_keep_their_lengths_on_the_moving_support(result, fall):
    anim = viewer.animation_from_simulation(result, fall)
    mech = ReducedMechanism()
    assert anim.n_frames == len(fall["t"])
    joint1, m1, m2 = (anim.body(n).position for n in ("joint1", "m1", "m2"))
    assert np.allclose(np.linalg.norm(m1 - joint1, axis=1), mech.l1, atol=1e-6)
    assert np.allclose(np.linalg.norm(m2 - m1, axis=1), mech.l2, atol=1e-6)
    # the support tips with the simulation: its pose is the simulated root's, not the plan's fixed one
    base = np.asarray(fall["q"])[:, :3]
    assert np.allclose(anim.body("support").position[:, [0, 2]], base[:, :2] + [0.0, 0.003], atol=0.01)
    assert np.allclose(anim.body("com").position[:, [0, 2]], fall["com"])


def test_the_plan_is_a_ghost_on_the_same_clock_and_the_push_an_arrow(result, fall):
    anim = viewer.animation_from_simulation(result, fall)
    ghost = anim.body("ghost/m2")
    assert ghost.opacity == viewer.GHOST_OPACITY < 1 and anim.body("m2").opacity == 1.0
    plan = viewer.animation_from_result(result)
    # after the plan ends the ghost holds its last frame
    assert np.allclose(ghost.position[-1], plan.body("m2").position[-1])
    # the push: from the CoM at the push, along the simulated push's velocity
    assert np.allclose(anim.push[0], anim.body("com").position[0])
    assert np.linalg.norm(anim.push[1] - anim.push[0]) == pytest.approx(viewer.PUSH_SCALE * fall["initial_velocity"])
    assert "1.3 x BSB" in anim.title and fall["outcome"] in anim.title


def test_a_fall_is_framed_on_its_first_second(result, fall):
    """The camera frames the robot over the first PUSHED_FRAMED_S after the push, not the whole fall
    (which travels off and would leave the robot small at the start)."""
    anim = viewer.animation_from_simulation(result, fall)
    assert anim.t[-1] > 2 * viewer.PUSHED_FRAMED_S
    first = anim.t <= anim.t[0] + viewer.PUSHED_FRAMED_S
    cut = dataclasses.replace(anim, t=anim.t[first], bodies=tuple(dataclasses.replace(b, position=b.position[first])
                                                 for b in anim.bodies))
    whole = dataclasses.replace(anim, push=None)  # no push: the whole motion is framed
    position, look_at = anim.camera()
    assert np.allclose(position, cut.camera()[0]) and np.allclose(look_at, cut.camera()[1])
    assert np.linalg.norm(position - look_at) < np.linalg.norm(np.subtract(*whole.camera()))


def test_the_simulated_com_path_is_drawn_beside_the_planned_one(result, fall):
    anim = viewer.animation_from_simulation(result, fall)
    paths = {name: points for name, points, _ in anim.paths}
    assert np.allclose(paths["com/simulated"][:, [0, 2]], fall["com"])
    plan = viewer.animation_from_result(result)
    assert np.allclose(paths["com/planned"], plan.body("com").position)
    # pushed past the BSB the robot leaves the plan: the paths part
    assert np.abs(paths["com/simulated"][-1] - paths["com/planned"][-1]).max() > 0.01


class RecordingViewer:
    """Stands in for the viser viewer in the route test: records what it was asked to show."""

    url, port, token = "http://127.0.0.1:9", 9, None

    def __init__(self) -> None:
        self.shown: dict[str | None, dict] = {}

    def show_simulation(self, result: dict, run: dict, view: str | None = None) -> None:
        self.shown[view] = {"model": result["model"], "condition": result["condition"],
                            "simulation": {"outcome": run["outcome"]}}

    def selected_for(self, view: str | None) -> dict | None:
        return self.shown.get(view)


def test_the_route_shows_a_stored_run_and_names_what_is_missing(tmp_path, result, fall):
    store = Store(tmp_path / "v.sqlite")
    store.put_results([result])
    rec = RecordingViewer()
    body = {"model": "reduced", "condition": CONDITION.key(), "velocity_scale": 1.3, "variant": "ideal"}
    body["condition"].pop("model")
    with TestClient(create_app(tmp_path / "v.sqlite", workers=0, viewer=rec), base_url="http://127.0.0.1") as client:
        missing = client.post("/api/viewer/simulation", params={"view": KEY}, json=body)
        assert missing.status_code == 404 and "POST /api/simulations" in missing.json()["hint"]
        client.app.state.store.put_simulation_run(fall)
        shown = client.post("/api/viewer/simulation", params={"view": KEY}, json=body)
        assert shown.status_code == 200, shown.text
        assert shown.json()["selected"]["simulation"]["outcome"] == fall["outcome"]
        bad = client.post("/api/viewer/simulation", json={**body, "velocity_scale": -1})
        assert bad.status_code == 422 and "velocity_scale" in str(bad.json()["detail"])
