"""Lift-and-hold and lift-and-release of the OP3 with a BSB threshold (paper Sec. 6 and 8).

A task is two NLPs solved one after the other, as in the paper, and joined by continuity of q and
qdot at T1 (`lifting_phases`):
- squat-to-stand on [0, T1]: minimise the integral of ||tau||^2 (eq. 17) from the squat at rest
  (eq. 18) to the standing pose (eq. 19-20), with the threshold at T1 (eq. 24 hold: the total CoM;
  eq. 25 release: the robot's own CoM) built from the stabilisation phase itself
  (`lifting_basin`), or, for the baseline, a CoP margin on both soles instead;
- stabilisation on [T1, T2]: from the state reached at T1, come to rest (eq. 21) with the CoM over
  the feet and not crouched (eq. 22, hold) or back in the squat (eq. 23, release). For the release
  the object leaves the model at T1: q and qdot are continuous, the total CoM jumps.
  This phase is a feasibility problem in the paper; it minimises the same effort here only to pick
  one trajectory among the feasible ones, which does not change whether one exists.

The squat-to-stand NLP has several local optima, and its cost depends on the spline resolution, so
it is solved from several initial guesses (`GUESSES`: the cold blend between the two rests, a
quasi-static lift through balanced upright poses, a fast lift that arrives moving) at two knot
spacings; each optimum is followed by its own stabilisation. A result reports every optimum
(`optima`) and carries the best feasible one at the fine spacing as its solution.

Standing pose: the paper's standing CoM Y (0.245 m) "corresponds to" the hip height 0.19 m of its
BSB poses. This model has different link masses (3.38 kg, the paper's breakdown, not its 3.5 kg
total), so the hip height is what is kept: the standing pose is the BSB pose at hip height 0.19 m
with the task's CoM X, which is what makes the BSB constraint at T1 valid (Sec. 6.2, last
paragraph). Its CoM Y comes out at 0.250 m (0.6 kg).
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from bsb_explorer.analysis.basin import HalfPlanes
from bsb_explorer.models import op3, op3_pose
from bsb_explorer.problems import lifting_phases as phases
from bsb_explorer.problems import op3_formulation as formulation
from bsb_explorer.problems.lifting_basin import After, half_planes, phase_basin, rays, stabilise
from bsb_explorer.problems.lifting_phases import MOVING
from bsb_explorer.problems.lifting_settings import (
    COP_MARGIN,
    GUESSES,
    KNOT_SPACINGS,
    REPORT_SAMPLES,
    SQUAT_HIP_HEIGHT,
    STAND_HIP_HEIGHT,
    TASKS,
    settings,
)

Task = Literal["hold", "release"]
Constraint = Literal["bsb", "cop-margin"]
HULL_TOL = 1e-6
"""How far (rad/s, m/s; in the hull coordinates) an arrival may lie off the threshold's hull and still
count as in it (IPOPT meets equalities to about 1e-8)."""


def basin_mass(task: Task, mass: float) -> float:
    """The object mass of the BSB the task is judged against: its own, or 0 for the release, whose
    threshold is on the robot's CoM without the object (eq. 25)."""
    return 0.0 if TASKS[task].release else float(mass)


# --- initial guesses of the squat-to-stand ---------------------------------------------------------
def guess_path(name: str, task: Task, mass: float, n: int) -> np.ndarray:
    """n control points of the free coordinates from the squat to the standing pose.

    "blend": a smoothstep between the two poses; "quasi-static": through the balanced upright poses
    of rising hip height and CoM X (monotonic, arms forward), on the same smoothstep; "fast": the
    blend on u = s^2, so it arrives at full speed."""
    spec = TASKS[task]
    s = np.linspace(0.0, 1.0, n)
    smooth = 3 * s**2 - 2 * s**3
    if name == "quasi-static":
        return np.array([op3_pose.initial_pose(SQUAT_HIP_HEIGHT + u * (STAND_HIP_HEIGHT - SQUAT_HIP_HEIGHT), 0.0,
                                               mass, spec.squat_com_x + u * (spec.stand_com_x - spec.squat_com_x))["z"]
                         for u in smooth])
    u = {"blend": smooth, "fast": s**2}[name][:, None]
    squat = np.asarray(op3_pose.initial_pose(SQUAT_HIP_HEIGHT, 0.0, mass, spec.squat_com_x)["z"])
    stand = np.asarray(op3_pose.initial_pose(STAND_HIP_HEIGHT, 0.0, mass, spec.stand_com_x)["z"])
    return squat + u * (stand - squat)


