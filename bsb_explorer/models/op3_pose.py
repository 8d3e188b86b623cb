"""The OP3 in double stance and its initial poses for the BSB sweeps (paper Sec. 7.2).

A pose has the torso upright, the head level, both arms forward and horizontal (shoulder pitch
pi/2, arm orientation 0), both soles flat with their centres at X = 0 (right foot, p = 1) and
X = sl (left foot, p = 2), the hip pitch axes at the given height and the total CoM X (robot and
object) at the given value, by default the centre of the base of support, sl / 2. With the trunk
upright and the hip height fixed, the only unknown is the trunk's X, found by bracketed root
finding on the CoM X (it grows monotonically with the trunk's X); the legs follow in closed form.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from scipy.optimize import brentq

from bsb_explorer.dynamics.stance import DoubleStance
from bsb_explorer.dynamics.tree import PlanarTree, dynamics_function
from bsb_explorer.models import op3, op3_files

FREE_COORDINATES = (("base_x",), ("base_z",), ("base_pitch",), ("head_tilt",), op3.ARMS)
"""Free coordinates in double stance: trunk X, Y, angle, head tilt, and one angle for both arms."""
STANCE_ORDER = ("r", "l")
"""Foot p = 1 is the right foot at X = 0, foot p = 2 the left foot at X = sl."""
ARMS_FORWARD = math.pi / 2
_REACH = 0.999  # a leg may stretch to this fraction of its length: the straight knee is singular


@functools.cache
def stance_model(description: str = "paper"):
    """(tree, stance map, dynamics function with the object at the hands) of the OP3."""
    tree = PlanarTree(op3.load_model(op3_files.urdf(description)))
    stance = DoubleStance(tree, FREE_COORDINATES,
                          {s: (*op3.LEGS[s], op3.SOLE_FRAMES[s]) for s in STANCE_ORDER})
    return tree, stance, dynamics_function(tree, op3.HAND_FRAMES)


def sole_positions(step_length: float) -> list[float]:
    """Sole centre X of the feet in `STANCE_ORDER`."""
    return [0.0, float(step_length)]


def _trunk_x_range(stance: DoubleStance, trunk_y: float, soles: list[float]) -> tuple[float, float]:
    """Trunk X interval, upright, over which both legs reach their soles."""
    lo, hi = -math.inf, math.inf
    for ik, sole_x in zip(stance.legs.values(), soles):
        ankle = (sole_x - ik.sole.origin[0], -ik.sole.origin[1])
        hip_y = trunk_y + ik.hip.origin[1]
        reach = _REACH * (ik.thigh + ik.shank)
        dx = math.sqrt(max(reach**2 - (ankle[1] - hip_y) ** 2, 0.0))
        lo = max(lo, ankle[0] - dx - ik.hip.origin[0])
        hi = min(hi, ankle[0] + dx - ik.hip.origin[0])
    if lo >= hi:
        raise ValueError("the legs cannot reach both soles at this height")
    return lo, hi


def initial_pose(hip_height: float, step_length: float = 0.0, mass: float = 0.0,
                 com_x: float | None = None, description: str = "paper", limits: str = "default") -> dict:
    """The initial pose for one BSB point; raises ValueError if it violates a joint limit of the
    variant `limits` (`op3.LIMITS`).

    Returns {"joint_names", "q" (solver order), "z" (free coordinates), "hip_height",
    "step_length", "mass", "com": [X, Y]}.
    """
    tree, stance, dyn = stance_model(description)
    soles = sole_positions(step_length)
    target = step_length / 2 if com_x is None else com_x
    hip = tree.joints[tree.index(op3.LEGS["r"][0])]
    trunk_y = hip_height - hip.origin[1]
    zeros = [0.0] * stance.nz

    def free(x):
        return [x, trunk_y, 0.0, 0.0, ARMS_FORWARD]

    def com_x_error(x):
        q = stance(free(x), zeros, zeros, soles)[0]
        return float(dyn(q, 0, 0, mass)[1][0]) - target

    lo, hi = _trunk_x_range(stance, trunk_y, soles)
    if com_x_error(lo) * com_x_error(hi) > 0:
        raise ValueError(f"no upright pose puts the CoM X at {target:.4f} m at hip height {hip_height} m")
    x = brentq(com_x_error, lo, hi, xtol=1e-14, rtol=1e-14)
    q = np.array(stance(free(x), zeros, zeros, soles)[0]).ravel()
    for name, (low, high) in op3.joint_limits(limits).items():
        v = q[tree.index(name)]
        if not low <= v <= high:
            raise ValueError(f"pose at hip height {hip_height} m needs {name} = {v:.3f} "
                             f"outside [{low:.3f}, {high:.3f}]")
    com = np.array(dyn(q, 0, 0, mass)[1]).ravel()
    return {"joint_names": list(tree.names), "q": q.tolist(), "z": free(x), "hip_height": float(hip_height),
            "step_length": float(step_length), "mass": float(mass), "com": com.tolist()}
