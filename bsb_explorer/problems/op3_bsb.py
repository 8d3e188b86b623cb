"""One BSB point of the sagittal OP3 in double support (paper eq. 11-16), as a CasADi/IPOPT NLP.

Formulation (why, where it departs from a plain reading of the paper):
- The free coordinates of double stance (trunk X, Y, angle; head tilt; one angle for both arms,
  eq. 16) are cubic B-splines with clamped uniform knots on [0, T]; the legs follow from closed-form
  IK with both soles flat at their fixed places, so the feet never move at any time (eq. 13) and
  q, qdot, qddot are analytic everywhere. The first control point is the initial pose (eq. 12).
- Joint torques come from inverse dynamics (`dynamics.tree`) with the object as two point masses
  at the hands. The floating-base rows of the inverse dynamics are the total contact wrench
  (centroidal equations, eq. 2-3). Foot p = 1 (right, X = 0) takes the share alpha1 of the normal
  force, the friction (2 alpha2 - 1) mu Fn and the CoP heel + alpha5 fl (eq. 4-5 in the plane);
  foot p = 2 (left, X = sl) takes the rest, so the centroidal equations hold exactly, and its
  wrench is bounded: Fn >= 0, |Ft| <= mu Fn, CoP on its sole (eq. 7-8). The alphas are cubic
  B-splines too, their control points in [0, 1], so by the convex hull they stay in [0, 1].
- Path constraints (hexagonal torque-velocity limits, leg joint limits of the condition's `limits`,
  foot 2's wrench, other body points above the ground, eq. 6, 7, 8, 14, and the collision
  clearances of `models.op3_collision`) are sampled `SAMPLES` times inside every knot interval
  (`FINAL_SAMPLES` in the last, where the final rest bends the motion most; the collision
  clearances at every `COLLISION_EVERY`-th of them), never only at knots;
  every result's `recheck` measures them on a grid RECHECK_REFINE times finer. Bounds that are
  linear in the control points (head and arm ranges, arm orientation in [-pi/4, pi/2], eq. 16, and
  the head's and arms' speeds on the derivative's control points) hold everywhere through the
  convex hull. The speed rows are in addition to the sampled ones: sampled only, the head's tilt
  rate passed its bound by 1.07 % between samples at a Fig. 9 basin point (0.6 kg) and the hexagon
  by 1.16 % at another (0 kg); with them, 0.03 % and 0.05 % there (docs/RESULTS.md).
- Final static equilibrium (eq. 15): CoM velocity and acceleration zero at T, CoM X within a foot
  length centred on the base of support.
- Object mass, direction and initial pose are run-time inputs, so one solver is built per
  (step length, mass set) and reused for every point of a sweep.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterator
from dataclasses import dataclass

import casadi as ca
import numpy as np

from bsb_explorer.conditions import Op3Condition
from bsb_explorer.models import op3, op3_pose
from bsb_explorer.problems import op3_formulation as formulation
from bsb_explorer.problems import sample_derivatives
from bsb_explorer.problems.bspline import UniformBSpline
from bsb_explorer.problems.op3_settings import (
    COLLISION_EVERY,
    DEGREE,
    DUAL_FLOOR,
    FINAL_SAMPLES,
    INTERVALS,
    IPOPT,
    MAX_CPU_S,
    SAMPLES,
    STEP_LENGTHS,
    WARM_IPOPT,
    horizon,
    settings,
)

_FREE = [group[0] for group in op3_pose.FREE_COORDINATES]


def final_com_range(step_length: float) -> tuple[float, float]:
    """CoM X range of the final static equilibrium: one foot length centred on the BoS."""
    centre = step_length / 2
    return centre - op3.FOOT_LENGTH / 2, centre + op3.FOOT_LENGTH / 2


@dataclass
class _Problem:
    solver: ca.Function
    nlp: dict  # kept for the warm-start solver, built when a continuation first needs it
    opts: dict
    derivatives: dict  # nlpsol's jac_g and hess_lag (`problems.sample_derivatives`)
    sampling: dict  # what `sample_derivatives.derivatives` was given: w, rows_at, kinds, rows
    spline: UniformBSpline
    times: np.ndarray  # constraint samples
    instant: ca.Function
    lift: ca.Function
    lbx: np.ndarray
    ubx: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    boundary_rows: dict[str, list[int]]  # g's rows of eq. 12 (at t = 0) and eq. 15 (at T), by name
    nz: int
    step_length: float
    description: str
    limits: str
    build_time_s: float
    _warm: ca.Function | None = None

    @property
    def warm_solver(self) -> ca.Function:
        """The same NLP with IPOPT started from given multipliers (built once, on first use: a
        single solve never needs it, and it costs as much to build as the cold one)."""
        if self._warm is None:
            options = {**self.opts, **self.derivatives, "ipopt": {**self.opts["ipopt"], **WARM_IPOPT}}
            self._warm = ca.nlpsol("op3_bsb_warm", "ipopt", self.nlp, options)
        return self._warm


_SOLVERS: dict[tuple[float, str, str], _Problem] = {}


def _build(step_length: float, description: str, limits: str) -> _Problem:
    start = time.perf_counter()
    tree, stance, _ = op3_pose.stance_model(description)
    duration = horizon(step_length)
    spline = UniformBSpline(INTERVALS + DEGREE, duration, DEGREE)
    n, nz, na = spline.n_ctrl, stance.nz, len(formulation.ALPHAS)
    P = ca.SX.sym("P", n, nz)
    m = ca.SX.sym("m")
    sign = ca.SX.sym("sign")
    instant = formulation.instant(step_length, description)
    weight_ref = (tree.mass + 1.0) * op3.GRAVITY  # fixed scale of forces, keeps rows well conditioned

    times = spline.sample_times(SAMPLES, FINAL_SAMPLES)
    A = ca.SX.sym("A", na, n)  # the contact split's control points, on the joints' spline
    b0, b1, b2 = (spline.basis(times, d) for d in range(3))
    # Lifting: the coordinates and rates at every sample are variables of their own, tied to the
    # control points by linear equalities. The Hessian is then block diagonal per sample, which
    # makes it about three times cheaper to evaluate than through the control points directly.
    x = ca.vertcat(ca.vec(P), ca.vec(A))
    lifted = ca.vertcat((b0 @ P).T, (b1 @ P).T, (b2 @ P).T)
    U = ca.SX.sym("U", *lifted.shape)
    w = ca.vertcat(U, ca.mtimes(A, ca.DM(b0.T)))  # each sample's lifted vector (z, zd, zdd, alpha)
    params = ca.vertcat(m, sign)
    kinds = [k % COLLISION_EVERY == 0 or k == len(times) - 1 for k in range(len(times))]
    sample_rows = [_sample_rows(instant, nz, weight_ref, limits, collision) for collision in (False, True)]
    rows, lo, hi = [ca.vec(U - lifted)], [0.0] * U.numel(), [0.0] * U.numel()
    rows_at = []
    for k, collision in enumerate(kinds):
        function, lk, hk = sample_rows[collision]
        rows_at.append(list(range(len(lo), len(lo) + len(lk))))
        rows.append(function(w[:, k], params))
        lo += lk
        hi += hk
    first, last = at_sample(instant, nz, w[:, 0], m), at_sample(instant, nz, w[:, -1], m)
    com_lo, com_hi = final_com_range(step_length)
    boundary = {"com_vel_y0": first["com_vel"][1], "com_acc_y0": first["com_acc"][1],  # eq. 12
                "com_x_T": last["com"][0], "com_vel_T": last["com_vel"], "com_acc_T": last["com_acc"]}  # eq. 15
    boundary_rows, at = {}, len(lo)
    for name, row in boundary.items():
        boundary_rows[name] = list(range(at, at + row.numel()))
        at += row.numel()
    rows += list(boundary.values())
    lo += [0.0, 0.0, com_lo, 0.0, 0.0, 0.0, 0.0]
    hi += [0.0, 0.0, com_hi, 0.0, 0.0, 0.0, 0.0]
    # linear in control points, so they hold along the whole spline (convex hull), eq. 16
    pitch, head, arm = (_FREE.index(n) for n in ("base_pitch", "head_tilt", op3.ARMS[0]))
    rows.append(P[:, pitch] + P[:, arm] - math.pi / 2)
    lo += [-math.pi / 4] * n
    hi += [math.pi / 2] * n
    hull = ca.DM(spline.derivative_hull())
    for col in (head, arm):  # free coordinates: their speed is linear in the control points
        rows.append(ca.mtimes(hull, P[:, col]) / op3.SPEED_LIMIT)
        lo += [-1.0] * (n - 1)
        hi += [1.0] * (n - 1)

    g = ca.vertcat(*rows)
    objective = -sign * first["com_vel"][0]
    nlp = {"x": ca.vertcat(x, ca.vec(U)), "p": params, "f": objective, "g": g}
    # NaNs at trial points (a leg out of reach) are expected: IPOPT steps back from them. No `nlp_grad`:
    # it only gives the parameters' multipliers, which nothing reads, and its 600,000-instruction
    # reverse sweep of g took 0.75 s of every solver's build.
    opts = {"ipopt": IPOPT | {"max_cpu_time": MAX_CPU_S}, "print_time": False, "expand": True,
            "show_eval_warnings": False, "no_nlp_grad": True, "calc_lam_p": False}
    sampling = {"w": w, "rows_at": rows_at, "kinds": [int(c) for c in kinds], "rows": [f for f, _, _ in sample_rows]}
    derivatives = sample_derivatives.derivatives(nlp, **sampling, name="op3_bsb_sample")
    solver = ca.nlpsol("op3_bsb", "ipopt", nlp, opts | derivatives)

    lbx = np.full((n, nz), -np.inf)
    ubx = np.full((n, nz), np.inf)
    for col, joint in ((head, "head_tilt"), (arm, op3.ARMS[0])):
        lbx[:, col], ubx[:, col] = op3.joint_limits(limits)[joint]
    free = np.full(U.numel(), np.inf)
    return _Problem(solver, nlp, opts, derivatives, sampling, spline, times, instant,
                    ca.Function("lift", [x], [ca.vec(lifted)]),
                    np.r_[lbx.T.ravel(), np.zeros(A.numel()), -free],
                    np.r_[ubx.T.ravel(), np.ones(A.numel()), free], np.array(lo), np.array(hi),
                    boundary_rows, nz, step_length, description, limits, time.perf_counter() - start)


def at_sample(instant: ca.Function, nz: int, w, m) -> dict:
    """The instant function's outputs (symbolic) at one sample's lifted vector w = (z, zd, zdd,
    alpha), with the object mass m."""
    parts = (w[:nz], w[nz:2 * nz], w[2 * nz:3 * nz], w[3 * nz:3 * nz + len(formulation.ALPHAS)], m)
    return dict(zip(instant.name_out(), instant(*parts)))


def _sample_rows(instant: ca.Function, nz: int, weight: float, limits: str, collision: bool):
    """One constraint sample's path rows as a function of its lifted vector w = (z, zd, zdd, alpha)
    and the parameters (m, sign), with the rows' bounds."""
    w, params = ca.SX.sym("w", 3 * nz + len(formulation.ALPHAS)), ca.SX.sym("p", 2)
    rows, lo, hi = formulation.path_rows(at_sample(instant, nz, w, params[0]), weight, limits, collision)
    name = "op3_rows_collision" if collision else "op3_rows"
    return ca.Function(name, [w, params], [ca.vertcat(*rows)]), lo, hi


