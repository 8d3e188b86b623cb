"""The OP3's collision primitives: in the exported URDF as <collision>, and the planar clearances the
NLP constrains agree with Pinocchio's collision module (coal) on that URDF."""

import math

import numpy as np
import pinocchio as pin
import pytest

from bsb_explorer.models import op3, op3_collision

PENETRATION_TOL = 1e-6  # m


def geometry(urdf: str):
    """(model, collision model with every pair coal should find apart, data of both)."""
    model = op3.load_model(urdf)
    geom = pin.buildGeomFromUrdfString(model, urdf, pin.COLLISION)
    geom.addAllCollisionPairs()
    # indices first: the pairs Pinocchio lists are views into the vector that removal shifts
    held = [(p.first, p.second) for p in geom.collisionPairs if not keeps_apart(model, geom, p)]
    for first, second in held:
        geom.removeCollisionPair(pin.CollisionPair(first, second))
    return model, geom, model.createData(), pin.GeometryData(geom)


def keeps_apart(model, geom, pair) -> bool:
    """Whether the model claims the two primitives of `pair` apart: all but those that share a joint
    axis (thigh and shank at the knee) and the object with the hands that hold it."""
    a, b = (geom.geometryObjects[i] for i in (pair.first, pair.second))
    names = {model.names[a.parentJoint], model.names[b.parentJoint]}
    links = {a.name.rsplit("_", 1)[0], b.name.rsplit("_", 1)[0]}
    if "object_link" in links and links & {"r_arm_link", "l_arm_link"}:
        return False
    return not any(names == {f"{s}_hip_pitch", f"{s}_knee"} for s in ("r", "l"))


def penetrations(urdf: str, trajectory: dict) -> tuple[float, float]:
    """(smallest distance between primitives the model keeps apart, height of their lowest point above
    the ground) over the trajectory's times, by coal on the URDF. The shanks' ankle ends sit 10.5 mm
    above the soles by construction, so every primitive is checked against the ground."""
    model, geom, data, gdata = geometry(urdf)
    worst, ground = math.inf, math.inf
    for q in trajectory["q"]:
        pin.computeDistances(model, data, geom, gdata, np.asarray(q))
        worst = min(worst, min(r.min_distance for r in gdata.distanceResults))
        pin.updateGeometryPlacements(model, data, geom, gdata)
        for k, g in enumerate(geom.geometryObjects):
            # a capsule's lowest point is one of its end spheres'; the object's cylinder lies level
            if type(g.geometry).__name__ == "Sphere" or g.name.startswith("object_link"):
                ground = min(ground, gdata.oMg[k].translation[2] - g.geometry.radius)
    return worst, ground


def test_the_urdf_has_every_primitive_as_collision_geometry():
    urdf = op3.planar_urdf()
    model, geom, _, _ = geometry(urdf)
    links = {g.name.rsplit("_", 1)[0] for g in geom.geometryObjects}
    assert links == {"body_link", "head_link", "object_link",
                     *(f"{s}_{p}_link" for s in ("r", "l") for p in ("thigh", "shank", "arm"))}
    assert len(geom.collisionPairs) > 50


def test_planar_clearance_is_coal_distance_where_the_object_spans_the_limb():
    """The object crosses both legs laterally, so its planar clearance to a thigh is the 3D distance."""
    urdf = op3.planar_urdf()
    model, geom, data, gdata = geometry(urdf)
    tree_q = pin.neutral(model)
    rng = np.random.default_rng(3)
    names = list(op3.JOINT_NAMES)
    from bsb_explorer.dynamics.tree import PlanarTree

    tree = PlanarTree(model)
    checked = 0
    for _ in range(40):
        q = tree_q.copy()
        q[names.index("base_z")] = 0.05
        for n, (lo, hi) in op3.JOINT_LIMITS.items():
            q[names.index(n)] = rng.uniform(lo, hi)
        q[names.index("l_sho_pitch")] = q[names.index("r_sho_pitch")]
        motion = tree.motion(list(q))

        def place(joint, local, motion=motion):
            return tuple(float(c) for c in motion.body_point(tree.index(joint), local)[0])

        planar = dict(zip(op3_collision.NAMES, op3_collision.clearances(place, min, max, math.sqrt)))
        pin.computeDistances(model, data, geom, gdata, q)
        for side in ("r", "l"):
            coal = min(r.min_distance for p, r in zip(geom.collisionPairs, gdata.distanceResults)
                       if {geom.geometryObjects[p.first].name.rsplit("_", 1)[0],
                           geom.geometryObjects[p.second].name.rsplit("_", 1)[0]} == {"object_link",
                                                                                       f"{side}_thigh_link"})
            if coal > 0:  # coal reports penetration depth differently; compare separations
                assert planar[f"object-{side}_thigh"] == pytest.approx(coal, abs=1e-6)
                checked += 1
    assert checked > 20


def test_initial_pose_at_the_lowest_hip_height_is_apart():
    from bsb_explorer.models import op3_pose

    pose = op3_pose.initial_pose(0.12, 0.0635, 1.5)
    worst, ground = penetrations(op3.planar_urdf(), {"q": [pose["q"]]})
    assert worst > 0 and ground > 0
