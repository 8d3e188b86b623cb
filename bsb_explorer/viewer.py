"""The 3D view: turns one stored BSB result into per-frame transforms and animates them in viser.

Two layers. `animation_from_result` is a pure function from a result dict (docs/CONTRACTS.md) to an
`Animation`: every drawn body with its world pose at every trajectory sample, plus contact-force
arrows and the base of support. `Viewer` owns a `viser.ViserServer` on its own port and only plays
animations: each connected browser has a view of its own (its scene nodes and its play / pause /
scrub controls), moved from one background thread, looping by default.

Scene frame: the URDF's (x forward, y left, z up). The results live in the paper's sagittal plane
(X forward, Y up), which maps to the scene's x-z plane through `plane_to_scene` (dynamics.plane's
conversion); OP3 link poses come from Pinocchio's forward kinematics of the model built from the URDF
(the solver's own), already in that frame; only the visuals' shapes are read from the URDF text.
"""

from __future__ import annotations

import asyncio
import re
import secrets
import threading
import time
import xml.etree.ElementTree as ET
from collections import OrderedDict
from collections.abc import Callable, Iterable
from dataclasses import dataclass, replace
from typing import Any, Literal
from urllib.parse import parse_qsl, urlsplit

import numpy as np
import viser
import viser.transforms as vtf
from viser import _messages as viser_messages

from . import registry
from .api.guard import LOOPBACK_NAMES, host_name
from .dynamics.plane import to_urdf
from .dynamics.reduced import point_positions
from .family import resolve
from .models.reduced import ReducedMechanism

# Arrow length per newton: the weight of the heaviest reduced condition (about 50 N) stays near 0.2 m,
# the height of the mechanism, so arrows read as forces without dwarfing the robot.
FORCE_SCALE = 0.004
# Sphere radius per cube root of kg, so a drawn mass's volume grows with the mass it stands for.
MASS_RADIUS = 0.022
# Push arrow length per m/s of the CoM velocity at the onset (the BSB): 0.5 m/s draws 0.15 m, about
# half the reduced mechanism's height.
PUSH_SCALE = 0.3
# The camera's vertical field of view (narrower than three.js' 75 degrees, which made the robot small
# and distorted), and the frame shape it frames for: a phone's frame is about 1.2 wide per 1 high.
CAMERA_FOV = float(np.radians(40.0))
FRAME_ASPECT = 1.2
FRAME_MARGIN = 1.3  # room around the robot and its support, as a factor of their extent
PUSHED_FRAMED_S = 1.0
"""Seconds after the push that the camera frames (a BSB's horizon is 0.8-1 s): a run that falls
travels on for seconds, and framed whole it left the robot small at the start (docs/push.png)."""
# viser's notice that WebGL runs on the CPU covered a third of the embedded scene on machines without
# a GPU (a projector's laptop, a headless browser); it is removed once a client connects.
SOFTWARE_WEBGL_NOTICE = "webgl-software-rendering"

Shape = Literal["box", "cylinder", "sphere"]
RGB = tuple[int, int, int]

COLORS: dict[str, RGB] = {
    "link": (72, 84, 102),
    "joint_mass": (52, 101, 164),
    "object": (230, 145, 56),
    "com": (214, 39, 40),
    "com_plan": (140, 150, 165),
    "cop": (44, 160, 44),
    "force": (44, 160, 44),
    "bos": (255, 205, 80),
    "robot": (160, 170, 185),
    "push": (191, 57, 137),
    # The OP3's look: white shells on the trunk and head, dark grey limbs and feet.
    "op3_shell": (236, 238, 241),
    "op3_limb": (74, 80, 92),
    "op3_foot": (40, 44, 52),
}
GHOST_OPACITY = 0.25
"""Opacity of the planned motion drawn behind a simulated one."""


def op3_color(link: str) -> RGB:
    """The OP3's colour for a link of the URDF without a material of its own."""
    if link.startswith(("body", "head")):
        return COLORS["op3_shell"]
    return COLORS["op3_foot"] if "foot" in link else COLORS["op3_limb"]


@dataclass(frozen=True)
class Body:
    """One drawn primitive and its world pose at every frame (position (n, 3), wxyz quaternion (n, 4))."""

    name: str
    shape: Shape
    size: tuple[float, ...]  # box: (dx, dy, dz); cylinder: (radius, length along local z); sphere: (radius,)
    color: RGB
    position: np.ndarray
    wxyz: np.ndarray
    visible: np.ndarray | None = None  # (n,) bools where the body comes and goes (a released object)
    opacity: float = 1.0  # below 1: the planned motion's ghost behind a simulated one

    @property
    def static(self) -> bool:
        """True when the body never moves nor hides, so the player can leave its node alone."""
        return bool(np.ptp(self.position, axis=0).max() < 1e-12 and np.ptp(self.wxyz, axis=0).max() < 1e-12
                    and self.visible is None)


