"""The two simulated robots as `mjcf.PlanarSpec`s, read from the descriptions the NLPs use.

- OP3: the joint tree of `op3_pose.stance_model(description)` (the solver's Pinocchio model), the object
  as two welded point masses at the hand frames, the soles (0.127 m boxes) at the sole frames, the
  NLP's joint limits and friction coefficient (`models.op3.MU`).
- Reduced mechanism: point masses m1 at the end of link 1, m2 and the object at the end of link 2,
  joint 1 at the centre of the support link's bottom face (its contact plane), the NLP's friction
  (`ReducedMechanism.mu`), no joint limits (paper Sec. 4.2).
"""

from __future__ import annotations

from bsb_explorer.dynamics.tree import PlanarJoint
from bsb_explorer.models.reduced import ReducedMechanism
from bsb_explorer.simulation.mjcf import Geom, PlanarSpec, Sole
from bsb_explorer.simulation.settings import LIMB_RADIUS, SUPPORT_MASS


def _root(support_mass: float = 0.0, support_inertia: float = 0.0) -> list[PlanarJoint]:
    slide = dict(angle=0.0, revolute=False, mass=0.0, com=(0.0, 0.0), inertia=0.0, origin=(0.0, 0.0))
    return [
        PlanarJoint(name="base_x", parent=-1, axis=(1.0, 0.0), **slide),
        PlanarJoint(name="base_z", parent=0, axis=(0.0, 1.0), **slide),
        PlanarJoint(name="base_pitch", parent=1, origin=(0.0, 0.0), angle=0.0, revolute=True, axis=1.0,
                    mass=support_mass, com=(0.0, 0.0), inertia=support_inertia),
    ]


def support_inertia(bos: float) -> float:
    """Pitch inertia (kg m^2) of the support link: a uniform bar of SUPPORT_MASS and length `bos`."""
    return SUPPORT_MASS * bos**2 / 12


def sole_length(mech: ReducedMechanism, m_object: float, bos: float) -> float:
    """Simulated support length: the CoP bound 0.5 BoS M g (eq. 9) of the NLP equals the moment
    0.5 L (M + SUPPORT_MASS) g the heavier simulated sole can carry at the weight."""
    total = mech.total_mass(m_object)
    return bos * total / (total + SUPPORT_MASS)


def reduced_spec(mech: ReducedMechanism, m_object: float, bos: float) -> PlanarSpec:
    """The reduced mechanism on a support link of length `bos` holding `m_object` at link 2's end."""
    point = dict(angle=0.0, revolute=True, axis=1.0, inertia=0.0)
    joints = _root(SUPPORT_MASS, support_inertia(bos)) + [
        PlanarJoint(name="q1", parent=2, origin=(0.0, 0.0), mass=mech.m1, com=(0.0, mech.l1), **point),
        PlanarJoint(name="q2", parent=3, origin=(0.0, mech.l1), mass=mech.m2, com=(0.0, mech.l2), **point),
    ]
    geoms = [
        Geom("link1", 3, "capsule", (0.0, 0.05), (0.0, mech.l1), LIMB_RADIUS),  # clear of the support box
        Geom("link2", 4, "capsule", (0.0, 0.0), (0.0, mech.l2), LIMB_RADIUS),
    ]
    support = Sole("support", 2, (0.0, 0.0), sole_length(mech, m_object, bos))
    return PlanarSpec(
        name="reduced", joints=joints, actuated=mech.joint_names, soles=[support], geoms=geoms,
        point_masses=[("object", 4, m_object, (0.0, mech.l2))], friction=mech.mu,
    )


def op3_spec(m_object: float, description: str = "paper", limits: str = "default") -> PlanarSpec:
    """The sagittal OP3 of the BSB NLP holding `m_object` split at the hands."""
    from bsb_explorer.models import op3, op3_pose

    tree = op3_pose.stance_model(description)[0]
    lateral = {"l": 0.054, "r": -0.054}  # hip spacing: only places the soles side by side
    soles = [Sole(op3.SOLE_FRAMES[s], tree.frames[op3.SOLE_FRAMES[s]].joint, tree.frames[op3.SOLE_FRAMES[s]].origin,
                  op3.FOOT_LENGTH, lateral[s]) for s in ("r", "l")]
    point_masses = [(f"object_{h}", tree.frames[h].joint, m_object / len(op3.HAND_FRAMES), tree.frames[h].origin)
                    for h in op3.HAND_FRAMES]
    trunk = tree.index("base_pitch")
    back, front = tree.frames["torso_bottom_back"].origin, tree.frames["torso_bottom_front"].origin
    top = tree.joints[tree.index("head_tilt")].origin[1]
    mid_x = (back[0] + front[0]) / 2
    half_width = (front[0] - back[0]) / 2
    geoms = [Geom("torso", trunk, "capsule", (mid_x, back[1] + half_width), (mid_x, top), half_width),
             Geom("head", tree.index("head_tilt"), "sphere", (0.0, 0.035), radius=0.04)]
    for s in ("r", "l"):
        hip, knee, ankle = (tree.index(n) for n in op3.LEGS[s])
        arm = tree.index(f"{s}_sho_pitch")
        geoms += [
            Geom(f"{s}_thigh", hip, "capsule", (0.0, 0.0), tree.joints[knee].origin, LIMB_RADIUS, lateral[s]),
            Geom(f"{s}_shank", knee, "capsule", (0.0, 0.0), tree.joints[ankle].origin, LIMB_RADIUS, lateral[s]),
            Geom(f"{s}_arm", arm, "capsule", (0.0, 0.0), tree.frames[f"{s}_hand"].origin, LIMB_RADIUS, 2 * lateral[s]),
        ]
    actuated = list(op3.ACTUATED_JOINTS)
    ranges = op3.joint_limits(limits)
    return PlanarSpec(name="op3", joints=tree.joints, actuated=actuated, soles=soles, geoms=geoms,
                      point_masses=point_masses, limits={n: ranges[n] for n in actuated}, friction=op3.MU)
