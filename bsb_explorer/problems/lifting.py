"""Lift-and-hold and lift-and-release of the OP3 with a BSB threshold (paper Sec. 6 and 8).

A task is two NLPs solved one after the other, as in the paper, and joined by continuity of q and
qdot at T1:
- squat-to-stand on [0, T1]: minimise the integral of ||tau||^2 (eq. 17) from the squat at rest
  (eq. 18) to the standing pose (eq. 19-20), with the BSB threshold on the CoM state at T1
  (eq. 24 hold: the total CoM in BSB(m); eq. 25 release: the robot's own CoM in BSB(0)), or, for the
  baseline, a CoP margin on both soles instead of the BSB threshold;
- stabilisation on [T1, T2]: from the state reached at T1, come to rest (eq. 21) with the CoM over
  the feet and not crouched (eq. 22, hold) or back in the squat (eq. 23, release). For the release
  the object leaves the model at T1: q and qdot are continuous, the total CoM jumps.
  This phase is a feasibility problem in the paper; it minimises the same effort here only to pick
  one trajectory among the feasible ones, which does not change whether one exists.

The building blocks are the OP3 BSB problem's (`problems.op3_bsb`): free coordinates of double
stance (trunk X, Y, angle, head, both arms) with closed-form leg IK so the soles never move (eq. 13),
inverse dynamics with the object at the hands, the alpha contact distribution (eq. 4-5) and its
sampled path constraints (eq. 6-8, 14). Here the splines run on normalised time s = t / duration, so
the duration and the object mass are NLP parameters: one solver per phase and interval count
serves the tasks and the baseline. The neck is fixed at 0 (Sec. 6.2).

Standing pose: the paper's standing CoM Y (0.245 m) "corresponds to" the hip height 0.19 m of its
BSB poses. This model has different link masses (3.38 kg, the paper's breakdown, not its 3.5 kg
total), so the hip height is what is kept: the standing pose is the BSB pose at hip height 0.19 m
with the task's CoM X, which is what makes the BSB constraint at T1 valid (Sec. 6.2, last
paragraph). Its CoM Y comes out at 0.250 m (0.6 kg).

The BSB threshold is the linearised basin (`analysis.basin`) of BSB points (forward and backward)
along the CoM X range of the paper's Fig. 9 at hip height 0.19 m, which the caller solves or reads
(`sweeps_op3.stored_basin` or `solve_basin`) and passes in.
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass
from typing import Literal

import casadi as ca
import numpy as np

from bsb_explorer.analysis.basin import HalfPlanes, linear_basin
from bsb_explorer.models import op3, op3_pose
from bsb_explorer.problems import op3_formulation as formulation
from bsb_explorer.problems import op3_settings
from bsb_explorer.problems.bspline import UniformBSpline
from bsb_explorer.problems.lifting_settings import (
    COP_MARGIN,
    FINAL_COM_Y_MIN,
    IPOPT,
    KNOT_SPACING,
    REPORT_SAMPLES,
    SAMPLES,
    SQUAT_HIP_HEIGHT,
    STAND_HIP_HEIGHT,
    TASKS,
    TaskSpec,
    settings,
)

Task = Literal["hold", "release"]
Constraint = Literal["bsb", "cop-margin"]


N_HALF_PLANES = 4
_FREE = [group[0] for group in op3_pose.FREE_COORDINATES]
_HEAD, _PITCH, _ARM = (_FREE.index(n) for n in ("head_tilt", "base_pitch", op3.ARMS[0]))
_MOVING = [k for k in range(len(_FREE)) if k != _HEAD]  # the neck is fixed at 0, so never in a row


# --- the basin --------------------------------------------------------------------------------------
def basin_mass(task: Task, mass: float) -> float:
    """The object mass of the BSB the task is judged against: its own, or 0 for the release, whose
    threshold is on the robot's CoM without the object (eq. 25)."""
    return 0.0 if TASKS[task].release else float(mass)