def problem(step_length: float = 0.0, description: str = "paper", limits: str = "default") -> _Problem:
    """The built NLP for a step length, mass set and joint ranges (built once per process)."""
    key = (round(float(step_length), 9), description, limits)
    if key not in _SOLVERS:
        _SOLVERS[key] = _build(*key)
    return _SOLVERS[key]


def warm_up() -> Iterator[float]:
    """Builds the NLPs of the stored grid's step lengths (`Family.warm_up`), yielding each one's."""
    for step_length in STEP_LENGTHS:
        problem(step_length)
        yield step_length


def _split(prob: _Problem, x) -> tuple[np.ndarray, np.ndarray]:
    """Control points of the free coordinates (n x free coordinates) and of the alphas (3 x n) of a
    decision vector."""
    n = prob.spline.n_ctrl
    x = np.asarray(x, dtype=float).ravel()
    return x[: n * prob.nz].reshape(prob.nz, n).T, x[n * prob.nz:].reshape(-1, len(formulation.ALPHAS)).T


def scaled(prob: _Problem, x, k: float) -> np.ndarray:
    """Decision vector x with every control point's departure from the first (the initial pose)
    scaled by k: the motion starts from the same pose with k times x's rates, k times its
    accelerations at t = 0 and the same contact split."""
    x = np.array(x, dtype=float).ravel()
    n = prob.spline.n_ctrl
    P = x[: n * prob.nz].reshape(prob.nz, n)
    x[: n * prob.nz] = (P[:, :1] + k * (P - P[:, :1])).ravel()
    return x


