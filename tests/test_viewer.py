"""The 3D view: results -> per-frame transforms (pure), the viser player, and the viewer routes."""

import socket
import time

import numpy as np
import pinocchio as pin
import pytest
from fastapi.testclient import TestClient

from bsb_explorer import engine, viewer
from bsb_explorer.api.app import create_app
from bsb_explorer.conditions import ReducedCondition
from bsb_explorer.models import op3, op3_pose
from bsb_explorer.models.reduced import ReducedMechanism
from bsb_explorer.store import Store


@pytest.fixture(scope="module")
def reduced_result(reduced):
    """A real reduced-model BSB point with its trajectory (the session's solver is reused)."""
    return engine.solve(ReducedCondition(torque_scale=1.0, bos_scale=1.5, mass=0.6))


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_reduced_links_keep_their_lengths_and_the_com_follows_the_trajectory(reduced_result):
    anim = viewer.animation_from_result(reduced_result)
    mech = ReducedMechanism()
    traj = reduced_result["trajectory"]
    assert anim.n_frames == len(traj["t"]) > 10
    joint1, m1, m2 = (anim.body(n).position for n in ("joint1", "m1", "m2"))
    assert np.allclose(np.linalg.norm(m1 - joint1, axis=1), mech.l1)
    assert np.allclose(np.linalg.norm(m2 - m1, axis=1), mech.l2)
    # Everything moves in the sagittal plane: the scene's x-z plane.
    assert np.allclose(m2[:, 1], 0.0)
    com = np.asarray(traj["com"])
    assert np.allclose(anim.body("com").position[:, [0, 2]], com)
    # The point masses' own CoM is the stored total CoM (object at the end of link 2).
    mass = reduced_result["condition"]["mass"]
    own = (mech.m1 * m1 + (mech.m2 + mass) * m2) / (mech.m1 + mech.m2 + mass)
    assert np.allclose(own[:, [0, 2]], com, atol=1e-9)