def basin_half_planes(points: dict) -> HalfPlanes | None:
    """The linearised (inner) basin of BSB points {"com_x", "forward", "backward"} (`sweeps_op3.stored_basin`
    or `solve_basin`), None if fewer than two CoM X have both bounds."""
    def arr(v):
        return np.array([np.nan if x is None else x for x in v], dtype=float)

    return linear_basin(points["com_x"], arr(points["forward"]), arr(points["backward"]), inner=True)


# --- the phase NLPs ---------------------------------------------------------------------------------
class _Rows:
    """Constraint rows g with default bounds, in named blocks whose bounds a solve may replace."""

    def __init__(self) -> None:
        self.exprs: list = []
        self.lo: list[float] = []
        self.hi: list[float] = []
        self.blocks: dict[str, slice] = {}

    def add(self, expr, lower, upper, name: str | None = None) -> None:
        expr = ca.vec(expr)
        n = expr.shape[0]
        if name:
            self.blocks[name] = slice(len(self.lo), len(self.lo) + n)
        self.exprs.append(expr)
        self.lo.extend(np.broadcast_to(lower, n))
        self.hi.extend(np.broadcast_to(upper, n))


@dataclass
class _Phase:
    name: str
    solver: ca.Function
    spline: UniformBSpline
    instant: ca.Function
    lift: ca.Function  # (P, A, duration) -> the lifted sample variables U
    params: tuple[str, ...]
    lbg: np.ndarray
    ubg: np.ndarray
    blocks: dict[str, slice]
    build_time_s: float

    @property
    def n(self) -> int:
        return self.spline.n_ctrl

    def split(self, x) -> tuple[np.ndarray, np.ndarray]:
        """Control points of the free coordinates (n x 5) and of the alphas (n x 3)."""
        x = np.asarray(x, dtype=float).ravel()
        nz, na = len(_FREE), len(formulation.ALPHAS)
        return x[: self.n * nz].reshape(nz, self.n).T, x[self.n * nz: self.n * (nz + na)].reshape(na, self.n).T

    @staticmethod
    def join(P: np.ndarray, A: np.ndarray) -> np.ndarray:
        return np.r_[P.T.ravel(), A.T.ravel()]

    def evaluate(self, x, duration: float, mass: float, s) -> dict[str, np.ndarray]:
        """Every output of the OP3 instant function at normalised times `s` (rows are times)."""
        P, A = self.split(x)
        b0, b1, b2 = (self.spline.basis(s, d) for d in range(3))
        out = self.instant.map(len(s))((b0 @ P).T, (b1 @ P).T / duration, (b2 @ P).T / duration**2,
                                       (b0 @ A).T, mass)
        return {k: np.array(v).T for k, v in zip(self.instant.name_out(), out)}


def _simpson(n_sub: int) -> np.ndarray:
    """Simpson weights on n_sub (even) equal sub-intervals of [0, 1]."""
    w = np.ones(n_sub + 1)
    w[1:-1:2], w[2:-1:2] = 4.0, 2.0
    return w / (3.0 * n_sub)


@functools.cache
def _instant() -> ca.Function:
    """The OP3 BSB problem's function of one instant, at sl = 0 with the paper's masses."""
    return formulation.instant(0.0, "paper")


def _sample_function(weight: float) -> tuple[ca.Function, np.ndarray, np.ndarray]:
    """One constraint sample as a function (z, zd, zdd, alpha, m) -> (path rows, ||tau||^2, com,
    com_vel, com_acc, foot 2's normal force and moment), with the path rows' bounds.

    Mapped over lifted sample variables in an MX graph, the NLP's derivatives are those of one
    sample, built once: measured on the hold's squat-to-stand (73 samples), 0.4 s to build and 3 s
    to solve, where the graph expanded to SX through the control points took 33 s and 7.5 s."""
    args = {"z": ca.SX.sym("z", len(_FREE)), "zd": ca.SX.sym("zd", len(_FREE)),
            "zdd": ca.SX.sym("zdd", len(_FREE)), "alpha": ca.SX.sym("alpha", len(formulation.ALPHAS)),
            "m": ca.SX.sym("m")}
    out = _instant().call(args)
    exprs, lo, hi = formulation.path_rows(out, weight)
    outputs = [ca.vertcat(*exprs), ca.sumsqr(out["tau"]), out["com"], out["com_vel"], out["com_acc"],
               out["force2"][1], out["moment2"]]
    f = ca.Function("lifting_sample", list(args.values()), outputs, list(args),
                    ["rows", "effort", "com", "com_vel", "com_acc", "fn2", "m2"])
    return f, np.array(lo), np.array(hi)


