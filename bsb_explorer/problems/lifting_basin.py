"""The threshold a lifting task is held to at T1, built from the phase it guards (paper Sec. 6.1-6.2).

The paper's sufficient condition needs the basin imposed at T1 to be a set of states from which the
stabilisation that follows comes to rest. So each task's basin is made of BSB points of its own
stabilisation phase (`lifting_phases`, "stabilisation"): from the standing pose (hip height 0.19 m,
upright, arms forward and level, neck fixed) at a few total CoM X around the task's, the largest
forward and backward CoM X velocity of the phase's CoM (total for the hold, the robot's own for the
release, eq. 24-25) from which every joint comes to rest within T2 - T1 with eq. 22 (hold) or
eq. 23 (release), the start's CoM Y velocity zero as the lift leaves it (eq. 19), and the joint
ranges, clearance and limits of every other OP3 problem. Lines through those points, moved inside
them (`analysis.basin.linear_basin`), bound the CoM state.

A CoM state alone is not enough: balance also depends on the joint velocities (the paper's remark in
Sec. 8.1). Measured on the hold (0.6 kg): this basin allows 0.349 m/s at the standing CoM X, with the
joint velocities of its own BSB point, while the least-effort lift pinned to arrive at 0.15 m/s
could not be stabilised. So the threshold also holds the arrival's joint velocities to what the
basin was computed with: the hull of rest and the two BSB points' starting velocities at the
standing pose (`rays`). Its corners are stabilisable by construction (rest in a balanced pose; the
BSB solutions themselves); `check_basin` probes states inside and just outside, on the rays and
inside the hull, with the same stabilisation the lift is followed by.
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass

import numpy as np

from bsb_explorer.analysis.basin import HalfPlanes, linear_basin
from bsb_explorer.models import op3, op3_pose
from bsb_explorer.problems import lifting_phases as phases
from bsb_explorer.problems.lifting_phases import MOVING, StabilisationGoal
from bsb_explorer.problems.lifting_settings import (
    BASIN_OFFSETS,
    CHECK_HULL,
    CHECK_MARGIN,
    EFFORT_REGULARISATION,
    FEASIBLE_TOL,
    FINAL_COM_Y_MIN,
    GAP_WEIGHT,
    KNOT_SPACING,
    SQUAT_HIP_HEIGHT,
    STAND_HIP_HEIGHT,
    TASKS,
)


@dataclass(frozen=True)
class After:
    """The stabilisation phase of one task and object mass: what follows T1."""

    task: str
    mass: float

    @property
    def spec(self):
        return TASKS[self.task]

    @property
    def duration(self) -> float:
        return self.spec.t2 - self.spec.t1

    @property
    def phase_mass(self) -> float:
        """The object mass in this phase: gone for the release (the CoM judged is the robot's)."""
        return 0.0 if self.spec.release else float(self.mass)

    @property
    def phase(self) -> phases.Phase:
        return phases.phase("stabilisation", phases.intervals(self.duration, KNOT_SPACING))

    def squat(self) -> np.ndarray:
        return np.asarray(op3_pose.initial_pose(SQUAT_HIP_HEIGHT, 0.0, self.mass, self.spec.squat_com_x)["z"])

    def stand(self, offset: float = 0.0) -> np.ndarray:
        """The standing pose at T1 with the total CoM X moved by `offset` from the task's (eq. 19-20)."""
        return np.asarray(op3_pose.initial_pose(STAND_HIP_HEIGHT, 0.0, self.mass,
                                                self.spec.stand_com_x + offset)["z"])

    def final_bounds(self) -> dict[str, tuple]:
        if self.spec.release:
            z = self.squat()[MOVING]
            return {"final_pose": (z, z)}  # eq. 23
        return {"final_com_x": (-op3.FOOT_LENGTH / 2, op3.FOOT_LENGTH / 2),  # eq. 22 with sl = 0
                "final_com_y": (FINAL_COM_Y_MIN, np.inf)}

    def guess(self, z0, zd0=None) -> np.ndarray:
        """A cold start: at rest where it starts (hold), or easing back into the squat (release)."""
        ph = self.phase
        u = np.linspace(0.0, 1.0, ph.n)[:, None]
        path = z0 + (3 * u**2 - 2 * u**3) * (self.squat() - z0) if self.spec.release else np.tile(z0, (ph.n, 1))
        if zd0 is not None:
            path[1] = ph.second_point(z0, zd0, self.duration)
        return ph.join(path, np.full((ph.n, 3), 0.5))

    def start_state(self, x) -> tuple[float, float]:
        """CoM X and X velocity of the phase's CoM at its start."""
        v = self.phase.evaluate(x, self.duration, self.phase_mass, np.array([0.0]))
        return float(v["com"][0, 0]), float(v["com_vel"][0, 0])

    def run(self, x0, z0, goal: StabilisationGoal, second=None, level_start: bool = True):
        """One solve from pose `z0`; `second` pins the second control point (the start velocity)."""
        ph = self.phase
        plo, phi, alo, ahi = b = phases.box(ph)
        plo[0], phi[0] = z0, z0
        if second is not None:
            plo[1], phi[1] = second, second
        bounds = self.final_bounds()
        if level_start:
            bounds["start_com_ydot"] = (0.0, 0.0)
        params = {"duration": self.duration, "mass": self.phase_mass, "start_mass": self.mass, **goal.params()}
        return phases.solve(ph, x0, b, params, bounds)


def stabilise(after: After, z1, zd1, starts=()) -> tuple[np.ndarray | None, dict]:
    """The stabilisation from the state (z1, zd1) at T1 (q and qdot continuous).

    First the start velocities nearest to zd1 are found (a problem that always has a solution), from
    the cold guess and then from each of `starts` (control points of other stabilisations from z1,
    such as the basin's own BSB points) until one matches to FEASIBLE_TOL; only then is the phase
    solved with zd1 pinned, from that solution. A local solver can miss a narrow feasible set from
    one start: the BSB points' own neighbourhoods were missed from the cold guess at 1 % below them.
    Returns the pinned solution (None if the state cannot be stabilised) and its outcome, with
    `start_gap`, the smallest largest difference between zd1 and a nearest start (rad/s or m/s)."""
    zd1 = np.asarray(zd1, dtype=float)
    ph = after.phase
    pinned = ph.second_point(z1, zd1, after.duration)
    goal = StabilisationGoal(effort=EFFORT_REGULARISATION, gap=GAP_WEIGHT, target=tuple(zd1))
    iterations, elapsed, best = 0, 0.0, None
    for x0 in [after.guess(z1, zd1), *starts]:
        P, A = ph.split(x0)
        P = P.copy()
        P[1] = pinned
        near, first = after.run(ph.join(P, A), z1, goal, level_start=False)
        iterations, elapsed = iterations + first["iterations"], elapsed + first["solve_time_s"]
        gap = float(np.abs(ph.start_velocity(near, after.duration) - zd1)[MOVING].max()) if first["success"] else np.inf
        if best is None or gap < best[2]:
            best = (near, first, gap)
        if gap <= FEASIBLE_TOL:
            break
    near, first, gap = best
    if gap > FEASIBLE_TOL:
        status = first["status"] if not first["success"] else "Infeasible_Start"
        return None, {**first, "status": status, "success": False, "cost": None, "start_gap": gap,
                      "iterations": iterations, "solve_time_s": elapsed}
    x, out = after.run(near, z1, StabilisationGoal(effort=1.0), second=pinned, level_start=False)
    out = {**out, "iterations": out["iterations"] + iterations, "solve_time_s": out["solve_time_s"] + elapsed,
           "start_gap": gap}
    return (x if out["success"] else None), out


@functools.cache
def phase_basin(task: str, mass: float, offsets: tuple[float, ...] = BASIN_OFFSETS) -> dict:
    """The task's BSB points under its stabilisation phase's conditions, in `offsets` order:
    {"mass", "com", "hip_height", "duration", "stand_offsets", "com_x", "forward", "backward",
    "start_velocity": {direction: [free-coordinate velocities, ...]}, "status", "solutions" (per pose,
    the control points of its solved BSB points: warm starts of `stabilise`), "solve_time_s"}, CoM X
    and velocities of the phase's CoM, None where the phase has no solution. Cached per process (the
    hold and its CoP-margin baseline share one)."""
    after = After(task, mass)
    start = time.perf_counter()
    out = {"mass": after.phase_mass, "com": "robot" if after.spec.release else "total",
           "hip_height": STAND_HIP_HEIGHT, "duration": after.duration, "stand_offsets": list(offsets),
           "com_x": [], "forward": [], "backward": [], "start_velocity": {"forward": [], "backward": []},
           "status": {"forward": [], "backward": []}, "solutions": []}
    warm = {"forward": None, "backward": None}
    for offset in offsets:
        z0 = after.stand(offset)
        out["com_x"].append(after.start_state(after.guess(z0))[0])
        out["solutions"].append([])
        for direction in ("forward", "backward"):
            x, res = after.run(warm[direction] if warm[direction] is not None else after.guess(z0), z0,
                               StabilisationGoal(push=-1.0 if direction == "forward" else 1.0))
            ok = res["success"]
            warm[direction] = x if ok else warm[direction]
            out[direction].append(after.start_state(x)[1] if ok else None)
            out["start_velocity"][direction].append(after.phase.start_velocity(x, after.duration).tolist()
                                                    if ok else None)
            out["status"][direction].append(res["status"])
            if ok:
                out["solutions"][-1].append(x.tolist())
    out["solve_time_s"] = time.perf_counter() - start
    return out


def half_planes(points: dict) -> HalfPlanes | None:
    """The linearised (inner) basin of BSB points {"com_x", "forward", "backward"}, None if fewer than
    two CoM X have both bounds."""
    def arr(v):
        return np.array([np.nan if x is None else x for x in v], dtype=float)

    return linear_basin(points["com_x"], arr(points["forward"]), arr(points["backward"]), inner=True)


def rays(points: dict, offset: float = 0.0) -> np.ndarray | None:
    """The two BSB points' starting velocities (free coordinates x 2: forward, backward) at the
    standing pose of `offset`, None unless both were solved."""
    i = points["stand_offsets"].index(offset)
    pair = [points["start_velocity"][d][i] for d in ("forward", "backward")]
    return None if None in pair else np.array(pair).T


def check_basin(task: str, mass: float, margin: float = CHECK_MARGIN) -> dict:
    """States probed with the task's stabilisation: at every basin CoM X, `margin` m/s inside and
    outside each linearised boundary and halfway to it, with the joint velocities of that side's BSB
    point scaled to the state's CoM velocity (on a ray); at the standing CoM X also the hull's
    interior (CHECK_HULL). {"task", "mass", "basin", "half_planes", "margin", "samples": [{"com_x",
    "com_xdot", "inside_basin", "stabilisation_feasible", "arrival", "start_gap"}], "sufficient",
    "tight"}: sufficient when every state inside is stabilisable, tight when none just outside is."""
    after = After(task, mass)
    points = phase_basin(task, float(mass))
    planes = half_planes(points)
    if planes is None:
        raise ValueError(f"the {task} task's stabilisation has no basin at {mass} kg")
    samples = []

    def sample(offset, x, a, b, arrival):
        ray = rays(points, offset)
        v = a * points["forward"][i] + b * points["backward"][i]
        stab, res = stabilise(after, after.stand(offset), ray @ [a, b], points["solutions"][i])
        samples.append({"com_x": x, "com_xdot": v, "inside_basin": planes.contains([x, v]) and a + b <= 1 + 1e-12,
                        "stabilisation_feasible": stab is not None, "arrival": arrival, "hull": [a, b],
                        "start_gap": res["start_gap"], "status": res["status"]})

    for i, (offset, x) in enumerate(zip(points["stand_offsets"], points["com_x"])):
        bounds = planes.velocity_bounds(x)
        if bounds is None or rays(points, offset) is None:
            continue
        vf, vb = points["forward"][i], points["backward"][i]
        for v in (bounds[0] - margin, bounds[0] + margin, 0.5 * bounds[0], 0.5 * bounds[1],
                  bounds[1] - margin, bounds[1] + margin):
            sample(offset, x, max(v / vf, 0.0), max(v / vb, 0.0), "ray")
        if offset == 0.0:
            for a, b in CHECK_HULL:
                sample(offset, x, a, b, "hull")
    inside = [s for s in samples if s["inside_basin"]]
    outside = [s for s in samples if not s["inside_basin"]]
    shown = {k: v for k, v in points.items() if k != "solutions"}
    return {"task": task, "mass": float(mass), "basin": shown, "half_planes": planes.to_dict(), "margin": margin,
            "samples": samples, "sufficient": all(s["stabilisation_feasible"] for s in inside),
            "tight": not any(s["stabilisation_feasible"] for s in outside)}