@dataclass(frozen=True)
class Animation:
    """Everything the viewer draws for one result, sampled at the trajectory's times."""

    title: str
    t: np.ndarray
    bodies: tuple[Body, ...]
    arrows: np.ndarray  # (n_frames, n_contacts, 2, 3): start and end of each contact-force arrow
    bos: np.ndarray  # (2, 3): heel and toe ends of the base of support on the ground
    push: np.ndarray | None = None  # (2, 3): the push, from the CoM at the onset along its velocity
    paths: tuple[tuple[str, np.ndarray, RGB], ...] = ()  # (name, (k, 3) points, colour): drawn whole, still

    def camera(self) -> tuple[np.ndarray, np.ndarray]:
        """A side view (position, look-at) framing the robot and its support over the whole motion (a
        pushed one over its first PUSHED_FRAMED_S): far enough that their height fills the CAMERA_FOV
        and their length a FRAME_ASPECT frame."""
        framed = slice(None) if self.push is None else self.t <= self.t[0] + PUSHED_FRAMED_S
        parts = [b.position[framed] for b in self.bodies] + [self.bos] + ([self.push] if self.push is not None else [])
        points = np.concatenate(parts)
        lo, hi = points.min(axis=0), points.max(axis=0)
        centre = (lo + hi) / 2
        half_tan = np.tan(CAMERA_FOV / 2)
        height, length = hi[2] - lo[2], hi[0] - lo[0]
        distance = FRAME_MARGIN * max(height / 2 / half_tan, length / 2 / (half_tan * FRAME_ASPECT), 0.15)
        # From the robot's right (-y), a little in front and above.
        direction = np.array([0.2, -1.0, 0.22])
        return centre + distance * direction / np.linalg.norm(direction), centre

    @property
    def n_frames(self) -> int:
        return int(self.t.size)

    def body(self, name: str) -> Body:
        """The body called `name` (KeyError if none)."""
        for b in self.bodies:
            if b.name == name:
                return b
        raise KeyError(name)


# --- geometry helpers -----------------------------------------------------------------------------
def plane_to_scene(xy: np.ndarray) -> np.ndarray:
    """Sagittal-plane points (..., 2) as (X forward, Y up) -> scene points (..., 3), through
    `dynamics.plane.to_urdf`, the project's one conversion between the two frames."""
    xy = np.asarray(xy, dtype=float)
    flat = [to_urdf(p) for p in xy.reshape(-1, 2)]
    return np.asarray(flat, dtype=float).reshape(*xy.shape[:-1], 3)


def _quat_z_to(direction: np.ndarray) -> np.ndarray:
    """Quaternions (n, 4) of the shortest rotation taking the local z axis onto each direction (n, 3)."""
    d = direction / np.maximum(np.linalg.norm(direction, axis=-1, keepdims=True), 1e-12)
    z = np.array([0.0, 0.0, 1.0])
    w = 1.0 + d @ z
    xyz = np.cross(z, d)
    q = np.concatenate([w[:, None], xyz], axis=-1)
    # Pointing straight down has no unique shortest arc: any half turn about a horizontal axis does.
    flipped = w < 1e-9
    q[flipped] = [0.0, 1.0, 0.0, 0.0]
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def _segment(name: str, a: np.ndarray, b: np.ndarray, radius: float, color: RGB) -> Body:
    """A cylinder drawn from points a (n, 3) to b (n, 3); its length is that of the first frame."""
    length = float(np.linalg.norm(b[0] - a[0]))
    return Body(name, "cylinder", (radius, length), color, (a + b) / 2, _quat_z_to(b - a))


def _sphere(name: str, centre: np.ndarray, radius: float, color: RGB) -> Body:
    return Body(name, "sphere", (radius,), color, centre, np.tile([1.0, 0.0, 0.0, 0.0], (len(centre), 1)))


def _mass_radius(mass: float) -> float:
    return MASS_RADIUS * float(np.cbrt(max(mass, 0.0)))


# --- URDF forward kinematics ----------------------------------------------------------------------
@dataclass(frozen=True)
class _Visual:
    link: str
    shape: Shape
    size: tuple[float, ...]
    origin: vtf.SE3
    color: RGB | None


def _origin(el: ET.Element | None) -> vtf.SE3:
    xyz = np.fromstring(el.get("xyz", "0 0 0"), sep=" ") if el is not None else np.zeros(3)
    rpy = np.fromstring(el.get("rpy", "0 0 0"), sep=" ") if el is not None else np.zeros(3)
    rot = vtf.SO3.from_rpy_radians(float(rpy[0]), float(rpy[1]), float(rpy[2]))
    return vtf.SE3.from_rotation_and_translation(rot, xyz.astype(float))


