"""The 3D view: results -> per-frame transforms (pure), the viser player, and the viewer routes."""

import shutil
import socket
import threading
import time

import msgspec
import numpy as np
import pinocchio as pin
import pytest
from fastapi.testclient import TestClient

from bsb_explorer import engine, paths, viewer
from bsb_explorer.api.app import create_app
from bsb_explorer.conditions import LiftingCondition, ReducedCondition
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
                                          "direction": "forward", "description": "paper"},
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


def test_the_push_arrow_starts_at_the_onset_com_along_the_bsb(reduced_result):
    anim = viewer.animation_from_result(reduced_result)
    com0 = anim.body("com").position[0]
    start, end = anim.push
    np.testing.assert_allclose(start, com0)
    # Forward (+x in the scene), as long as PUSH_SCALE per m/s of the stored BSB, level.
    np.testing.assert_allclose(end - start, [viewer.PUSH_SCALE * reduced_result["velocity"], 0.0, 0.0], atol=1e-12)
    # A motion without a BSB velocity (a lifting task) draws none.
    assert viewer._push({"velocity": None}, com0) is None


@pytest.mark.parametrize("which", ["reduced", "op3"])
def test_the_camera_frames_the_robot_and_its_support(which, reduced_result):
    anim = (viewer.animation_from_result(reduced_result) if which == "reduced"
            else viewer.animation_from_result(_op3_result(0.6, 0.0635), op3.planar_urdf("paper")))
    position, look_at = anim.camera()
    points = np.concatenate([b.position for b in anim.bodies] + [anim.bos, anim.push])
    # Every body and the support lie inside the vertical field of view and a FRAME_ASPECT frame, with
    # the robot filling at least half the frame's height or width (it filled about a third before).
    forward = (look_at - position) / np.linalg.norm(look_at - position)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    rel = points - position
    depth = rel @ forward
    v = np.abs(rel @ up) / depth / np.tan(viewer.CAMERA_FOV / 2)
    h = np.abs(rel @ right) / depth / (np.tan(viewer.CAMERA_FOV / 2) * viewer.FRAME_ASPECT)
    assert depth.min() > 0 and v.max() <= 1.0 and h.max() <= 1.0
    assert max(v.max(), h.max()) >= 0.5


class ViserClient:
    """A bare websocket client of the viewer, as a page's frame connects it (ws://host:port/view/<key>);
    it drains what the server sends, so the server never waits on it."""

    def __init__(self, port: int, path: str, origin: str | None = None, host: str = "127.0.0.1") -> None:
        """`host` is the name the request's Host header gives; the socket always goes to loopback."""
        import viser
        from websockets.sync.client import connect

        self.conn = connect(f"ws://{host}:{port}{path}", sock=socket.create_connection(("127.0.0.1", port)),
                            subprotocols=[f"viser-v{viser.__version__}"], max_size=None, origin=origin)
        # viser counts a client as connected once it reports its camera, as a browser does at once.
        self.conn.send(msgspec.msgpack.encode({
            "type": "ViewerCameraMessage", "wxyz": (1.0, 0.0, 0.0, 0.0), "position": (0.0, -1.0, 0.3),
            "fov": 1.0, "near": 0.01, "far": 100.0, "image_height": 600, "image_width": 800,
            "look_at": (0.0, 0.0, 0.1), "up_direction": (0.0, 0.0, 1.0)}))
        self.closed = threading.Event()
        threading.Thread(target=self._drain, daemon=True).start()

    def _drain(self) -> None:
        try:
            while True:
                self.conn.recv()
        except Exception:
            self.closed.set()

    def close(self) -> None:
        self.conn.close()


def connected(v: viewer.Viewer, key: str | None, n: int = 1) -> list:
    deadline = time.monotonic() + 10
    while len(views := v.views(key)) < n:
        assert time.monotonic() < deadline, "the client did not connect"
        time.sleep(0.02)
    return views


KEY_A, KEY_B = "a" * 24, "b" * 24