def _intervals(duration: float) -> int:
    return math.ceil(duration / KNOT_SPACING - 1e-9)


_PHASES: dict[tuple[str, int], _Phase] = {}


def built_phases() -> dict[tuple[str, int], _Phase]:
    """The phase NLPs built so far in this process, by (name, knot intervals)."""
    return dict(_PHASES)


def _phase(name: str, intervals: int) -> _Phase:
    """The NLP of one phase ("squat_to_stand" or "stabilisation") on `intervals` knot intervals of
    normalised time, built once per process."""
    if (name, intervals) not in _PHASES:
        _PHASES[name, intervals] = _build_phase(name, intervals)
    return _PHASES[name, intervals]


def _build_phase(name: str, intervals: int) -> _Phase:
    start = time.perf_counter()
    tree = op3_pose.stance_model("paper")[0]
    spline = UniformBSpline(intervals + op3_settings.DEGREE, 1.0, op3_settings.DEGREE)
    n, nz, na = spline.n_ctrl, len(_FREE), len(formulation.ALPHAS)
    P, A = ca.MX.sym("P", n, nz), ca.MX.sym("A", n, na)
    duration, mass = ca.MX.sym("duration"), ca.MX.sym("mass")
    weight = (tree.mass + 1.0) * op3.GRAVITY  # fixed force scale, as in the BSB problem
    sample, lo, hi = _sample_function(weight)
    s = spline.sample_times(SAMPLES)
    b0, b1, b2 = (ca.DM(spline.basis(s, d)) for d in range(3))
    # Lifted: the spline values at every sample are variables of their own, tied to the control
    # points by linear equalities, so the Hessian is block diagonal per sample (as in op3_bsb).
    lifted = ca.vertcat((b0 @ P).T, (b1 @ P).T / duration, (b2 @ P).T / duration**2, (b0 @ A).T)
    U = ca.MX.sym("U", *lifted.shape)
    Z, Zd, Zdd, Al = ca.vertsplit(U, np.cumsum([0, nz, nz, nz, na]).tolist())
    outs = dict(zip(sample.name_out(), sample.map(len(s))(Z, Zd, Zdd, Al, mass)))
    rows = _Rows()
    rows.add(U - lifted, 0.0, 0.0)
    rows.add(outs["rows"], np.tile(lo, len(s)), np.tile(hi, len(s)))
    # linear in the control points, so by the convex hull they hold at all times: the arm orientation
    # (eq. 16) and the shoulder speed, which the samples alone let overshoot in between
    rows.add(P[:, _PITCH] + P[:, _ARM] - math.pi / 2, -math.pi / 4, math.pi / 2)
    rows.add(ca.DM(spline.derivative_hull()) @ P[:, _ARM] / (duration * op3.SPEED_LIMIT), -1.0, 1.0)
    effort = duration * ca.dot(ca.DM(_simpson(len(s) - 1)), outs["effort"].T)  # eq. 17
    last = len(s) - 1
    params: dict[str, ca.MX] = {"duration": duration, "mass": mass}
    if name == "squat_to_stand":
        rows.add(ca.vertcat(outs["com_vel"][1, last], outs["com_acc"][1, last]), 0.0, 0.0)  # eq. 19
        # eq. 24/25: the CoM the basin is judged on; for the release the robot's own (bsb_mass = 0)
        params["bsb_mass"] = ca.MX.sym("bsb_mass")
        params["normals"] = ca.MX.sym("normals", N_HALF_PLANES, 2)
        params["offsets"] = ca.MX.sym("offsets", N_HALF_PLANES)
        judged = sample(Z[:, last], Zd[:, last], Zdd[:, last], Al[:, last], params["bsb_mass"])
        state = ca.vertcat(judged[2][0], judged[3][0])
        rows.add(params["normals"] @ state - params["offsets"], -np.inf, 0.0, "bsb")
        # baseline: CoP of foot 2 within +-margin of its sole centre (foot 1's by its alpha5 bounds)
        margin = params["cop_margin"] = ca.MX.sym("cop_margin")
        fn2, m2 = outs["fn2"], outs["m2"]
        rows.add(ca.vertcat(m2 + margin * fn2, margin * fn2 - m2) / weight, 0.0, np.inf)
    else:
        moving = P[:, _MOVING]
        # eq. 21: zd = zdd = 0 at T2 (last three control points equal): every joint, and so the CoM, rests
        rows.add(ca.vertcat(moving[n - 1, :] - moving[n - 2, :], moving[n - 2, :] - moving[n - 3, :]), 0.0, 0.0)
        rows.add(moving[n - 1, :].T, -np.inf, np.inf, "final_pose")  # eq. 23
        rows.add(outs["com"][0, last], -np.inf, np.inf, "final_com_x")  # eq. 22
        rows.add(outs["com"][1, last], -np.inf, np.inf, "final_com_y")
    nlp = {"x": ca.vertcat(ca.vec(P), ca.vec(A), ca.vec(U)), "p": ca.vertcat(*[ca.vec(v) for v in params.values()]),
           "f": effort, "g": ca.vertcat(*rows.exprs)}
    solver = ca.nlpsol(f"lifting_{name}", "ipopt", nlp,
                       {"ipopt": dict(IPOPT), "print_time": False})
    lift = ca.Function("lift", [P, A, duration], [ca.vec(lifted)])
    return _Phase(name, solver, spline, _instant(), lift, tuple(params), np.array(rows.lo), np.array(rows.hi),
                  rows.blocks, time.perf_counter() - start)