def urdf_visuals(text: str) -> tuple[_Visual, ...]:
    """The primitive visuals of a URDF (box, cylinder, sphere; meshes are skipped), each on its link."""
    robot = ET.fromstring(text)
    materials = {m.get("name"): m for m in robot.findall("material")}
    visuals = []
    for link in robot.findall("link"):
        for vis in link.findall("visual"):
            geom = vis.find("geometry")
            prim = next(iter(geom)) if geom is not None and len(geom) else None
            if prim is None or prim.tag not in ("box", "cylinder", "sphere"):
                continue
            if prim.tag == "box":
                size = tuple(float(v) for v in prim.get("size", "0 0 0").split())
            elif prim.tag == "cylinder":
                size = (float(prim.get("radius", 0)), float(prim.get("length", 0)))
            else:
                size = (float(prim.get("radius", 0)),)
            visuals.append(_Visual(link.get("name"), prim.tag, size, _origin(vis.find("origin")),
                                   _material_color(vis.find("material"), materials)))
    return tuple(visuals)


def frame_poses(model: Any, joint_names: list[str], q: np.ndarray) -> dict[str, vtf.SE3]:
    """World poses of every frame (links, soles, hands) of a Pinocchio model for joint values q
    (n_frames, len(joint_names)), by Pinocchio's own forward kinematics; joints the names miss stay at
    their neutral value (a locked elbow, say)."""
    import pinocchio as pin

    q = np.atleast_2d(np.asarray(q, dtype=float))
    data = model.createData()
    columns = [(model.joints[model.getJointId(name)].idx_q, i) for i, name in enumerate(joint_names)]
    rotations = np.empty((model.nframes, q.shape[0], 3, 3))
    translations = np.empty((model.nframes, q.shape[0], 3))
    for k, row in enumerate(q):
        qp = pin.neutral(model)
        for index, column in columns:
            qp[index] = row[column]
        pin.framesForwardKinematics(model, data, qp)
        for f in range(model.nframes):
            rotations[f, k], translations[f, k] = data.oMf[f].rotation, data.oMf[f].translation
    poses = {}
    for f, frame in enumerate(model.frames):
        if frame.name not in poses or frame.type == pin.FrameType.BODY:  # a link's frame over a joint's namesake
            poses[frame.name] = vtf.SE3.from_rotation_and_translation(vtf.SO3.from_matrix(rotations[f]),
                                                                      translations[f])
    return poses


def _material_color(el: ET.Element | None, materials: dict[str, ET.Element]) -> RGB | None:
    if el is None:
        return None
    color = el.find("color")
    if color is None and el.get("name") in materials:
        color = materials[el.get("name")].find("color")
    if color is None:
        return None
    rgba = np.fromstring(color.get("rgba", "0.6 0.6 0.6 1"), sep=" ")
    return tuple(int(round(255 * c)) for c in rgba[:3])


# --- results -> animations ------------------------------------------------------------------------
def _rows(values: list, n: int, width: int) -> np.ndarray:
    """A per-sample table from a result (n rows of `width`), whatever nesting the JSON kept."""
    return np.asarray(values, dtype=float).reshape(n, width)


def _reduced_bodies(result: dict, traj: dict, n: int) -> tuple[list[Body], float]:
    mech = ReducedMechanism()
    cond = result["condition"]
    q = _rows(traj["q"], n, 2)
    p1, p2 = (plane_to_scene(np.stack([np.ravel(np.asarray(c, dtype=float)) for c in p], axis=-1))
              for p in point_positions(mech, q.T))
    base = np.zeros((n, 3))
    half_bos = 0.5 * cond.get("bos_scale", 1.0) * mech.bos_ref
    mass = float(cond.get("mass", 0.0))
    bodies = [
        Body("support", "box", (2 * half_bos, 0.04, 0.006), COLORS["link"], base + [0, 0, 0.003],
             np.tile([1.0, 0, 0, 0], (n, 1))),
        _segment("link1", base, p1, 0.006, COLORS["link"]),
        _segment("link2", p1, p2, 0.005, COLORS["link"]),
        _sphere("joint1", base, 0.009, COLORS["link"]),
        _sphere("m1", p1, _mass_radius(mech.m1), COLORS["joint_mass"]),
        _sphere("m2", p2, _mass_radius(mech.m2), COLORS["joint_mass"]),
    ]
    if mass > 0:
        # The object sits on m2; it is drawn just above so both stay visible.
        bodies.append(_sphere("object", p2 + [0, 0, _mass_radius(mech.m2) + _mass_radius(mass)],
                              _mass_radius(mass), COLORS["object"]))
    return bodies, half_bos