def test_reduced_cylinders_point_from_joint_to_mass(reduced_result):
    anim = viewer.animation_from_result(reduced_result)
    link = anim.body("link2")
    z_axis = np.array([0.0, 0.0, 1.0])
    for i in (0, anim.n_frames // 2, anim.n_frames - 1):
        w, x, y, z = link.wxyz[i]
        rot = pin.Quaternion(w, x, y, z).toRotationMatrix()
        direction = anim.body("m2").position[i] - anim.body("m1").position[i]
        assert np.allclose(rot @ z_axis, direction / np.linalg.norm(direction), atol=1e-9)
        assert np.allclose(link.position[i], (anim.body("m1").position[i] + anim.body("m2").position[i]) / 2)


def test_reduced_contact_markers_base_of_support_and_static_bodies(reduced_result):
    anim = viewer.animation_from_result(reduced_result)
    contact = reduced_result["trajectory"]["contacts"][0]
    cop = anim.body("cop/0").position
    assert np.allclose(cop[:, 0], contact["cop"])
    force = np.asarray(contact["force"])
    assert anim.arrows.shape == (anim.n_frames, 1, 2, 3)
    assert np.allclose(anim.arrows[:, 0, 1, [0, 2]] - anim.arrows[:, 0, 0, [0, 2]], viewer.FORCE_SCALE * force)
    half = 0.5 * 1.5 * ReducedMechanism().bos_ref
    assert np.allclose(anim.bos[:, 0], [-half, half])
    assert anim.body("support").static and not anim.body("m2").static
    assert anim.body("object").size[0] > 0


def test_frame_at_loops_or_holds_the_end():
    t = np.linspace(0.0, 0.8, 9)
    anim = viewer.Animation("x", t, (), np.zeros((9, 0, 2, 3)), np.zeros((2, 3)))
    assert viewer.frame_at(anim, 0.0) == 0
    assert viewer.frame_at(anim, 0.25) == 2
    assert viewer.frame_at(anim, 0.8 + 0.25) == 2  # wrapped
    assert viewer.frame_at(anim, 5.0, loop=False) == 8


def test_the_soles_of_a_solved_pose_lie_flat_where_the_stance_puts_them():
    """The viewer's kinematics (names -> Pinocchio coordinates) checked against the NLP's stance: an
    initial pose of the sweep puts both soles flat on the ground at X = 0 and X = sl."""
    urdf = op3.planar_urdf("paper")
    step = 0.5 * op3.FOOT_LENGTH
    pose = op3_pose.initial_pose(0.15, step, 0.6)
    poses = viewer.frame_poses(op3.load_model(urdf), pose["joint_names"], np.asarray([pose["q"]]))
    for side, x in zip(op3_pose.STANCE_ORDER, op3_pose.sole_positions(step)):
        sole = poses[op3.SOLE_FRAMES[side]]
        assert np.allclose(sole.translation()[0], [x, sole.translation()[0][1], 0.0], atol=1e-9), side
        assert np.allclose(sole.rotation().as_matrix()[0], np.eye(3), atol=1e-9), side  # flat
    visuals = viewer.urdf_visuals(urdf)
    assert {v.shape for v in visuals} <= {"box", "cylinder", "sphere"} and len(visuals) >= 9


def _op3_result(mass: float, step: float) -> dict:
    """An OP3 result in the contract's shape with a made-up motion: the viewer needs no solver."""
    n = 5
    q = np.zeros((n, len(op3.JOINT_NAMES)))
    q[:, op3.JOINT_NAMES.index("base_z")] = 0.28
    q[:, op3.JOINT_NAMES.index("base_pitch")] = np.linspace(0.0, 0.2, n)
    contacts = [{"frame": op3.FOOT_LINKS[side], "force": [[1.0, 15.0]] * n, "cop": [0.01 * k] * n}
                for k, side in enumerate(("r", "l"))]
    return {"model": "op3", "condition": {"model": "op3", "mass": mass, "hip_height": 0.19, "step_length": step,
                                          "direction": "forward", "masses": "paper"},
            "velocity": 0.4, "trajectory": {"joint_names": list(op3.JOINT_NAMES), "t": np.linspace(0, 1, n).tolist(),
                                            "q": q.tolist(), "com": [[0.0, 0.25]] * n, "contacts": contacts}}


def test_op3_object_sits_between_the_hands_and_cops_on_their_soles():
    urdf = op3.planar_urdf("paper")
    result = _op3_result(0.6, 0.0)
    anim = viewer.animation_from_result(result, urdf)
    names = list(op3.JOINT_NAMES)
    poses = viewer.frame_poses(op3.load_model(urdf), names, np.asarray(result["trajectory"]["q"]))
    hands = np.mean([poses[h].translation() for h in op3.HAND_FRAMES], axis=0)
    assert np.allclose(anim.body("object").position, hands)
    for k, side in enumerate(("r", "l")):
        sole = poses[op3.SOLE_FRAMES[side]].translation()
        assert np.allclose(anim.body(f"cop/{k}").position[:, 0], sole[:, 0] + 0.01 * k)
    assert np.allclose(anim.bos[:, 0], [op3.SOLE_HEEL, op3.SOLE_TOE])
    with pytest.raises(ValueError):
        viewer.animation_from_result(result)  # an OP3 result needs the URDF


def test_a_released_object_is_hidden_after_the_release():
    result = _op3_result(0.6, 0.0) | {"model": "lifting"}
    result["condition"] = {"model": "lifting", "task": "release", "mass": 0.6, "constraint": "bsb"}
    result["trajectory"]["object_mass"] = [0.6, 0.6, 0.6, 0.0, 0.0]
    anim = viewer.animation_from_result(result, op3.planar_urdf("paper"))
    assert anim.body("object").visible.tolist() == [True, True, True, False, False]
    assert not anim.body("object").static


def test_unloaded_op3_draws_no_object():
    anim = viewer.animation_from_result(_op3_result(0.0, 0.0635), op3.planar_urdf("paper"))
    with pytest.raises(KeyError):
        anim.body("object")
    assert anim.bos[1, 0] == pytest.approx(0.0635 + op3.SOLE_TOE)


def test_viewer_plays_a_selected_motion_and_loops(reduced_result):
    v = viewer.Viewer(port=free_port())
    try:
        assert v.selected is None
        anim = v.show(reduced_result)
        assert v.selected == {"model": "reduced", "condition": reduced_result["condition"]}
        assert set(v._handles) >= {b.name for b in anim.bodies}
        start = v._clock
        time.sleep(0.3)
        assert v._clock != start  # the player thread advances while playing
        v._playing.value = False
        paused = v._clock
        time.sleep(0.2)
        assert v._clock == paused
        # Without looping the motion stops on its last frame.
        v._loop.value = False
        v._clock = 10.0
        v._playing.value = True
        time.sleep(0.3)
        assert not v._playing.value and v._clock == pytest.approx(anim.t[-1] - anim.t[0])
        assert v._handles["m2"].position == pytest.approx(anim.body("m2").position[-1])
    finally:
        v.close()


class RecordingViewer:
    """Stands in for the viser viewer in route tests: records what it was asked to show."""

    url, port = "http://127.0.0.1:9", 9

    def __init__(self) -> None:
        self.selected = None
        self.shown: list[dict] = []

    def show(self, result: dict) -> None:
        self.shown.append(result)
        self.selected = {"model": result["model"], "condition": result["condition"]}


@pytest.fixture()
def stored_db(tmp_path, reduced_result):
    path = tmp_path / "viewer.sqlite"
    store = Store(path)
    store.put_results([reduced_result])
    store.close()
    return path


def test_viewer_routes_select_a_stored_motion(stored_db, reduced_result):
    rec = RecordingViewer()
    with TestClient(create_app(stored_db, workers=0, viewer=rec), base_url="http://127.0.0.1") as client:
        assert client.get("/api/viewer").json() == {"url": rec.url, "port": 9, "selected": None}
        body = {"model": "reduced", "condition": {"torque_scale": 1.0, "bos_scale": 1.5, "mass": 0.6}}
        r = client.post("/api/viewer/select", json=body)
        assert r.status_code == 200, r.text
        assert r.json()["selected"]["condition"]["mass"] == 0.6
        assert np.allclose(rec.shown[0]["trajectory"]["t"], reduced_result["trajectory"]["t"])  # stored rounded
        missing = client.post("/api/viewer/select", json={**body, "condition": {**body["condition"], "mass": 0.65}})
        assert missing.status_code == 404 and missing.json()["hint"] == "POST /api/solves"
        bad = client.post("/api/viewer/select", json={**body, "condition": {"masss": 1}})
        assert bad.status_code == 422 and "masss" in str(bad.json()["detail"])


def test_viewer_routes_without_a_viewer_answer_404(stored_db):
    with TestClient(create_app(stored_db, workers=0), base_url="http://127.0.0.1") as client:
        assert client.get("/api/viewer").status_code == 404
        body = {"model": "reduced", "condition": {"torque_scale": 1.0, "bos_scale": 1.5, "mass": 0.6}}
        assert client.post("/api/viewer/select", json=body).status_code == 404
