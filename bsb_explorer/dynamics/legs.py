"""Closed-form inverse kinematics of a planar leg (hip, knee, ankle pitch) with its foot flat.

With both feet fixed (paper eq. 13) the leg angles are functions of the trunk pose, so the problems
parameterise the trunk and get the legs from here: the feet then never move, at any time, and
q, qdot, qddot of the legs follow by differentiating these expressions.
"""

from __future__ import annotations

import math

import casadi as ca

from bsb_explorer.dynamics.tree import PlanarTree, add, rotate, sub


class LegIK:
    """IK of the chain hip -> knee -> ankle -> sole frame of a `PlanarTree`, knee bent forward."""

    def __init__(self, tree: PlanarTree, hip: str, knee: str, ankle: str, sole: str):
        self.indices = tuple(tree.index(n) for n in (hip, knee, ankle))
        h, k, a = (tree.joints[i] for i in self.indices)
        if k.parent != self.indices[0] or a.parent != self.indices[1] or tree.frames[sole].joint != self.indices[2]:
            raise ValueError(f"{hip}, {knee}, {ankle}, {sole} are not one serial leg")
        if not (h.revolute and k.revolute and a.revolute):
            raise ValueError("leg joints must be revolute")
        self.parent = h.parent
        self.hip, self.knee, self.ankle = h, k, a
        self.sole = tree.frames[sole]
        self.thigh = math.hypot(*k.origin)
        self.shank = math.hypot(*a.origin)

    def solve(self, parent_angle, parent_pos, sole_pos, sole_angle=0.0):
        """Leg angles (hip, knee, ankle) and cos of the thigh-shank angle (1 = straight leg).

        `parent_angle`, `parent_pos`: world pose of the joint frame carrying the hip (the trunk);
        `sole_pos`, `sole_angle`: where the sole frame must be.
        """
        h, k, a = self.hip, self.knee, self.ankle
        hip_pos = add(parent_pos, rotate(parent_angle, h.origin))
        foot_angle = sole_angle - self.sole.angle
        ankle_pos = sub(sole_pos, rotate(foot_angle, self.sole.origin))
        d = sub(ankle_pos, hip_pos)
        l1, l2 = self.thigh, self.shank
        cos_gamma = (d[0] ** 2 + d[1] ** 2 - l1**2 - l2**2) / (2 * l1 * l2)
        # shank turned clockwise from the thigh: knee in front. The clamp keeps trial points of a
        # solver that overstretch the leg finite; feasible points keep cos_gamma < 1 (bent knee).
        gamma = -ca.acos(ca.fmin(ca.fmax(cos_gamma, -1.0), 1.0))
        thigh_vec = ca.atan2(d[1], d[0]) - ca.atan2(l2 * ca.sin(gamma), l1 + l2 * ca.cos(gamma))
        thigh_angle = thigh_vec - math.atan2(k.origin[1], k.origin[0])
        shank_angle = thigh_vec + gamma - math.atan2(a.origin[1], a.origin[0])
        q_hip = h.axis * (thigh_angle - parent_angle - h.angle)
        q_knee = k.axis * (shank_angle - thigh_angle - k.angle)
        q_ankle = a.axis * (foot_angle - shank_angle - a.angle)
        return (q_hip, q_knee, q_ankle), cos_gamma
