"""The two phase NLPs of a lifting task (paper eq. 17-23) and how each is solved.

Both phases share the OP3 BSB problem's building blocks (`problems.op3_formulation`): the free
coordinates of double stance (trunk X, Y, angle, head, both arms) as cubic B-splines with
closed-form leg IK, so the soles never move (eq. 13), inverse dynamics with the object at the hands,
the alpha contact split (eq. 4-5) and its sampled path constraints (eq. 6-8, 14). The splines run on
normalised time s = t / duration, so the duration, the object mass and everything a solve varies are
NLP parameters: one solver per phase and interval count serves every task, constraint and use.

- squat-to-stand on [0, T1]: minimise the integral of ||tau||^2 (eq. 17) with the standing
  conditions at T1 (eq. 19) and, on the CoM the threshold judges, half-planes of a basin
  (eq. 24-25) or a CoP margin on both soles (the baseline).
- stabilisation from a standing pose to rest (eq. 21) with eq. 22 or eq. 23 at its end. Its first
  control point is the standing pose; its second, which sets the starting joint velocities, is free,
  and the objective is a weighted sum that makes the one NLP serve three uses (`StabilisationGoal`):
  the stabilisation proper (start at the arrival velocities: their distance is minimised, then
  pinned), the phase-restricted BSB point (maximise the starting CoM X velocity, eq. 11 under this
  phase's conditions) and a basin probe (start at a given CoM X velocity). The start's CoM Y velocity
  (of the CoM with the object, which the lift stopped at T1, eq. 19) can be held at 0.
Deciding feasibility by a distance that is minimised keeps an infeasible start cheap: IPOPT proving
the pinned stabilisation infeasible took 120-330 s (400-650 iterations), the distance 2-5 s.

The neck is fixed at 0 (Sec. 6.2). Joint ranges and the body's clearance are the OP3 model's
(`models.op3.JOINT_LIMITS`, `op3_formulation.path_rows`), the same as the BSB problem's.
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from bsb_explorer.models import op3, op3_pose
from bsb_explorer.problems import op3_formulation as formulation
from bsb_explorer.problems import op3_settings
from bsb_explorer.problems.bspline import UniformBSpline
from bsb_explorer.problems.lifting_settings import IPOPT, SAMPLES

N_HALF_PLANES = 4
FREE = [group[0] for group in op3_pose.FREE_COORDINATES]
HEAD, PITCH, ARM = (FREE.index(n) for n in ("head_tilt", "base_pitch", op3.ARMS[0]))
MOVING = [k for k in range(len(FREE)) if k != HEAD]  # the neck is fixed at 0, so never in a row
WEIGHT = (op3_pose.stance_model("paper")[0].mass + 1.0) * op3.GRAVITY
"""Fixed force scale of the rows, as in the BSB problem."""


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
class Phase:
    """One phase NLP, built once per process and knot-interval count."""

    name: str
    solver: ca.Function
    spline: UniformBSpline
    instant: ca.Function
    lift: ca.Function  # (P, A, duration) -> the lifted sample variables U
    params: tuple[str, ...]
    lbg: np.ndarray
    ubg: np.ndarray
    blocks: dict[str, slice]
    n_extra: int  # variables after the lifted samples: the arrival's hull coordinates (a, b)
    build_time_s: float

    @property
    def n(self) -> int:
        return self.spline.n_ctrl

    def split(self, x) -> tuple[np.ndarray, np.ndarray]:
        """Control points of the free coordinates (n x 5) and of the alphas (n x 3)."""
        x = np.asarray(x, dtype=float).ravel()
        nz, na = len(FREE), len(formulation.ALPHAS)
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

    def end_velocity(self, x, duration: float) -> np.ndarray:
        """d/dt of the free coordinates at the end (s = 1)."""
        return self.spline.derivative_hull()[-1] @ self.split(x)[0] / duration

    def start_velocity(self, x, duration: float) -> np.ndarray:
        """d/dt of the free coordinates at the start (s = 0)."""
        P = self.split(x)[0]
        return (P[1] - P[0]) * self.spline.derivative_hull()[0, 1] / duration

    def second_point(self, start, velocity, duration: float) -> np.ndarray:
        """The second control point that gives the free coordinates `velocity` at s = 0 from `start`."""
        return np.asarray(start) + np.asarray(velocity) * duration / self.spline.derivative_hull()[0, 1]


def _simpson(n_sub: int) -> np.ndarray:
    """Simpson weights on n_sub (even) equal sub-intervals of [0, 1]."""
    w = np.ones(n_sub + 1)
    w[1:-1:2], w[2:-1:2] = 4.0, 2.0
    return w / (3.0 * n_sub)


@functools.cache
def _instant() -> ca.Function:
    """The OP3 BSB problem's function of one instant, at sl = 0 with the paper's masses."""
    return formulation.instant(0.0, "paper")


def _sample_function() -> tuple[ca.Function, np.ndarray, np.ndarray]:
    """One constraint sample as a function (z, zd, zdd, alpha, m) -> (path rows, ||tau||^2, com,
    com_vel, com_acc, foot 2's normal force and moment), with the path rows' bounds.

    Mapped over lifted sample variables in an MX graph, the NLP's derivatives are those of one
    sample, built once: measured on the hold's squat-to-stand (73 samples), 0.4 s to build and 3 s
    to solve, where the graph expanded to SX through the control points took 33 s and 7.5 s."""
    args = {"z": ca.SX.sym("z", len(FREE)), "zd": ca.SX.sym("zd", len(FREE)),
            "zdd": ca.SX.sym("zdd", len(FREE)), "alpha": ca.SX.sym("alpha", len(formulation.ALPHAS)),
            "m": ca.SX.sym("m")}
    out = _instant().call(args)
    exprs, lo, hi = formulation.path_rows(out, WEIGHT)
    outputs = [ca.vertcat(*exprs), ca.sumsqr(out["tau"]), out["com"], out["com_vel"], out["com_acc"],
               out["force2"][1], out["moment2"]]
    f = ca.Function("lifting_sample", list(args.values()), outputs, list(args),
                    ["rows", "effort", "com", "com_vel", "com_acc", "fn2", "m2"])
    return f, np.array(lo), np.array(hi)


def intervals(duration: float, spacing: float) -> int:
    """Knot intervals of a phase: as many as keep them at most `spacing` long."""
    return math.ceil(duration / spacing - 1e-9)


_PHASES: dict[tuple[str, int], Phase] = {}


def built_phases() -> dict[tuple[str, int], Phase]:
    """The phase NLPs built so far in this process, by (name, knot intervals)."""
    return dict(_PHASES)


def phase(name: str, n_intervals: int) -> Phase:
    """The NLP of one phase ("squat_to_stand" or "stabilisation") on `n_intervals` knot intervals of
    normalised time, built once per process."""
    if (name, n_intervals) not in _PHASES:
        _PHASES[name, n_intervals] = _build(name, n_intervals)
    return _PHASES[name, n_intervals]


def _build(name: str, n_intervals: int) -> Phase:
    start = time.perf_counter()
    spline = UniformBSpline(n_intervals + op3_settings.DEGREE, 1.0, op3_settings.DEGREE)
    n, nz, na = spline.n_ctrl, len(FREE), len(formulation.ALPHAS)
    P, A = ca.MX.sym("P", n, nz), ca.MX.sym("A", n, na)
    duration, mass = ca.MX.sym("duration"), ca.MX.sym("mass")
    sample, lo, hi = _sample_function()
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
    rows.add(P[:, PITCH] + P[:, ARM] - math.pi / 2, -math.pi / 4, math.pi / 2)
    rows.add(ca.DM(spline.derivative_hull()) @ P[:, ARM] / (duration * op3.SPEED_LIMIT), -1.0, 1.0)
    effort = duration * ca.dot(ca.DM(_simpson(len(s) - 1)), outs["effort"].T)  # eq. 17
    last = len(s) - 1
    params: dict[str, ca.MX] = {"duration": duration, "mass": mass}

    def at(k: int, m) -> list:
        """The sample function's outputs at sample k with object mass m."""
        return sample(Z[:, k], Zd[:, k], Zdd[:, k], Al[:, k], m)

    extra = ca.MX.sym("extra", 0)
    if name == "squat_to_stand":
        objective = effort
        rows.add(outs["com_vel"][1, last], 0.0, 0.0, "level_arrival")  # eq. 19
        rows.add(outs["com_acc"][1, last], 0.0, 0.0)
        # the arrival's velocities in the hull of rest and the basin's two starts at this pose:
        # zd(T1) = a zd_forward + b zd_backward, a, b >= 0, a + b <= 1 (they keep the CoM Y level, so
        # with these rows the level_arrival row is implied and the threshold relaxes it)
        extra = ca.MX.sym("hull", 2)
        rays = params["rays"] = ca.MX.sym("rays", nz, 2)
        rows.add(Zd[MOVING, last] - (rays @ extra)[MOVING], -np.inf, np.inf, "arrival_rays")
        rows.add(extra[0] + extra[1], -np.inf, np.inf, "arrival_hull")
        # eq. 24/25: the CoM the basin is judged on; for the release the robot's own (judged_mass = 0)
        params["judged_mass"] = ca.MX.sym("judged_mass")
        params["normals"] = ca.MX.sym("normals", N_HALF_PLANES, 2)
        params["offsets"] = ca.MX.sym("offsets", N_HALF_PLANES)
        judged = at(last, params["judged_mass"])
        state = ca.vertcat(judged[2][0], judged[3][0])
        rows.add(params["normals"] @ state - params["offsets"], -np.inf, 0.0, "bsb")
        # baseline: CoP of foot 2 within +-margin of its sole centre (foot 1's by its alpha5 bounds)
        margin = params["cop_margin"] = ca.MX.sym("cop_margin")
        fn2, m2 = outs["fn2"], outs["m2"]
        rows.add(ca.vertcat(m2 + margin * fn2, margin * fn2 - m2) / WEIGHT, 0.0, np.inf)
    else:
        moving = P[:, MOVING]
        # eq. 21: zd = zdd = 0 at T2 (last three control points equal): every joint, and so the CoM, rests
        rows.add(ca.vertcat(moving[n - 1, :] - moving[n - 2, :], moving[n - 2, :] - moving[n - 3, :]), 0.0, 0.0)
        rows.add(moving[n - 1, :].T, -np.inf, np.inf, "final_pose")  # eq. 23
        rows.add(outs["com"][0, last], -np.inf, np.inf, "final_com_x")  # eq. 22
        rows.add(outs["com"][1, last], -np.inf, np.inf, "final_com_y")
        # the start: CoM Y velocity of the CoM the lift stopped (with the object, eq. 19)
        params["start_mass"] = ca.MX.sym("start_mass")
        rows.add(at(0, params["start_mass"])[3][1], -np.inf, np.inf, "start_com_ydot")
        goal = params["goal"] = ca.MX.sym("goal", 4)  # the weights of StabilisationGoal
        target = params["target"] = ca.MX.sym("target", nz)
        reach = params["reach"] = ca.MX.sym("reach")
        start_v = outs["com_vel"][0, 0]  # of the phase's own CoM: the one its basin judges
        gap = Zd[MOVING, 0] - target[MOVING]
        objective = (goal[0] * effort + goal[1] * start_v + goal[2] * ca.sumsqr(gap)
                     + goal[3] * (start_v - reach) ** 2)
    nlp = {"x": ca.vertcat(ca.vec(P), ca.vec(A), ca.vec(U), extra),
           "p": ca.vertcat(*[ca.vec(v) for v in params.values()]), "f": objective, "g": ca.vertcat(*rows.exprs)}
    solver = ca.nlpsol(f"lifting_{name}", "ipopt", nlp, {"ipopt": dict(IPOPT), "print_time": False})
    lift = ca.Function("lift", [P, A, duration], [ca.vec(lifted)])
    return Phase(name, solver, spline, _instant(), lift, tuple(params), np.array(rows.lo), np.array(rows.hi),
                 rows.blocks, extra.shape[0], time.perf_counter() - start)


@dataclass(frozen=True)
class StabilisationGoal:
    """The stabilisation NLP's objective: effort + push * (start CoM X velocity)
    + gap * ||start velocities - target||^2 + reach_weight * (start CoM X velocity - reach)^2."""

    effort: float = 0.0
    push: float = 0.0
    gap: float = 0.0
    reach_weight: float = 0.0
    target: tuple[float, ...] = (0.0,) * len(FREE)
    reach: float = 0.0

    def params(self) -> dict:
        return {"goal": [self.effort, self.push, self.gap, self.reach_weight], "target": list(self.target),
                "reach": self.reach}


def box(ph: Phase) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Default variable bounds as control-point arrays (P lo, P hi, A lo, A hi)."""
    n, nz, na = ph.n, len(FREE), len(formulation.ALPHAS)
    plo, phi = np.full((n, nz), -np.inf), np.full((n, nz), np.inf)
    plo[:, HEAD] = phi[:, HEAD] = 0.0  # neck fixed upright (Sec. 6.2)
    plo[:, ARM], phi[:, ARM] = op3.JOINT_LIMITS[op3.ARMS[0]]
    return plo, phi, np.zeros((n, na)), np.ones((n, na))


def solve(ph: Phase, x0, bounds_box, params: dict, bounds: dict[str, tuple]) -> tuple[np.ndarray, dict]:
    """Run one phase NLP from `x0` (control points); `bounds` replaces the bounds of named row blocks.
    Returns the control points and the outcome (with `extra`, the values of the variables after them)."""
    plo, phi, alo, ahi = bounds_box
    free = np.full(ph.lift.size1_out(0), np.inf)
    ctrl = ph.join(plo, alo).size
    lbx = np.r_[ph.join(plo, alo), -free, np.zeros(ph.n_extra)]
    ubx = np.r_[ph.join(phi, ahi), free, np.ones(ph.n_extra)]
    x0 = np.clip(x0, lbx[:ctrl], ubx[:ctrl])
    x0 = np.r_[x0, np.array(ph.lift(*ph.split(x0), params["duration"])).ravel(), np.full(ph.n_extra, 0.25)]
    lbg, ubg = ph.lbg.copy(), ph.ubg.copy()
    for block, (lo, hi) in bounds.items():
        lbg[ph.blocks[block]], ubg[ph.blocks[block]] = lo, hi
    p = np.concatenate([np.asarray(params[k], dtype=float).T.ravel() for k in ph.params])
    start = time.perf_counter()
    sol = ph.solver(x0=x0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg, p=p)
    elapsed = time.perf_counter() - start
    stats = ph.solver.stats()
    x = np.array(sol["x"]).ravel()
    outcome = {"status": stats["return_status"], "success": bool(stats["success"]),
               "iterations": int(stats["iter_count"]), "solve_time_s": elapsed, "cost": float(sol["f"]),
               "extra": x[x.size - ph.n_extra:].tolist()}
    return x[:ctrl], outcome