def evaluate(prob: _Problem, x, mass: float, times) -> dict[str, np.ndarray]:
    """Every output of the instant function for decision vector x at `times`."""
    P, A = _split(prob, x)
    times = np.asarray(times, dtype=float)
    b0, b1, b2 = (prob.spline.basis(times, d) for d in range(3))
    alpha = A @ b0.T
    out = prob.instant.map(len(times))((b0 @ P).T, (b1 @ P).T, (b2 @ P).T, alpha, mass)
    return {k: np.array(v).T for k, v in zip(prob.instant.name_out(), out)}


def _cold_start(prob: _Problem, z0) -> np.ndarray:
    P = np.tile(np.asarray(z0, dtype=float), (prob.spline.n_ctrl, 1))
    return np.r_[P.T.ravel(), np.full(len(formulation.ALPHAS) * prob.spline.n_ctrl, 0.5)]


REPORT_POINTS = 8 * INTERVALS + 1
RECHECK_REFINE = 10
"""The re-check grid (a result's `recheck`) is this many times finer than the constraint samples."""


def start_bounds(prob: _Problem, z0, initial_rates=None) -> tuple[np.ndarray, np.ndarray]:
    """Variable bounds with the first control point at the initial pose `z0` (eq. 12) and, given
    `initial_rates`, the free coordinates' rates at t = 0 fixed too (they depend on the first two
    control points only, so that is a bound)."""
    lbx, ubx = prob.lbx.copy(), prob.ubx.copy()
    n = prob.spline.n_ctrl
    lbx[0: n * prob.nz: n] = ubx[0: n * prob.nz: n] = z0
    if initial_rates is not None:
        slope = prob.spline.basis(np.zeros(1), 1)[0, 1]
        lbx[1: n * prob.nz: n] = ubx[1: n * prob.nz: n] = z0 + np.asarray(initial_rates, dtype=float) / slope
    return lbx, ubx


