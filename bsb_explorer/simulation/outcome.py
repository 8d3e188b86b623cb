"""Outcome of one simulated push, from its recorded signals, with stated physical thresholds.

- `tipped`: a sole edge (heel or toe) rises more than TIP_HEIGHT above where it stood: the foot
  rotated about the other edge, so the contact changed (the BSB assumes flat feet throughout).
- `slipped`: a sole centre slides more than SLIP_DISTANCE along the ground.
- `fell`: any body other than the soles touches the ground, or the CoM sinks below FALL_HEIGHT of
  the height the plan has it at that time (a plan may lower a heavy object far: measured, the reduced
  mechanism with 4.5 kg hangs it down to 60 % of the start height in a plan from rest).
- `balanced`: none of these, and at rest at the end (CoM and joints still over the last REST_WINDOW).
- `unsettled`: none of these, but still moving when the simulation ends (not balanced either).
The first of tipping and slipping names the outcome; a fall outranks both. `recovered` says whether
the robot ends upright and at rest whatever happened on the way (a tip that settles back flat).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

TIP_HEIGHT = 0.003
"""m. 'A sole edge lifting a few millimetres' (DESIGN.md): 1.4 degrees of a 0.127 m sole, ten times
the soft contact's uneven sinking when the CoP sits at an edge (about 0.3 mm measured), so only a real
rotation of the foot crosses it."""
SLIP_DISTANCE = 0.003
"""m. A sole centre sliding this far has slid, not crept: quiet standing creeps by micrometres."""
FALL_HEIGHT = 0.6
"""Fraction of the planned CoM height below which the robot has fallen: tracking errors of a recovery
are millimetres to a centimetre in height; a robot toppling loses tens of percent within 0.2 s."""
REST_COM_SPEED = 0.01
"""m/s. CoM speed below which the robot is at rest."""
REST_JOINT_SPEED = 0.05
"""rad/s. Largest joint speed at rest."""
REST_WINDOW = 0.2
"""s. How long the end of the run must be at rest to count as static."""


@dataclass
class Record:
    """Signals of one run on the servo grid (rows: times)."""

    t: np.ndarray
    q: np.ndarray
    com: np.ndarray  # (X, Y)
    com_vel: np.ndarray
    edges: np.ndarray  # heights above their start of every sole's heel and toe, (times, 2 x soles)
    sole_x: np.ndarray  # sole centre X minus its start, (times, soles)
    tilt: np.ndarray  # sole angles, rad, (times, soles)
    other_contact: np.ndarray  # bool: a non-sole body touches the ground
    joint_speed: np.ndarray  # largest |qdot| of the actuated joints
    diverged: bool = False
    com_planned: np.ndarray | None = None  # the plan's CoM height (None: the height at the push)


def _first(mask: np.ndarray, t: np.ndarray) -> float | None:
    idx = np.flatnonzero(mask)
    return float(t[idx[0]]) if idx.size else None


def settle_time(rec: Record) -> float | None:
    """The time from which the robot stays at rest until the end, or None."""
    moving = (np.hypot(*rec.com_vel.T) >= REST_COM_SPEED) | (rec.joint_speed >= REST_JOINT_SPEED)
    if moving[-1]:
        return None
    last = np.flatnonzero(moving)
    return float(rec.t[last[-1] + 1]) if last.size else float(rec.t[0])


def classify(rec: Record) -> dict:
    """Outcome, the times of its events and the summary numbers of a run."""
    t = rec.t
    planned = rec.com[0, 1] if rec.com_planned is None else rec.com_planned
    lifted = rec.edges > TIP_HEIGHT
    events = {
        "tipped": _first(lifted.any(axis=1), t),
        "slipped": _first((np.abs(rec.sole_x) > SLIP_DISTANCE).any(axis=1), t),
        "fell": _first(rec.other_contact | (rec.com[:, 1] < FALL_HEIGHT * planned), t),
    }
    if rec.diverged and events["fell"] is None:
        events["fell"] = float(t[-1])  # the integrator blew up: the contact was lost violently
    settle = settle_time(rec)
    at_rest = settle is not None and t[-1] - settle >= REST_WINDOW
    if events["fell"] is not None:
        outcome = "fell"
    elif events["tipped"] is not None or events["slipped"] is not None:
        outcome = min((e for e in ("tipped", "slipped") if events[e] is not None), key=lambda e: events[e])
    else:
        outcome = "balanced" if at_rest else "unsettled"
    state = np.c_[lifted, rec.other_contact]  # which contacts are broken, per tick
    changes = int(np.count_nonzero(np.any(state[1:] != state[:-1], axis=1)))
    return {
        "outcome": outcome,
        "balanced": outcome == "balanced",
        "recovered": events["fell"] is None and at_rest and not lifted[-1].any(),
        "events": events,
        "foot_tilt_max": float(np.max(np.abs(rec.tilt))),
        "edge_lift_max": float(np.max(rec.edges)),
        "slide_max": float(np.max(np.abs(rec.sole_x))),
        "contact_changes": changes,
        "settle_time": settle if at_rest else None,
    }