# --- one optimum -----------------------------------------------------------------------------------
def _phase_trajectory(ph: phases.Phase, x, t0: float, duration: float, mass: float) -> dict:
    """One phase on the report grid, with the OP3 solve's trajectory keys, the robot's own CoM and
    the object mass of every frame."""
    s = ph.spline.sample_times(REPORT_SAMPLES)
    values = ph.evaluate(x, duration, mass, s)
    traj = formulation.trajectory(values, t0 + duration * s)
    robot = ph.evaluate(x, duration, 0.0, s)
    traj["robot_com"], traj["robot_com_vel"] = robot["com"].tolist(), robot["com_vel"].tolist()
    traj["object_mass"] = [float(mass)] * len(s)
    return traj


def _join(parts: list[dict]) -> dict:
    """One trajectory from consecutive phase trajectories (T1 appears twice: the state may jump)."""
    out = {k: parts[0][k] for k in ("joint_names", "tau_names")}
    for key in ("t", "q", "qdot", "qddot", "tau", "com", "com_vel", "robot_com", "robot_com_vel", "object_mass"):
        out[key] = [row for p in parts for row in p[key]]
    out["phase"] = [i for i, p in enumerate(parts) for _ in p["t"]]
    out["contacts"] = [{"frame": c["frame"],
                        **{k: [row for p in parts for row in p["contacts"][i][k]] for k in ("force", "moment", "cop")}}
                       for i, c in enumerate(parts[0]["contacts"])]
    return out


def _cop_range(traj: dict) -> list[float]:
    """Smallest and largest CoP X (from its sole centre) of both feet over a trajectory."""
    cops = np.array([c["cop"] for c in traj["contacts"]], dtype=float)
    return [float(cops.min()), float(cops.max())]


def _not_attempted(name: str, why: str) -> dict:
    return {"name": name, "status": why, "success": False, "iterations": 0, "solve_time_s": 0.0, "cost": None}


def hull_coordinates(ray: np.ndarray, zd) -> tuple[list[float], float]:
    """(a, b) with zd ~ a zd_forward + b zd_backward (least squares on the moving coordinates) and the
    residual's largest entry."""
    ab, *_ = np.linalg.lstsq(ray[MOVING], np.asarray(zd)[MOVING], rcond=None)
    return ab.tolist(), float(np.abs(ray[MOVING] @ ab - np.asarray(zd)[MOVING]).max())


