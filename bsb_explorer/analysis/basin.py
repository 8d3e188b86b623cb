"""Linear approximation of a balanced state basin in the (CoM X, CoM X velocity) plane (paper eq. 24-25).

A basin is known from BSB points: at each sampled CoM X, the largest forward and the largest backward
CoM X velocity the robot can take without changing its contacts. The lifting problems impose the
basin on a state as half-planes n . (x, v) <= b: one line fitted to the forward boundary (v below
it), one to the backward boundary (v above it), and the sampled CoM X range (outside it the basin
was not computed, so nothing is claimed there). Pure functions on arrays; no solver here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class HalfPlanes:
    """The convex set {s : normals @ s <= offsets} of states s = (CoM X, CoM X velocity)."""

    normals: np.ndarray  # (k, 2)
    offsets: np.ndarray  # (k,)

    def slack(self, state) -> np.ndarray:
        """offsets - normals @ state per half-plane: all >= 0 inside."""
        return self.offsets - self.normals @ np.asarray(state, dtype=float)

    def contains(self, state, tol: float = 1e-6) -> bool:
        """Whether `state` lies in every half-plane, up to `tol` (in each row's own unit)."""
        return bool(np.all(self.slack(state) >= -tol))

    def velocity_bounds(self, com_x: float) -> tuple[float, float] | None:
        """The interval of CoM X velocities inside the set at `com_x`, or None if there is none."""
        lo, hi = -np.inf, np.inf
        for (nx, nv), b in zip(self.normals, self.offsets):
            rest = b - nx * com_x
            if nv > 0:
                hi = min(hi, rest / nv)
            elif nv < 0:
                lo = max(lo, rest / nv)
            elif rest < 0:
                return None
        return (float(lo), float(hi)) if lo <= hi else None

    def to_dict(self) -> dict:
        return {"normals": self.normals.tolist(), "offsets": self.offsets.tolist()}

    @classmethod
    def from_dict(cls, d: dict) -> HalfPlanes:
        return cls(np.asarray(d["normals"], dtype=float), np.asarray(d["offsets"], dtype=float))


def fit_line(x, v, inner: int = 0) -> tuple[float, float]:
    """Least-squares line v = slope x + intercept through the points.

    `inner` = +1 shifts it down until no point lies below it, -1 up until none lies above it
    (an inner approximation of a boundary whose basin is below, resp. above, the points); 0 keeps
    the plain fit.
    """
    x, v = np.asarray(x, dtype=float), np.asarray(v, dtype=float)
    if x.size < 2:
        raise ValueError("a line needs at least two points")
    slope, intercept = np.polyfit(x, v, 1)
    if inner:
        residual = v - (slope * x + intercept)
        intercept += min(0.0, float(residual.min())) if inner > 0 else max(0.0, float(residual.max()))
    return float(slope), float(intercept)


def linear_basin(com_x, forward, backward, inner: bool = True) -> HalfPlanes | None:
    """Half-planes of the linearised basin from BSB points; None if fewer than two points are known.

    `forward`, `backward`: the boundary velocities at `com_x` (forward > 0, backward < 0), NaN where
    the BSB problem had no solution. With `inner`, each line is moved inside every point it fits, so
    a state in the half-planes is inside the sampled basin at every sampled CoM X (the constraint
    stays a sufficient condition, paper Sec. 6.1); otherwise the lines are plain least squares.
    """
    x = np.asarray(com_x, dtype=float)
    fwd, bwd = np.asarray(forward, dtype=float), np.asarray(backward, dtype=float)
    known = np.isfinite(fwd) & np.isfinite(bwd)
    if known.sum() < 2:
        return None
    a, b = fit_line(x[known], fwd[known], +1 if inner else 0)
    c, d = fit_line(x[known], bwd[known], -1 if inner else 0)
    normals = np.array([[-a, 1.0], [c, -1.0], [1.0, 0.0], [-1.0, 0.0]])
    offsets = np.array([b, -d, x[known].max(), -x[known].min()])
    return HalfPlanes(normals, offsets)
