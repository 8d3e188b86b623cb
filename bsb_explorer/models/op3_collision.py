"""Collision primitives of the planar OP3 and its object, and their signed distances in the sagittal plane.

Every link that can meet another in the sagittal plane is a capsule (a segment with a radius; a
sphere is a capsule of zero length) fixed in the frame of the joint that carries it. The same
primitives go into the exported URDF as `<collision>` elements (a capsule as a cylinder and two
spheres, which is exactly a capsule), so an independent collision checker sees what the NLP sees.

Why planar distances are enough: the limbs sit side by side (legs at y = +-0.054 m, arms at
+-0.0885 m, head and object across the middle), and a pair whose lateral extents overlap can only
be kept apart in the plane. A planar distance of at least the sum of the radii keeps the 3D
primitives apart whatever their lateral offsets, so the constraint is conservative. Pairs whose
lateral extents do not overlap (the two legs, an arm and the other side's leg, an arm and the
head or torso) cannot meet and get no rows.

Distances: the distance from a point to a segment, min over the segment, is continuously
differentiable wherever it is positive (the distance to a convex set), so the NLP gets smooth
enough rows with no square root at zero. Two capsules in the plane are kept apart by the four
distances from each one's end points to the other's segment: two segments that start apart can
only come to touch at an end point of one of them, so these four rows hold the true distance
above zero along any continuous motion that starts collision-free.

The object (paper Sec. 4.1: held between the hands, its mass split at them) is a cylinder across
the hands, OBJECT_RADIUS in section. The paper gives no size; 0.04 m (an 8 cm can or bottle) is
an assumption, the same for every mass (0 kg included), so BSBs of different masses compare poses
under the same reach.
"""

from __future__ import annotations

from bsb_explorer.models import op3

CAPSULE_PAIRS = (*((op3.CAPSULES[s]["arm"], op3.CAPSULES[s][limb]) for s in ("r", "l") for limb in ("thigh", "shank")),
                 *((op3.CAPSULES[s]["thigh"], op3.TORSO) for s in ("r", "l")))
"""Capsule against capsule (four rows each): an arm against its own side's leg, a thigh against the
torso (the row of the thigh's hip end is a constant 2.7 mm, kept so every pair reads the same)."""
SPHERE_PAIRS = (
    *((ball, op3.CAPSULES[s][limb])
      for ball in (op3.OBJECT, op3.HEAD) for s in ("r", "l") for limb in ("thigh", "shank")),
    (op3.OBJECT, op3.TORSO), (op3.HEAD, op3.TORSO),
)
"""A ball (the object, the head) against a capsule (one row each): the object against both legs and
the torso, the head against both legs (the knees) and against the chest (it bounds the head tilt
tighter than its +-pi/2 range)."""
GROUND = ((op3.OBJECT, 0), (op3.CAPSULES["r"]["arm"], 1), (op3.HEAD, 0), (op3.TORSO, 0), (op3.TORSO, 1))
"""(primitive, end) kept above the ground: the object, a hand (both hands share their height in the
plane), the head and both ends of the chest (a trunk leaning far back would put them below it)."""


def _sub(a, b):
    return (a[0] - b[0], a[1] - b[1])


def point_segment_distance(p, a, b, fmin, fmax, sqrt):
    """Distance from point p to segment ab (2-vectors, a != b), with the min/max/sqrt of the caller's
    algebra (NumPy or CasADi)."""
    ab, ap = _sub(b, a), _sub(p, a)
    s = fmin(fmax((ap[0] * ab[0] + ap[1] * ab[1]) / (ab[0] ** 2 + ab[1] ** 2), 0.0), 1.0)
    d = (ap[0] - s * ab[0], ap[1] - s * ab[1])
    return sqrt(d[0] ** 2 + d[1] ** 2)


def _rows() -> tuple[tuple[str, op3.Capsule, int, op3.Capsule | None], ...]:
    """(name, capsule, end, target) of every clearance: that end of the capsule against the target
    capsule's segment, or against the ground where the target is None."""
    rows = [(f"{p.name}{i}-{q.name}", p, i, q) for a, b in CAPSULE_PAIRS for p, q in ((a, b), (b, a)) for i in (0, 1)]
    rows += [(f"{ball.name}-{b.name}", ball, 0, b) for ball, b in SPHERE_PAIRS]
    rows += [(f"{c.name}{end}-ground", c, end, None) for c, end in GROUND]
    return tuple(rows)


ROWS = _rows()
NAMES = tuple(row[0] for row in ROWS)
"""The clearances' names, in the order `clearances` gives them."""


def clearances(place, fmin, fmax, sqrt) -> list:
    """Signed clearance (m, >= 0 means apart) of every constrained pair and ground contact, in NAMES order.

    `place(joint, (x, z))` gives the world (X, Y) of a point fixed in a joint's frame, in whatever
    algebra the caller works (CasADi symbols in the NLP, floats in checks)."""
    ends = {c.name: tuple(place(c.joint, e) for e in c.ends) for c in op3.all_capsules()}
    out = []
    for _, capsule, end, target in ROWS:
        point = ends[capsule.name][end]
        if target is None:
            out.append(point[1] - capsule.radius)
        else:
            distance = point_segment_distance(point, *ends[target.name], fmin, fmax, sqrt)
            out.append(distance - capsule.radius - target.radius)
    return out


def settings() -> dict:
    """The primitives and pairs, for the settings hash of the problems that constrain them."""
    return {"capsules": {c.name: {"joint": c.joint, "ends": c.ends, "radius": c.radius} for c in op3.all_capsules()},
            "capsule_pairs": [[a.name, b.name] for a, b in CAPSULE_PAIRS],
            "sphere_pairs": [[a.name, b.name] for a, b in SPHERE_PAIRS],
            "ground": [[c.name, end] for c, end in GROUND]}
