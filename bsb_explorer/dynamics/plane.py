"""The sagittal plane: the one place where the URDF frame meets the paper frame.

URDF (REP-103): x forward, y left, z up; sagittal rotations are about y.
Paper: X forward, Y up, rotations about Z = X x Y, which is the URDF's -y.
So a point (x, y, z) is (X, Y) = (x, z), and a counterclockwise paper angle is a rotation about -y.
Every sagittal revolute joint of the project's models uses the axis -y, so that its URDF angle and
its paper angle are the same number.
"""

from __future__ import annotations

import numpy as np

PITCH_AXIS_URDF = (0.0, -1.0, 0.0)
"""URDF axis of a revolute joint whose positive angle is counterclockwise in the paper frame."""

PAPER_Z_IN_URDF = np.array(PITCH_AXIS_URDF)


def to_paper(xyz) -> np.ndarray:
    """A URDF point or direction (x, y, z) as the paper's (X, Y); the lateral y is dropped."""
    return np.array([xyz[0], xyz[2]], dtype=float)


def to_urdf(xy, lateral: float = 0.0) -> tuple[float, float, float]:
    """A paper point (X, Y) as a URDF point, `lateral` metres to the robot's left."""
    return (float(xy[0]), float(lateral), float(xy[1]))


def angle_of(rotation: np.ndarray) -> float:
    """The paper angle (counterclockwise about Z) of a URDF rotation about the y axis."""
    rotation = np.asarray(rotation)
    if abs(rotation[1, 1] - 1.0) > 1e-9:
        raise ValueError("rotation is not about the lateral axis: not a sagittal-plane placement")
    return float(np.arctan2(rotation[2, 0], rotation[0, 0]))


def revolute_sign(axis_urdf) -> float:
    """+1 if a URDF revolute axis turns counterclockwise in the paper frame, -1 if clockwise."""
    axis = np.asarray(axis_urdf, dtype=float)
    if abs(abs(float(axis @ PAPER_Z_IN_URDF)) - 1.0) > 1e-9:
        raise ValueError(f"revolute axis {axis} is not lateral: not a sagittal joint")
    return float(np.sign(axis @ PAPER_Z_IN_URDF))


def prismatic_direction(axis_urdf) -> np.ndarray:
    """The paper direction (X, Y) of a URDF prismatic axis lying in the sagittal plane."""
    axis = np.asarray(axis_urdf, dtype=float)
    if abs(axis[1]) > 1e-9:
        raise ValueError(f"prismatic axis {axis} leaves the sagittal plane")
    return to_paper(axis)


def force_to_urdf(force_xy, moment_z: float) -> tuple[np.ndarray, np.ndarray]:
    """A paper force (X, Y) and moment about Z as URDF 3-vectors (force, moment)."""
    return np.array(to_urdf(force_xy)), moment_z * PAPER_Z_IN_URDF


def momentum_to_paper(linear_urdf, angular_urdf) -> tuple[np.ndarray, float]:
    """URDF linear and angular momentum as the paper's (L_X, L_Y) and H_Z."""
    return to_paper(linear_urdf), float(np.asarray(angular_urdf) @ PAPER_Z_IN_URDF)
