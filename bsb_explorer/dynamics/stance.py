"""Double stance: every coordinate of a biped with both soles flat at fixed points, from its free ones.

The free coordinates z are the floating base and the joints that the feet do not constrain (head,
arms); a group of joints may share one free coordinate (identical arms, paper eq. 16). The legs
follow from `LegIK`, and their rates from forward-mode differentiation of that map.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import casadi as ca

from bsb_explorer.dynamics.legs import LegIK
from bsb_explorer.dynamics.tree import PlanarTree


class DoubleStance:
    """Map free coordinates z (and soles' X positions) to all coordinates q, qd, qdd of the tree."""

    def __init__(self, tree: PlanarTree, free: Sequence[Sequence[str]],
                 legs: Mapping[str, tuple[str, str, str, str]]):
        self.tree = tree
        self.free = tuple(tuple(g) for g in free)
        self.legs = {side: LegIK(tree, *chain) for side, chain in legs.items()}
        covered = sorted([tree.index(j) for g in self.free for j in g]
                         + [i for ik in self.legs.values() for i in ik.indices])
        if covered != list(range(tree.nq)):
            raise ValueError("free groups and legs must cover every coordinate exactly once")
        self.nz = len(self.free)
        z, zd, zdd = (ca.SX.sym(s, self.nz) for s in ("z", "zd", "zdd"))
        soles = ca.SX.sym("sole_x", len(self.legs))
        q, reach = self._coordinates(z, soles)
        qd = ca.jtimes(q, z, zd)
        qdd = ca.jtimes(qd, z, zd) + ca.jtimes(q, z, zdd)
        self.function = ca.Function("double_stance", [z, zd, zdd, soles], [q, qd, qdd, reach],
                                    ["z", "zd", "zdd", "sole_x"], ["q", "qd", "qdd", "cos_knee"])

    def _coordinates(self, z, soles):
        q = [None] * self.tree.nq
        for k, group in enumerate(self.free):
            for name in group:
                q[self.tree.index(name)] = z[k]
        motion = self.tree.motion([0.0 if v is None else v for v in q])
        reach = []
        for ik, sole_x in zip(self.legs.values(), ca.vertsplit(soles)):
            angles, cos_knee = ik.solve(motion.angle[ik.parent], motion.pos[ik.parent], (sole_x, 0.0))
            for i, v in zip(ik.indices, angles):
                q[i] = v
            reach.append(cos_knee)
        return ca.vertcat(*q), ca.vertcat(*reach)

    def __call__(self, z, zd, zdd, sole_x):
        """(q, qd, qdd, cos of each knee's thigh-shank angle) for numbers or CasADi symbols."""
        return self.function(z, zd, zdd, sole_x)