def _box(phase: _Phase) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Default variable bounds as control-point arrays (P lo, P hi, A lo, A hi)."""
    n, nz, na = phase.n, len(_FREE), len(formulation.ALPHAS)
    plo, phi = np.full((n, nz), -np.inf), np.full((n, nz), np.inf)
    plo[:, _HEAD] = phi[:, _HEAD] = 0.0  # neck fixed upright (Sec. 6.2)
    plo[:, _ARM], phi[:, _ARM] = op3.JOINT_LIMITS[op3.ARMS[0]]
    return plo, phi, np.zeros((n, na)), np.ones((n, na))


def _solve(phase: _Phase, x0, box, params: dict, bounds: dict[str, tuple]) -> tuple[np.ndarray, dict]:
    """Run one phase NLP; `bounds` replaces the bounds of named row blocks."""
    plo, phi, alo, ahi = box
    free = np.full(phase.lift.size1_out(0), np.inf)
    lbx, ubx = np.r_[phase.join(plo, alo), -free], np.r_[phase.join(phi, ahi), free]
    x0 = np.clip(x0, lbx[: x0.size], ubx[: x0.size])
    x0 = np.r_[x0, np.array(phase.lift(*phase.split(x0), params["duration"])).ravel()]
    lbg, ubg = phase.lbg.copy(), phase.ubg.copy()
    for block, (lo, hi) in bounds.items():
        lbg[phase.blocks[block]], ubg[phase.blocks[block]] = lo, hi
    p = np.concatenate([np.asarray(params[k], dtype=float).T.ravel() for k in phase.params])
    start = time.perf_counter()
    sol = phase.solver(x0=x0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg, p=p)
    elapsed = time.perf_counter() - start
    stats = phase.solver.stats()
    outcome = {"status": stats["return_status"], "success": bool(stats["success"]),
               "iterations": int(stats["iter_count"]), "solve_time_s": elapsed, "cost": float(sol["f"])}
    return np.array(sol["x"]).ravel()[: lbx.size - free.size], outcome


def _blend(a, b, n: int) -> np.ndarray:
    """n control points easing from pose a to pose b (smoothstep), a cold start between two rests."""
    u = np.linspace(0.0, 1.0, n)[:, None]
    return np.asarray(a) + (3 * u**2 - 2 * u**3) * (np.asarray(b) - np.asarray(a))


# --- the task -------------------------------------------------------------------------------------
def _phase_trajectory(phase: _Phase, x, t0: float, duration: float, mass: float) -> dict:
    """One phase on the report grid, with the OP3 solve's trajectory keys, the robot's own CoM and
    the object mass of every frame."""
    s = phase.spline.sample_times(REPORT_SAMPLES)
    values = phase.evaluate(x, duration, mass, s)
    traj = formulation.trajectory(values, t0 + duration * s)
    robot = phase.evaluate(x, duration, 0.0, s)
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


def solve_task(task: Task, mass: float, constraint: Constraint, points: dict,
               probe_velocity: float | None = None) -> dict:
    """Solve one lifting task (paper Sec. 6.2, 8); never raises for an infeasible task.

    `points`: the forward and backward BSB points at hip height 0.19 m of the object mass
    `basin_mass(task, mass)` (`sweeps_op3.stored_basin` or `solve_basin`), whose linearisation is the threshold at T1.
    `probe_velocity`: instead of the threshold, pin the CoM X velocity at T1 (of the CoM the basin
    judges) to this value, to test the basin's prediction that stabilisation fails beyond it.
    """
    spec = TASKS[task]
    bsb_mass = basin_mass(task, mass)
    planes = basin_half_planes(points)
    result = {"model": "lifting", "velocity": None, "T1": spec.t1, "T2": spec.t2, "settings": settings(),
              "basin": {"mass": bsb_mass, "hip_height": STAND_HIP_HEIGHT, "com": "robot" if spec.release else "total",
                        "points": points, "half_planes": planes.to_dict() if planes else None}}
    if probe_velocity is not None:
        result["probe_velocity"] = float(probe_velocity)
    try:
        squat = op3_pose.initial_pose(SQUAT_HIP_HEIGHT, 0.0, mass, spec.squat_com_x)
        stand = op3_pose.initial_pose(STAND_HIP_HEIGHT, 0.0, mass, spec.stand_com_x)
    except ValueError as err:
        phases = [_not_attempted("squat_to_stand", "Initial_Pose_Infeasible"),
                  _not_attempted("stabilisation", "Not_Attempted")]
        return _summary(result, phases, None, None, None, error=str(err))
    z_squat, z_stand = np.asarray(squat["z"]), np.asarray(stand["z"])

    # squat-to-stand
    lift = _phase("squat_to_stand", _intervals(spec.t1))
    plo, phi, alo, ahi = box = _box(lift)
    plo[:3], phi[:3] = z_squat, z_squat  # at rest in the squat: q, qdot, qddot at 0 (eq. 18)
    plo[-1], phi[-1] = z_stand, z_stand  # standing CoM and arms at T1 (eq. 19-20)
    margin = COP_MARGIN if constraint == "cop-margin" else op3.SOLE_TOE
    # foot 1's CoP is heel + alpha5 fl: |CoP| <= margin bounds alpha5's control points (convex hull)
    alo[:, 2], ahi[:, 2] = ((c - op3.SOLE_HEEL) / op3.FOOT_LENGTH for c in (-margin, margin))
    use_bsb = constraint == "bsb"
    if use_bsb and planes is None:
        phases = [_not_attempted("squat_to_stand", "Basin_Empty"), _not_attempted("stabilisation", "Not_Attempted")]
        return _summary(result, phases, None, None, None)
    if probe_velocity is not None:  # v <= probe and -v <= -probe; the other two rows always hold
        use_bsb, judge = True, HalfPlanes(np.array([[0.0, 1.0], [0.0, -1.0], [0.0, 0.0], [0.0, 0.0]]),
                                          np.array([probe_velocity, -probe_velocity, 1.0, 1.0]))
    else:
        judge = planes or HalfPlanes(np.zeros((N_HALF_PLANES, 2)), np.ones(N_HALF_PLANES))
    params = {"duration": spec.t1, "mass": mass, "bsb_mass": bsb_mass, "normals": judge.normals,
              "offsets": judge.offsets, "cop_margin": margin}
    x0 = lift.join(_blend(z_squat, z_stand, lift.n), np.full((lift.n, 3), 0.5))
    x1, stats1 = _solve(lift, x0, box, params, {} if use_bsb else {"bsb": (-np.inf, np.inf)})
    traj1 = _phase_trajectory(lift, x1, 0.0, spec.t1, mass)
    phases = [{"name": "squat_to_stand", **stats1, "cop_range": _cop_range(traj1)}]
    if not stats1["success"]:
        phases.append(_not_attempted("stabilisation", "Not_Attempted"))
        return _summary(result, phases, [traj1], planes, spec)

    # stabilisation, from q(T1) and qdot(T1) (continuity), with the object gone for the release
    duration2, mass2 = spec.t2 - spec.t1, (0.0 if spec.release else mass)
    stab = _phase("stabilisation", _intervals(duration2))
    P1, _ = lift.split(x1)
    zd1 = lift.spline.derivative_hull()[-1] @ P1 / spec.t1  # d/dt at T1 from the last derivative control point
    z1 = P1[-1]
    plo, phi, alo, ahi = box = _box(stab)
    plo[0], phi[0] = z1, z1
    second = z1 + zd1 * duration2 / stab.spline.derivative_hull()[0, 1]  # qdot(T1) of phase 1
    plo[1], phi[1] = second, second
    if spec.release:
        bounds = {"final_pose": (z_squat[_MOVING], z_squat[_MOVING])}  # eq. 23
        guess = _blend(z1, z_squat, stab.n)
    else:
        bounds = {"final_com_x": (-op3.FOOT_LENGTH / 2, op3.FOOT_LENGTH / 2),  # eq. 22 with sl = 0
                  "final_com_y": (FINAL_COM_Y_MIN, np.inf)}
        guess = np.tile(z1, (stab.n, 1))
    guess[1] = second
    x2, stats2 = _solve(stab, stab.join(guess, np.full((stab.n, 3), 0.5)), box,
                        {"duration": duration2, "mass": mass2}, bounds)
    traj2 = _phase_trajectory(stab, x2, spec.t1, duration2, mass2)
    phases.append({"name": "stabilisation", **stats2, "cop_range": _cop_range(traj2)})
    result["controls"] = [{"P": m.tolist(), "A": a.tolist()} for m, a in (lift.split(x1), stab.split(x2))]
    return _summary(result, phases, [traj1, traj2], planes, spec)


def _summary(result: dict, phases: list[dict], parts: list[dict] | None, planes: HalfPlanes | None,
             spec: TaskSpec | None, error: str | None = None) -> dict:
    """The result dict: phases, cost, standing state against the basin, CoP range, trajectory."""
    feasible = all(p["success"] for p in phases)
    out = {**result, "phases": phases, "feasible": feasible, "success": feasible,
           "status": phases[-1]["status"] if phases[0]["success"] else phases[0]["status"],
           "iterations": sum(p["iterations"] for p in phases),
           "solve_time_s": sum(p["solve_time_s"] for p in phases),
           "cost": phases[0]["cost"], "standing_state": None, "cop_range": phases[0].get("cop_range"),
           "trajectory": _join(parts) if parts else None}
    if error:
        out["error"] = error
    if parts:
        first = parts[0]
        which = "robot_com" if spec.release else "com"
        x, v = first[which][-1][0], first[f"{which}_vel"][-1][0]
        out["standing_state"] = {
            "com_x": x, "com_xdot": v, "com": "robot" if spec.release else "total",
            "inside_bsb": planes.contains([x, v]) if planes else False,
            "bsb_velocity_range": planes.velocity_bounds(x) if planes else None,
            "total_com_x": first["com"][-1][0], "total_com_xdot": first["com_vel"][-1][0]}
    return out