def test_each_page_view_plays_its_own_selection_and_loops(reduced_result):
    v = viewer.Viewer(port=free_port())
    a, b = ViserClient(v.port, f"/view/{KEY_A}"), ViserClient(v.port, f"/view/{KEY_B}")
    try:
        (view_a,), (view_b,) = connected(v, KEY_A), connected(v, KEY_B)
        assert view_a.selected is None
        anim = v.show(reduced_result, view=KEY_A)
        assert view_a.selected == {"model": "reduced", "condition": reduced_result["condition"]}
        assert view_b.selected is None and v.selected_for(KEY_B) is None  # the other page's view is untouched
        assert set(view_a._handles) >= {b.name for b in anim.bodies} and not view_b._handles
        start = view_a._clock
        time.sleep(0.3)
        assert view_a._clock != start  # the player thread advances while playing
        v.show(reduced_result, view=KEY_B)
        view_a._playing.value = False  # one page pauses: the other plays on
        paused, other = view_a._clock, view_b._clock
        time.sleep(0.2)
        assert view_a._clock == paused and view_b._clock != other
        # Without looping the motion stops on its last frame.
        view_a._loop.value = False
        view_a._clock = 10.0
        view_a._playing.value = True
        time.sleep(0.3)
        assert not view_a._playing.value and view_a._clock == pytest.approx(anim.t[-1] - anim.t[0])
        assert view_a._handles["m2"].position == pytest.approx(anim.body("m2").position[-1])
        # A frame that connects later with a key (a reload) gets that key's motion at once.
        again = ViserClient(v.port, f"/view/{KEY_A}")
        assert connected(v, KEY_A, 2)[1].selected == view_a.selected
        again.close()
    finally:
        a.close()
        b.close()
        v.close()


def test_with_a_token_a_frame_without_it_is_refused(reduced_result):
    v = viewer.Viewer(port=free_port(), token="view-token-123")
    stranger = ViserClient(v.port, f"/view/{KEY_A}")
    page = ViserClient(v.port, f"/view/{KEY_B}?token=view-token-123")
    try:
        connected(v, KEY_B)
        assert stranger.closed.wait(10) and v.views(KEY_A) == []
        v.show(reduced_result, view=KEY_B)
        assert v.views(KEY_B)[0].selected is not None
    finally:
        stranger.close()
        page.close()
        v.close()


def test_a_page_of_another_host_name_is_refused(reduced_result):
    v = viewer.Viewer(port=free_port())
    page = ViserClient(v.port, f"/view/{KEY_A}", origin=f"http://127.0.0.1:{v.port}")
    elsewhere = ViserClient(v.port, f"/view/{KEY_B}", origin="http://evil.example")
    rebound = ViserClient(v.port, f"/view/{KEY_B}", host="rebind.attacker.example")
    try:
        connected(v, KEY_A)
        assert elsewhere.closed.wait(10) and rebound.closed.wait(10) and v.views(KEY_B) == []
        assert elsewhere.conn.close_code == rebound.conn.close_code == 4403
        v.show(reduced_result, view=KEY_A)
        assert v.views(KEY_A)[0].selected is not None
    finally:
        for client in (page, elsewhere, rebound):
            client.close()
        v.close()


class RecordingViewer:
    """Stands in for the viser viewer in route tests: records what it was asked to show."""

    url, port = "http://127.0.0.1:9", 9

    def __init__(self) -> None:
        self.views: dict[str | None, dict] = {}
        self.shown: list[dict] = []

    def show(self, result: dict, view: str | None = None) -> None:
        self.shown.append(result)
        self.views[view] = {"model": result["model"], "condition": result["condition"]}

    def selected_for(self, view: str | None) -> dict | None:
        return self.views.get(view)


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
        assert client.get("/api/viewer").json() == {"url": rec.url, "port": 9, "selected": None,
                                                    "token_required": False}
        body = {"model": "reduced", "condition": {"torque_scale": 1.0, "bos_scale": 1.5, "mass": 0.6}}
        r = client.post("/api/viewer/select", params={"view": KEY_A}, json=body)
        assert r.status_code == 200, r.text
        assert r.json()["selected"]["condition"]["mass"] == 0.6
        assert client.get("/api/viewer", params={"view": KEY_A}).json()["selected"]["condition"]["mass"] == 0.6
        assert client.get("/api/viewer", params={"view": KEY_B}).json()["selected"] is None
        assert client.get("/api/viewer", params={"view": "short"}).status_code == 422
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


def test_the_viewer_plays_any_reported_optimum_of_a_lifting_result(tmp_path):
    db = tmp_path / "shipped.sqlite"
    shutil.copy(paths.shipped_db(), db)
    condition = {"task": "hold", "mass": 0.6, "constraint": "cop-margin"}
    stored = Store(db, readonly=True).get_result(LiftingCondition(**condition))
    rec = RecordingViewer()
    with TestClient(create_app(db, workers=0, viewer=rec), base_url="http://127.0.0.1") as client:
        body = {"model": "lifting", "condition": condition}
        last = len(stored["optima"]) - 1
        r = client.post("/api/viewer/select", params={"view": KEY_A, "optimum": last}, json=body)
        assert r.status_code == 200, r.text
        assert rec.shown[-1]["trajectory"]["t"] == stored["optima"][last]["trajectory"]["t"]
        assert rec.shown[-1]["optimum"] == last
        bad = client.post("/api/viewer/select", params={"view": KEY_A, "optimum": last + 1}, json=body)
        assert bad.status_code == 422 and "optimum" in str(bad.json()["detail"])