def row_bounds(prob: _Problem, rates_given: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """The rows' bounds; with the initial rates given (`start_bounds`), eq. 12's CoM Y velocity row
    left unbounded. That row then depends on fixed control points only (through the first sample's
    lifted coordinates and rates, which the lifting rows fix), so it is a constant, zero when the
    rates are a multiple of a BSB solution's; kept as an equality it is a Jacobian row dependent on
    the lifting rows, and the singular KKT matrix made MUMPS delay tens of thousands of pivots:
    measured on a simulation plan (basin CoM X 0.019 m backward, k = 0.975), 79 s and 35 iterations
    against 0.54 s and 16 with the row free, the same feasible set."""
    lbg, ubg = prob.lbg.copy(), prob.ubg.copy()
    if rates_given:
        lbg[prob.boundary_rows["com_vel_y0"]], ubg[prob.boundary_rows["com_vel_y0"]] = -np.inf, np.inf
    return lbg, ubg


def solve_op3(condition: Op3Condition, warm: dict | None = None, keep_multipliers: bool = False,
              initial_rates=None) -> dict:
    """Solve one BSB point; never raises for a solver failure or a pose that does not exist.

    `warm` is an earlier result of the same step length and mass set: its decision vector
    (`result["warm_start"]["x"]`) starts the solver, with the new initial pose put in place, and
    where it carries them (`keep_multipliers`, or a stored result's sparse `duals`), its multipliers
    too. Multipliers are thousands of numbers that only a continuation needs, so results keep them
    only when asked (and the store keeps them apart: `store.duals`).
    Contacts: foot p = 1 is the right foot at X = 0, p = 2 the left foot at X = sl; force is
    [Fx, Fy] in the paper frame, cop the CoP X relative to the sole centre, moment about it.
    `initial_rates` (opt-in, for the simulation's reference) fixes the free coordinates' rates at
    t = 0, so the push is given rather than maximised (a feasibility problem; `start_bounds`).
    """
    base = {"model": "op3", "condition": condition.key(), "velocity": None, "success": False,
            "iterations": 0, "solve_time_s": 0.0, "settings": settings()}
    try:
        pose = op3_pose.initial_pose(condition.hip_height, condition.step_length, condition.mass,
                                     condition.com_x, condition.description, condition.limits)
    except ValueError as err:
        return {**base, "status": "Initial_Pose_Infeasible", "error": str(err)}
    prob = problem(condition.step_length, condition.description, condition.limits)
    z0 = np.asarray(pose["z"])
    lbx, ubx = start_bounds(prob, z0, initial_rates)
    x0 = _cold_start(prob, z0)
    solver, duals = prob.solver, {}
    start_from = (warm or {}).get("warm_start") or {}
    if "duals" in start_from:
        start_from = {**start_from, **dense_duals(start_from["duals"])}
    if len(start_from.get("x", ())) == x0.size:
        # the neighbour's motion with its first control point moved to the new pose (by the
        # bounds below); a neighbour far enough away to put a leg out of reach starts cold instead
        guess = np.clip(np.asarray(start_from["x"], dtype=float), lbx[: x0.size], ubx[: x0.size])
        lifted = np.array(prob.lift(guess)).ravel()
        g = np.array(prob.solver.get_function("nlp_g")(np.r_[guess, lifted], [condition.mass, 1.0]))
        if np.isfinite(g).all():
            x0 = guess
            if len(start_from.get("lam_g", ())) == prob.lbg.size and len(start_from.get("lam_x", ())) == lbx.size:
                solver, duals = prob.warm_solver, {"lam_x0": start_from["lam_x"], "lam_g0": start_from["lam_g"]}
    sign = 1.0 if condition.direction == "forward" else -1.0
    start = time.perf_counter()
    x0 = np.clip(x0, lbx[: x0.size], ubx[: x0.size])
    lbg, ubg = row_bounds(prob, initial_rates is not None)
    sol = solver(x0=np.r_[x0, np.array(prob.lift(x0)).ravel()], lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg,
                 p=[condition.mass, sign], **duals)
    elapsed = time.perf_counter() - start
    stats = solver.stats()
    x = np.array(sol["x"]).ravel()[: x0.size]
    times = np.linspace(0.0, prob.spline.duration, REPORT_POINTS)
    values = evaluate(prob, x, condition.mass, times)
    success = bool(stats["success"])
    weight = (op3_pose.stance_model(condition.description)[0].mass + condition.mass) * op3.GRAVITY
    warm_start = {"x": x.tolist()}
    if keep_multipliers:
        warm_start |= {"lam_x": np.array(sol["lam_x"]).ravel(), "lam_g": np.array(sol["lam_g"]).ravel()}
    fine = np.linspace(0.0, prob.spline.duration, RECHECK_REFINE * (len(prob.times) - 1) + 1)
    recheck = formulation.bound_excess(evaluate(prob, x, condition.mass, fine), weight, condition.limits)
    return {
        **base,
        "velocity": float(values["com_vel"][0, 0]) if success else None,
        "recheck": {"grid_points": fine.size, **recheck},
        "success": success, "status": stats["return_status"], "iterations": int(stats["iter_count"]),
        "solve_time_s": elapsed,
        "active": formulation.active_flags(evaluate(prob, x, condition.mass, prob.times), weight),
        "momentum_rates": {"Hdot": float(values["Hdot"][0, 0]),
                           "Ldot_x": float(values["force1"][0, 0] + values["force2"][0, 0])},
        "com_y": float(pose["com"][1]),
        "pose": {"joint_names": pose["joint_names"], "q": pose["q"], "com": pose["com"]},
        "trajectory": formulation.trajectory(values, times),
        "warm_start": warm_start,
    }


def without_multipliers(result: dict) -> dict:
    """`result` as it is stored: its warm start without the multipliers of `keep_multipliers`, which
    go, sparse, under `duals` (the store keeps them apart from the result, for warm starts only)."""
    if "warm_start" not in result:
        return result
    stored = {**result, "warm_start": {"x": result["warm_start"]["x"]}}
    if result["success"] and "lam_g" in result["warm_start"]:
        stored["duals"] = sparse_duals(result["warm_start"])
    return stored


def sparse_duals(warm_start: dict) -> dict:
    """The multipliers of a `keep_multipliers` warm start without those below DUAL_FLOOR in magnitude:
    for constraints g and variables x, the vector's size, the kept indices and their values."""
    out: dict = {}
    for name in ("g", "x"):
        lam = np.asarray(warm_start[f"lam_{name}"], dtype=float).ravel()
        keep = np.flatnonzero(np.abs(lam) >= DUAL_FLOOR)
        out |= {f"size_{name}": int(lam.size), name: keep.tolist(), f"lam_{name}": lam[keep].tolist()}
    return out


def dense_duals(duals: dict) -> dict[str, np.ndarray]:
    """The full multiplier vectors (`lam_g`, `lam_x`) of `sparse_duals`, zero where left out."""
    out = {}
    for name in ("g", "x"):
        lam = np.zeros(int(duals[f"size_{name}"]))
        lam[np.asarray(duals[name], dtype=int)] = duals[f"lam_{name}"]
        out[f"lam_{name}"] = lam
    return out


def resample(result: dict, points: int | None = None) -> dict:
    """The trajectory of a solved result at `points` equally spaced times, or at the NLP's
    constraint samples when `points` is None (for checks and the viewer)."""
    condition = Op3Condition(**result["condition"])
    prob = problem(condition.step_length, condition.description, condition.limits)
    times = prob.times if points is None else np.linspace(0.0, prob.spline.duration, points)
    return formulation.trajectory(evaluate(prob, result["warm_start"]["x"], condition.mass, times), times)