def lift(task: Task, mass: float, constraint: Constraint, basin: dict, guess: str, spacing: float) -> dict:
    """One local optimum of the squat-to-stand from initial guess `guess` at knot spacing `spacing`,
    followed by its stabilisation: {"guess", "knot_spacing", "intervals", "phases", "feasible", "cost",
    "standing_state", "cop_range", "controls", "trajectory"}."""
    spec = TASKS[task]
    planes: HalfPlanes = basin["planes"]
    ray = basin["rays"]
    ph = phases.phase("squat_to_stand", phases.intervals(spec.t1, spacing))
    path = guess_path(guess, task, mass, ph.n)
    plo, phi, alo, ahi = b = phases.box(ph)
    plo[:3], phi[:3] = path[0], path[0]  # at rest in the squat: q, qdot, qddot at 0 (eq. 18)
    plo[-1], phi[-1] = path[-1], path[-1]  # standing CoM and arms at T1 (eq. 19-20)
    margin = COP_MARGIN if constraint == "cop-margin" else op3.SOLE_TOE
    # foot 1's CoP is heel + alpha5 fl: |CoP| <= margin bounds alpha5's control points (convex hull)
    alo[:, 2], ahi[:, 2] = ((c - op3.SOLE_HEEL) / op3.FOOT_LENGTH for c in (-margin, margin))
    params = {"duration": spec.t1, "mass": mass, "judged_mass": basin_mass(task, mass), "normals": planes.normals,
              "offsets": planes.offsets, "cop_margin": margin, "rays": ray}
    bounds = ({"level_arrival": (-np.inf, np.inf), "arrival_rays": (0.0, 0.0), "arrival_hull": (-np.inf, 1.0)}
              if constraint == "bsb" else {"bsb": (-np.inf, np.inf)})
    x1, stats1 = phases.solve(ph, ph.join(path, np.full((ph.n, 3), 0.5)), b, params, bounds)
    traj1 = _phase_trajectory(ph, x1, 0.0, spec.t1, mass)
    out = {"guess": guess, "knot_spacing": spacing, "intervals": ph.spline.n_ctrl - ph.spline.degree}
    parts, zd1 = [traj1], ph.end_velocity(x1, spec.t1)
    stats1 = {k: v for k, v in stats1.items() if k != "extra"}
    ph1 = {"name": "squat_to_stand", **stats1, "cop_range": _cop_range(traj1)}
    out["controls"] = [{"P": m.tolist(), "A": a.tolist()} for m, a in [ph.split(x1)]]
    if not stats1["success"]:
        out["phases"] = [ph1, _not_attempted("stabilisation", "Not_Attempted")]
    else:
        after = After(task, mass)
        x2, stats2 = stabilise(after, ph.split(x1)[0][-1], zd1, basin["starts"])
        ph2 = {"name": "stabilisation", **{k: v for k, v in stats2.items() if k != "extra"}}
        if x2 is not None:
            traj2 = _phase_trajectory(after.phase, x2, spec.t1, after.duration, after.phase_mass)
            ph2["cop_range"] = _cop_range(traj2)
            parts.append(traj2)
            out["controls"].append(dict(zip("PA", (m.tolist() for m in after.phase.split(x2)))))
        out["phases"] = [ph1, ph2]
    out["feasible"] = all(p["success"] for p in out["phases"])
    out["cost"] = ph1["cost"]
    out["cop_range"] = ph1["cop_range"]
    which = "robot_com" if spec.release else "com"
    x, v = traj1[which][-1][0], traj1[f"{which}_vel"][-1][0]
    hull, off = hull_coordinates(ray, zd1)
    out["standing_state"] = {
        "com_x": x, "com_xdot": v, "com": "robot" if spec.release else "total",
        "inside_bsb": planes.contains([x, v]), "bsb_velocity_range": planes.velocity_bounds(x),
        "hull": hull, "in_hull": bool(off <= HULL_TOL and min(hull) >= -HULL_TOL and sum(hull) <= 1 + HULL_TOL),
        "total_com_x": traj1["com"][-1][0], "total_com_xdot": traj1["com_vel"][-1][0]}
    out["trajectory"] = _join(parts)
    return out


# --- the task -------------------------------------------------------------------------------------
def task_basin(task: Task, mass: float) -> dict:
    """The threshold of one task: its phase basin's points, half-planes and rays (`lifting_basin`), and
    the BSB points' solutions at the standing pose (warm starts of the stabilisation)."""
    points = phase_basin(task, float(mass))
    starts = points["solutions"][points["stand_offsets"].index(0.0)]
    shown = {k: v for k, v in points.items() if k != "solutions"}
    return {"points": shown, "planes": half_planes(points), "rays": rays(points), "starts": starts}


