"""The joint controller: the plan's feed-forward torques plus PD on the joint error, clipped to the
actuator limits, updated at the servo rate and held in between (paper Sec. 8: the solution
trajectory tracked by the servos' PID).

Pure functions of arrays; `run` calls them once per servo period.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SERVO_RATE = 2000.0
"""Hz. The rate at which the torque command is recomputed (zero-order hold in between): every
integration step (`mjcf.TIMESTEP`). A stated choice; at 1 kHz the hold destabilised the lightest
joints of the `ideal` variant, which has no servo armature (measured: the OP3 at 0.6 kg, hip 0.19 m,
k = 0.8 tipped at 1 kHz and balanced at 2 kHz)."""
KP = 21.1
"""N m/rad, the position gain of every joint: the OP3 servo gain of the MuJoCo Menagerie model
(shared/op3/mujoco_facts.md). Uniform, like real servos: a gain scaled to each joint's own inertia
fails, because the ankles of a standing robot carry the whole body (about 10 N m/rad of gravity
stiffness to overcome) through a tiny joint inertia (3.5e-4 kg m^2 without armature)."""


def gains(inertia: np.ndarray, kp: float = KP) -> tuple[np.ndarray, np.ndarray]:
    """PD gains (kp, kd) per joint: kp uniform, kd critically damping each joint's own inertia
    (diagonal of the mass matrix at the start pose, armature included). A uniform kd would be
    unstable on the lightest joint (the head, 2.2e-4 kg m^2, at the servo rate) or too weak on the
    heaviest; critical damping of kp on the inertia keeps kd/I * period below 1 on every joint."""
    inertia = np.asarray(inertia, dtype=float)
    return np.full_like(inertia, kp), 2.0 * np.sqrt(kp * inertia)


@dataclass(frozen=True)
class TorqueLimits:
    """|tau| <= torque; with `hexagon`, also |tau/torque + qdot/speed| <= 1: the motoring quadrants
    cut by the line from stall torque to no-load speed (the OP3's hexagon, problems/op3_bsb.py). The
    reduced mechanism's NLP has box limits (models/reduced.py), so its simulation clips to the box."""

    torque: float
    speed: float = 4.82
    hexagon: bool = False


def torque_bounds(qdot: np.ndarray, limits: TorqueLimits):
    """Lower and upper torque bounds at joint speeds `qdot` (scalars for the box)."""
    tau = limits.torque
    if not limits.hexagon:
        return -tau, tau
    shift = qdot * (tau / limits.speed)
    lo = np.maximum(-tau, -tau - shift)
    return lo, np.maximum(np.minimum(tau, tau - shift), lo)  # beyond no-load speed the bounds meet: full braking


def command(tau_ff: np.ndarray, q_ref: np.ndarray, qd_ref: np.ndarray, q: np.ndarray, qd: np.ndarray,
            limits: TorqueLimits, kp: np.ndarray, kd: np.ndarray) -> np.ndarray:
    """Joint torques: feed-forward plus PD on the tracking error, clipped to the limits at `qd`."""
    tau = tau_ff + kp * (q_ref - q) + kd * (qd_ref - qd)
    lo, hi = torque_bounds(qd, limits)
    return np.minimum(np.maximum(tau, lo), hi)