def _urdf_bodies(result: dict, traj: dict, n: int, urdf: str) -> tuple[list[Body], list[np.ndarray], float, float]:
    """OP3 bodies from the URDF's visuals; returns them, each contact's sole centre (n, 3), and the
    BoS heel and toe X."""
    from .models import op3  # imported here: only OP3 results need the OP3 model

    names = list(traj["joint_names"])
    poses = frame_poses(op3.load_model(urdf), names, _rows(traj["q"], n, len(names)))
    bodies = []
    for i, vis in enumerate(urdf_visuals(urdf)):
        pose = poses[vis.link] @ vis.origin
        bodies.append(Body(f"{vis.link}/{i}", vis.shape, vis.size, vis.color or op3_color(vis.link),
                           pose.translation(), pose.rotation().wxyz))
    mass = float(result["condition"].get("mass", 0.0))
    if mass > 0:
        # The paper splits the object between the hands; it is drawn once, between them, and only
        # while held (a lift-and-release trajectory gives the object's mass at every sample).
        centre = np.mean([poses[h].translation() for h in op3.HAND_FRAMES], axis=0)
        held = np.asarray(traj["object_mass"], dtype=float) > 0 if "object_mass" in traj else None
        bodies.append(replace(_sphere("object", centre, _mass_radius(mass), COLORS["object"]), visible=held))
    sole_of = {link: op3.SOLE_FRAMES[side] for side, link in op3.FOOT_LINKS.items()}
    soles = [poses[sole_of[c["frame"]]].translation() for c in traj.get("contacts", [])]
    step = float(result["condition"].get("step_length", 0.0))
    return bodies, soles, op3.SOLE_HEEL, step + op3.SOLE_TOE


def _contact_markers(traj: dict, n: int, soles: list[np.ndarray]) -> tuple[list[Body], np.ndarray]:
    """A CoP sphere per contact and the force arrows (n, n_contacts, 2, 3), drawn from the CoP.

    A contact's cop is its X on the ground relative to `soles[k]`, the centre of its sole.
    """
    bodies, arrows = [], []
    for k, contact in enumerate(traj.get("contacts", [])):
        force = _rows(contact["force"], n, 2)
        start = soles[k] * [1.0, 1.0, 0.0] + plane_to_scene(
            np.stack([np.asarray(contact["cop"], dtype=float).reshape(n), np.zeros(n)], axis=-1))
        bodies.append(_sphere(f"cop/{k}", start + [0, 0, 0.004], 0.008, COLORS["cop"]))
        arrows.append(np.stack([start, start + FORCE_SCALE * plane_to_scene(force)], axis=1))
    return bodies, (np.stack(arrows, axis=1) if arrows else np.zeros((n, 0, 2, 3)))


def reduced_scene(result: dict, traj: dict, n: int, urdf_for: Callable[[str], str]):
    """The reduced family's scene: the point-mass chain on its support (the CoP is X from its centre)."""
    bodies, half = _reduced_bodies(result, traj, n)
    return bodies, [np.zeros((n, 3))] * len(traj.get("contacts", [])), -half, half


def op3_scene(result: dict, traj: dict, n: int, urdf_for: Callable[[str], str]):
    """The OP3 families' scene (BSB points and lifting tasks): the robot of the result's description."""
    return _urdf_bodies(result, traj, n, urdf_for(result["condition"].get("description", "paper")))


def animation_from_result(result: dict, urdf: str | Callable[[str], str] | None = None) -> Animation:
    """The animation of one stored result with its trajectory, drawn by its family's scene
    (`Family.scene`).

    `urdf` is the OP3 description whose joints the trajectory names, or a function of the result's
    `description` giving it; required for the OP3 families' results.
    """
    traj = result.get("trajectory")
    if not traj or not traj.get("t"):
        raise ValueError("the result has no trajectory to animate")
    t = np.asarray(traj["t"], dtype=float)
    n = t.size
    scene = registry.get(result["model"]).scene
    if scene is None:
        raise ValueError(f"no 3D view for model {result['model']!r}")

    def urdf_for(description: str) -> str:
        if urdf is None:
            raise ValueError("an OP3 result needs its URDF to be drawn")
        return urdf(description) if callable(urdf) else urdf

    bodies, soles, heel, toe = resolve(scene)(result, traj, n, urdf_for)
    com = plane_to_scene(_rows(traj["com"], n, 2))
    bodies.append(_sphere("com", com, 0.011, COLORS["com"]))
    contact_bodies, arrows = _contact_markers(traj, n, soles)
    bodies += contact_bodies
    bos = plane_to_scene(np.array([[heel, 0.0], [toe, 0.0]]))
    return Animation(_title(result), t, tuple(bodies), arrows, bos, _push(result, com[0]))