def _optimum_row(o: dict) -> dict:
    """What the optima table reports of one optimum (and the trajectory the page draws and plays)."""
    st = o["standing_state"]
    return {"guess": o["guess"], "intervals": o["intervals"], "knot_spacing": o["knot_spacing"], "cost": o["cost"],
            "status": o["phases"][0]["status"], "lift_success": o["phases"][0]["success"],
            "stabilisation_status": o["phases"][1]["status"],
            "arrival_com_x": st["com_x"], "arrival_com_xdot": st["com_xdot"], "inside_basin": st["inside_bsb"],
            "in_hull": st["in_hull"], "stabilisation_feasible": o["phases"][1]["success"],
            "start_gap": o["phases"][1].get("start_gap"), "cop_range": o["cop_range"], "feasible": o["feasible"],
            "solve_time_s": sum(p["solve_time_s"] for p in o["phases"]), "trajectory": o["trajectory"]}


def solve_task(task: Task, mass: float, constraint: Constraint, guesses=GUESSES, spacings=KNOT_SPACINGS) -> dict:
    """Solve one lifting task (paper Sec. 6.2, 8) from every guess at every knot spacing; never raises
    for an infeasible task. The solution is the cheapest feasible optimum at the finest spacing (the
    cheapest one there, infeasible, if none is feasible); `optima` lists them all."""
    spec = TASKS[task]
    result = {"model": "lifting", "velocity": None, "T1": spec.t1, "T2": spec.t2, "settings": settings()}
    try:
        basin = task_basin(task, mass)
    except ValueError as err:  # no standing or squat pose for this mass
        phases_ = [_not_attempted("squat_to_stand", "Initial_Pose_Infeasible"),
                   _not_attempted("stabilisation", "Not_Attempted")]
        return _summary(result, {"phases": phases_, "cost": None, "standing_state": None, "cop_range": None,
                                 "trajectory": None, "feasible": False}, [], error=str(err))
    planes = basin["planes"]
    result["basin"] = {"mass": basin_mass(task, mass), "hip_height": STAND_HIP_HEIGHT,
                       "com": "robot" if spec.release else "total", "points": basin["points"],
                       "half_planes": planes.to_dict() if planes else None,
                       "rays": None if basin["rays"] is None else basin["rays"].T.tolist()}
    if planes is None or basin["rays"] is None:
        phases_ = [_not_attempted("squat_to_stand", "Basin_Empty"), _not_attempted("stabilisation", "Not_Attempted")]
        return _summary(result, {"phases": phases_, "cost": None, "standing_state": None, "cop_range": None,
                                 "trajectory": None, "feasible": False}, [])
    optima = [lift(task, mass, constraint, basin, g, s) for s in spacings for g in guesses]
    finest = [o for o in optima if o["knot_spacing"] == min(spacings) and o["phases"][0]["success"]]
    feasible = [o for o in finest if o["feasible"]]
    chosen = min(feasible or finest or optima[:1], key=lambda o: o["cost"] if o["cost"] is not None else np.inf)
    return _summary(result, chosen, optima)


def _summary(result: dict, chosen: dict, optima: list[dict], error: str | None = None) -> dict:
    """The result dict: the chosen optimum's phases, cost, standing state and trajectory, and every optimum."""
    ph = chosen["phases"]
    out = {**result, "phases": ph, "feasible": chosen["feasible"], "success": chosen["feasible"],
           "status": ph[-1]["status"] if ph[0]["success"] else ph[0]["status"],
           "iterations": sum(p["iterations"] for p in ph), "solve_time_s": sum(p["solve_time_s"] for p in ph),
           "cost": chosen["cost"], "standing_state": chosen["standing_state"], "cop_range": chosen["cop_range"],
           "trajectory": chosen["trajectory"], "guess": chosen.get("guess"), "intervals": chosen.get("intervals"),
           "optima": [{**_optimum_row(o), "chosen": o is chosen} for o in optima]}
    if "controls" in chosen:
        out["controls"] = chosen["controls"]
    if error:
        out["error"] = error
    return out