def _push(result: dict, com0: np.ndarray) -> np.ndarray | None:
    """The push of a BSB result: an arrow from the onset CoM along the CoM velocity it gives (the BSB),
    PUSH_SCALE long per m/s; None for a motion without one (a lifting task)."""
    v = result.get("velocity")
    if v is None:
        return None
    return np.stack([com0, com0 + PUSH_SCALE * plane_to_scene(np.array([float(v), 0.0]))])


def _at(times: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Per time of `t`, the last sample of `times` at or before it (the first before they start)."""
    return np.clip(np.searchsorted(times, t, side="right") - 1, 0, times.size - 1)


def _in_plane(body: Body, base: np.ndarray) -> Body:
    """`body` drawn on a planar root moved to `base` (n, 3: paper X, Y and pitch): the reduced
    mechanism's support as the simulation moves it (its scene draws the support fixed)."""
    turn = vtf.SO3.from_y_radians(-base[:, 2])  # paper pitch (counterclockwise about Z) turns scene x to z
    shift = plane_to_scene(base[:, :2])
    return replace(body, position=turn.apply(body.position) + shift, wxyz=(turn @ vtf.SO3(body.wxyz)).wxyz)


def animation_from_simulation(result: dict, run: dict, urdf: str | Callable[[str], str] | None = None) -> Animation:
    """A simulated run (`simulation.cases`: t, q, com from the push on) drawn by its family's scene,
    with the stored solution it was planned from (`result`) as a ghost on the same clock (holding its
    last frame after it ends) and the push's arrow from the CoM at the push (none for a lifting task). For a push
    below the BSB the robot tracked a plan from its own start, which is not stored: the ghost is then
    the BSB's boundary motion of the condition."""
    t = np.asarray(run["t"], dtype=float)
    n = t.size
    names = list(run["joint_names"])
    q = _rows(run["q"], n, len(names))
    traj = {"t": t.tolist(), "joint_names": names, "q": q.tolist(), "com": run["com"], "contacts": []}
    plan = animation_from_result(result, urdf)
    if "object_mass" in (result.get("trajectory") or {}):  # a lifting task: the object leaves with the plan's
        plan_mass = np.asarray(result["trajectory"]["object_mass"], dtype=float)
        traj["object_mass"] = plan_mass[_at(plan.t, t)].tolist()
    if result["model"] == "reduced":
        traj["q"] = q[:, [names.index(j) for j in ReducedMechanism().joint_names]].tolist()
    scene = registry.get(result["model"]).scene
    bodies = resolve(scene)(result, traj, n, (lambda m: urdf(m) if callable(urdf) else urdf))[0]
    if result["model"] == "reduced":
        bodies = [_in_plane(b, q[:, :3]) for b in bodies]
    com = plane_to_scene(_rows(run["com"], n, 2))
    bodies.append(_sphere("com", com, 0.011, COLORS["com"]))
    idx = _at(plan.t, t)
    ghost = [replace(b, name=f"ghost/{b.name}", position=b.position[idx], wxyz=b.wxyz[idx], opacity=GHOST_OPACITY,
                     visible=None if b.visible is None else b.visible[idx])
             for b in plan.bodies if not b.name.startswith("cop/")]
    k = run.get("velocity_scale")
    push = None if k is None else _push({"velocity": run["initial_velocity"]}, com[0])
    what = "lifting trajectory tracked" if k is None else f"push {k:g} x BSB"
    title = f"{_title(result)} · simulated ({run['variant']}): {what} → **{run['outcome']}**"
    # The two CoM paths whole, the simulated one beside the planned one: where they part is the tracking
    # error (or, above the BSB, the fall) at a glance, without playing the motion.
    paths = (("com/simulated", com, COLORS["com"]), ("com/planned", plan.body("com").position, COLORS["com_plan"]))
    return Animation(title, t, tuple(bodies + ghost), np.zeros((n, 0, 2, 3)), plan.bos, push, paths)


_TITLE_UNITS = {"mass": "kg", "hip_height": "m", "step_length": "m", "com_x": "m", "torque_scale": "x tau_ref",
                "bos_scale": "x BoS_ref"}


def _title(result: dict) -> str:
    cond = result["condition"]
    parts = [f"{k.replace('_', ' ')} {v:g} {_TITLE_UNITS.get(k, '')}".strip() if isinstance(v, float | int) else str(v)
             for k, v in cond.items() if k != "model" and v is not None]
    v = result.get("velocity")
    return f"{result['model']} · " + " · ".join(parts) + (f" · BSB {v:.3f} m/s" if v is not None else "")


def frame_at(anim: Animation, elapsed: float, loop: bool = True) -> int:
    """The frame index shown `elapsed` seconds after the start (wrapping when looping)."""
    duration = float(anim.t[-1] - anim.t[0])
    if duration <= 0:
        return 0
    s = elapsed % duration if loop else min(elapsed, duration)
    return int(min(np.searchsorted(anim.t - anim.t[0], s, side="right") - 1, anim.n_frames - 1))


# --- the viser server -----------------------------------------------------------------------------
VIEW_KEY = re.compile(r"^[A-Za-z0-9_-]{16,64}$")
VIEW_PATH = "/view/"  # a page's viser client connects to ws://host:port/view/<its key>[?token=...]
MAX_REMEMBERED_VIEWS = 256  # selections kept for views whose frame is not connected (yet, or any more)


def _hide_notice(client: Any) -> None:
    """Remove viser's software-WebGL notice from a client's page (a no-op where it was not shown)."""
    client._websock_connection.queue_message(viser_messages.RemoveNotificationMessage(SOFTWARE_WEBGL_NOTICE))


class _View:
    """One viser client's own view: its scene nodes, its player controls, its motion and clock.

    Everything is drawn through `client.scene` / `client.gui`, which only that browser sees and
    only it can operate, so a page's selection and its play / pause / speed drive its view alone.
    Callers hold the viewer's lock.
    """

    def __init__(self, client: Any, lock: threading.RLock) -> None:
        self.client = client
        self._lock = lock
        self._anim: Animation | None = None
        self._handles: dict[str, Any] = {}  # scene handles by body name
        self._arrows: Any = None
        self._push: Any = None
        self.selected: dict | None = None
        self._clock = 0.0  # seconds into the animation
        self._frame: int | None = None  # the sample drawn last, None when the scene was rebuilt
        gui = client.gui
        self._title = gui.add_markdown("*Select a BSB point on the page to see its motion.*")
        self._playing = gui.add_checkbox("Playing", initial_value=True, hint="play / pause")
        self._loop = gui.add_checkbox("Loop", initial_value=True)
        self._speed = gui.add_slider("Speed", min=0.1, max=2.0, step=0.05, initial_value=0.5)
        self._time = gui.add_slider("Time (s)", min=0.0, max=1.0, step=0.01, initial_value=0.0)

        @self._time.on_update
        def _scrub(event: viser.GuiEvent) -> None:
            # Only a user's drag moves the clock; the player's own updates come back with no client.
            if event.client is not None:
                with self._lock:
                    self._clock = float(self._time.value)
                    self._draw_frame()

        @self._playing.on_update
        def _replay(event: viser.GuiEvent) -> None:
            # Play pressed at the end of a motion that does not loop starts it again.
            if event.client is not None and self._playing.value:
                with self._lock:
                    if self._anim is not None and self._clock >= float(self._anim.t[-1] - self._anim.t[0]):
                        self._clock = 0.0

    def show(self, anim: Animation, selected: dict) -> None:
        """Replace this view's motion by `anim` and play it from the start."""
        scene = self.client.scene
        with self.client.atomic():
            for handle in self._handles.values():
                handle.remove()
            for handle in (self._arrows, self._push):
                if handle is not None:
                    handle.remove()
            self._push = None if anim.push is None else scene.add_arrows(
                "/push", anim.push[None], COLORS["push"], shaft_radius=0.004, head_radius=0.011, head_length=0.022)
            self._handles = {b.name: self._add_body(b) for b in anim.bodies}
            self._arrows = scene.add_arrows(
                "/forces", anim.arrows[0] if anim.arrows.shape[1] else np.zeros((0, 2, 3)), COLORS["force"],
                shaft_radius=0.003, head_radius=0.008, head_length=0.015)
            # The BoS is drawn as a strip on the ground just in front of the feet, so they don't hide it.
            self._handles["/bos"] = scene.add_line_segments(
                "/bos", anim.bos[None] + [0.0, -0.035, 0.001], COLORS["bos"], thickness=0.008)
            for name, points, color in anim.paths:
                self._handles[f"/paths/{name}"] = scene.add_line_segments(
                    f"/paths/{name}", np.stack([points[:-1], points[1:]], axis=1), color, thickness=0.003)
            self._anim, self._clock, self._frame = anim, 0.0, None
            self.client.camera.position, self.client.camera.look_at = anim.camera()
            _hide_notice(self.client)  # again: a client may show it after it connected
            self.selected = selected
            self._title.content = f"**{anim.title}**"
            self._time.max = max(float(anim.t[-1] - anim.t[0]), 0.01)
            self._draw_frame()

    def _add_body(self, body: Body) -> Any:
        scene, name = self.client.scene, f"/motion/{body.name}"
        pose = {"position": body.position[0], "wxyz": body.wxyz[0], "opacity": body.opacity}
        if body.shape == "box":
            return scene.add_box(name, color=body.color, dimensions=body.size, **pose)
        if body.shape == "cylinder":
            return scene.add_cylinder(name, radius=body.size[0], height=body.size[1], color=body.color, **pose)
        return scene.add_icosphere(name, radius=body.size[0], color=body.color, subdivisions=2, **pose)

    def _draw_frame(self) -> None:
        anim = self._anim
        if anim is None:
            return
        i = frame_at(anim, self._clock, loop=self._loop.value)
        # The player ticks faster than most motions are sampled: a tick on the same sample sends
        # nothing, so the browser draws the scene only when it changes.
        if i == self._frame:
            return
        self._frame = i
        with self.client.atomic():
            for body in anim.bodies:
                if not body.static:
                    handle = self._handles[body.name]
                    handle.position, handle.wxyz = body.position[i], body.wxyz[i]
                    if body.visible is not None:
                        handle.visible = bool(body.visible[i])
            if anim.arrows.shape[1]:
                self._arrows.points = anim.arrows[i]
            self._time.value = round(float(anim.t[i] - anim.t[0]), 2)

    def hold_at(self, seconds: float) -> None:
        """Pause at `seconds` into the motion (clamped to it)."""
        if self._anim is None:
            return
        self._playing.value = False
        # just inside the end: a looping view wraps the end itself round to the start
        end = float(np.nextafter(self._anim.t[-1] - self._anim.t[0], 0.0))
        self._clock = min(max(seconds, 0.0), end)
        self._draw_frame()

    def tick(self, seconds: float) -> None:
        """Advance the clock by `seconds` of wall time (at this view's speed) and draw."""
        if self._anim is None or not self._playing.value:
            return
        duration = float(self._anim.t[-1] - self._anim.t[0])
        self._clock += seconds * float(self._speed.value)
        if self._clock > duration:
            # Past the end: wrap when looping, otherwise hold the last frame and pause.
            self._clock = self._clock % duration if self._loop.value and duration > 0 else duration
            if not self._loop.value:
                self._playing.value = False
        self._draw_frame()


class Viewer:
    """A viser server on its own port; each connected browser gets a view of its own (`_View`).

    A page connects its frame's viser client to ws://host:port/view/<key> with a random key of its
    own and names that key when it selects a motion (`show(result, view=key)`), so it drives only
    its own frame. With a `token`, a client must connect with `?token=<token>` (the write token: off
    loopback the view is as private as writes), else it is disconnected before anything is drawn. A
    browser's connection from a page of another host name (its Origin) or to another Host name (DNS
    rebinding) than `allowed_hosts` (None: any) is refused too: any web page may open a websocket to
    loopback, and on loopback no token is asked for.
    Thread-safe: `show` may be called from the API's threads while the player thread runs.
    """

    FPS = 30.0

    def __init__(self, host: str = "127.0.0.1", port: int = 8081, token: str | None = None,
                 allowed_hosts: Iterable[str] | None = LOOPBACK_NAMES) -> None:
        """Start the viser server on `host`:`port` and the player thread."""
        self.server = viser.ViserServer(host=host, port=port, verbose=False)
        self.token = token
        self.allowed = None if allowed_hosts is None else frozenset(host_name(h) for h in allowed_hosts)
        self.server.gui.configure_theme(control_width="small", show_logo=False, show_share_button=False)
        # A small floating panel in the top-right corner leaves the embedded frame to the robot.
        self.server.gui.main_panel.float(x=-6, y=6, width=230)
        # Minimised to its bar: on a phone's frame the open panel covered the robot; a click opens it.
        self.server.gui.main_panel.minimize()
        self.server.initial_camera.fov = CAMERA_FOV
        self.server.scene.set_up_direction("+z")
        # Only the ground is drawn for everyone: it holds nothing a client could change.
        self.server.scene.add_grid("/ground", width=0.8, height=0.5, cell_size=0.05, section_size=0.25,
                                   cell_color=(225, 228, 232), section_color=(190, 195, 202), plane="xy")
        self._urdfs: dict[str, str] = {}  # a condition's OP3 description -> URDF text
        # Re-entrant: setting a GUI value runs its callbacks at once, in the thread that holds the lock.
        self._lock = threading.RLock()
        self._views: dict[int, tuple[str | None, _View]] = {}  # viser client id -> (view key, view)
        # The last motion selected for each view key, shown to a frame that connects later (a reload).
        self._chosen: OrderedDict[str | None, tuple[Animation, dict]] = OrderedDict()
        self.selected: dict | None = None  # the last selection of any view (for logs and tests)
        self.server.on_client_connect(self._connect)
        self.server.on_client_disconnect(self._disconnect)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._play_loop, name="viser-player", daemon=True)
        self._thread.start()

    @property
    def port(self) -> int:
        return self.server.get_port()

    @property
    def url(self) -> str:
        return f"http://{self.server.get_host()}:{self.port}"

    def _request(self, client: Any) -> tuple[str, Any]:
        # viser keeps the websocket connections privately; the opening request is the only place a
        # client says which page it belongs to and where it comes from.
        connection = self.server._websock_server._live_connections.get(client.client_id)
        request = getattr(connection, "request", None)
        return getattr(request, "path", "") or "", getattr(request, "headers", None) or {}

    def _foreign(self, headers: Any) -> bool:
        """Whether a connection's Host (exactly one), or its browser's Origin, names a host not allowed."""
        if self.allowed is None:
            return False
        values = getattr(headers, "get_all", lambda name: [headers[name]] if name in headers else [])
        names = [*values("Host"), *(urlsplit(origin).netloc for origin in values("Origin"))]
        return len(values("Host")) != 1 or any(host_name(name) not in self.allowed for name in names)

    def _connect(self, client: Any) -> None:
        target, headers = self._request(client)
        path, _, query = target.partition("?")
        if self._foreign(headers):
            self._refuse(client, 4403, "the viewer answers only pages of its own host names")
            return
        if self.token is not None:
            given = dict(parse_qsl(query)).get("token", "")
            if not secrets.compare_digest(given.encode(), self.token.encode()):
                self._refuse(client, 4401, "the viewer needs the token")
                return
        key = path[len(VIEW_PATH):] if path.startswith(VIEW_PATH) else None
        key = key if key is not None and VIEW_KEY.match(key) else None
        _hide_notice(client)
        with self._lock:
            view = _View(client, self._lock)
            self._views[client.client_id] = (key, view)
            if (chosen := self._chosen.get(key)) is not None:
                view.show(*chosen)

    def _refuse(self, client: Any, code: int, reason: str) -> None:
        connection = self.server._websock_server._live_connections.get(client.client_id)
        loop = self.server._websock_server._background_event_loop
        if connection is not None and loop is not None:
            asyncio.run_coroutine_threadsafe(connection.close(code, reason), loop)

    def _disconnect(self, client: Any) -> None:
        with self._lock:
            self._views.pop(client.client_id, None)

    def _urdf(self, description: str) -> str:
        if description not in self._urdfs:
            from .models import op3_files

            self._urdfs[description] = op3_files.urdf(description)
        return self._urdfs[description]

    def views(self, view: str | None = None) -> list[_View]:
        """The connected views of key `view` (None: the frames that connected without a key)."""
        with self._lock:
            return [v for key, v in self._views.values() if key == view]

    def selected_for(self, view: str | None) -> dict | None:
        """{model, condition} of the motion view `view` shows, or None."""
        with self._lock:
            chosen = self._chosen.get(view)
            return None if chosen is None else chosen[1]

    def show(self, result: dict, view: str | None = None) -> Animation:
        """Show `result`'s motion in the frames of view key `view`, playing it from the start (and in
        any frame that connects with that key later)."""
        anim = animation_from_result(result, self._urdf)
        selected = {"model": result["model"], "condition": result["condition"],
                    **({"optimum": result["optimum"]} if "optimum" in result else {})}
        return self._present(anim, selected, view)

    def _present(self, anim: Animation, selected: dict, view: str | None) -> Animation:
        with self._lock:
            self._chosen[view] = (anim, selected)
            self._chosen.move_to_end(view)
            while len(self._chosen) > MAX_REMEMBERED_VIEWS:
                self._chosen.popitem(last=False)
            self.selected = selected
            for v in self.views(view):
                v.show(anim, selected)
        return anim

    def show_simulation(self, result: dict, run: dict, view: str | None = None) -> Animation:
        """Show a simulated run with its planned motion as a ghost (`animation_from_simulation`) in the
        frames of view key `view`, as `show` does for a stored motion."""
        anim = animation_from_simulation(result, run, self._urdf)
        selected = {"model": result["model"], "condition": result["condition"], "simulation": {
            "velocity_scale": run.get("velocity_scale"), "variant": run["variant"], "outcome": run["outcome"]}}
        return self._present(anim, selected, view)

    def hold_at(self, seconds: float, view: str | None = None) -> None:
        """Pause the connected frames of view key `view` at `seconds` into their motion (the end when
        it is shorter), e.g. to take a screenshot of how a simulated push ended."""
        with self._lock:
            for v in self.views(view):
                v.hold_at(seconds)

    def _play_loop(self) -> None:
        last = time.perf_counter()
        while not self._stop.wait(1.0 / self.FPS):
            now = time.perf_counter()
            with self._lock:
                for _, view in list(self._views.values()):
                    view.tick(now - last)
            last = now

    def close(self) -> None:
        """Stop the player thread and the viser server."""
        self._stop.set()
        self._thread.join(timeout=2)
        self.server.stop()
