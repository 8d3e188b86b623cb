"""What the simulated robot tracks, and where it starts (docs: DESIGN.md, Forward simulation).

The push is the NLP's initial state: the BSB solution leaves the pose with joint velocities qdot(0)
that keep the feet fixed (J qdot = 0); k qdot(0) keeps them fixed too (the constraint is linear) and
gives k times the BSB's CoM velocity. For k < 1 a plan from that very start exists: the BSB NLP with
qdot(0) fixed at k times the BSB's instead of maximised (the opt-in `initial_velocity` /
`initial_rates` of the problems). For k >= 1 none does beyond the boundary, so the robot tracks the
boundary solution itself (at k = 1 it is the plan from the start).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bsb_explorer.conditions import Op3Condition, ReducedCondition
from bsb_explorer.simulation.controller import SERVO_RATE, TorqueLimits
from bsb_explorer.simulation.settings import FREE_SPLIT, MARGIN_BISECTIONS


@dataclass(frozen=True)
class Reference:
    """Actuated-joint plan on the servo grid: positions, rates and feed-forward torques (rows: times).
    Beyond the last time the robot holds the plan's final (static) state."""

    t: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    tau: np.ndarray
    kind: str  # "static", "from_start", "boundary", or "boundary_fallback" (the plan from the start failed)
    com_y: np.ndarray | None = None  # the plan's CoM height: a fall is measured against it

    def padded(self, ticks: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, qdot, tau) for `ticks` servo ticks: the plan, then its final state at rest."""
        extra = max(0, ticks - len(self.t))

        def pad(a: np.ndarray, last: np.ndarray) -> np.ndarray:
            return np.vstack([a[:ticks], np.repeat(last[None, :], extra, axis=0)])

        return pad(self.q, self.q[-1]), pad(self.qdot, np.zeros_like(self.qdot[-1])), pad(self.tau, self.tau[-1])

    def com_heights(self, ticks: int) -> np.ndarray | None:
        """The plan's CoM height for `ticks` servo ticks (its final one after the plan), if known."""
        if self.com_y is None:
            return None
        return np.r_[self.com_y[:ticks], np.full(max(0, ticks - len(self.com_y)), self.com_y[-1])]


@dataclass(frozen=True)
class Push:
    """One simulation case: the pose (all coordinates), the push (qvel), the plan and the limits."""

    qpos: np.ndarray
    qvel: np.ndarray
    reference: Reference
    hold: Reference  # the static pose before the push (settling on the soft contact)
    limits: TorqueLimits
    sensor: np.ndarray  # (actuated x nq): the controlled coordinates are sensor @ qpos, rates sensor @ qvel
    bsb_velocity: float | None
    initial_velocity: float  # CoM X velocity of the push, k times the BSB's
    release_tick: int | None = None  # servo tick of `reference` at which the object leaves the hands


def servo_times(duration: float) -> np.ndarray:
    return np.arange(0.0, duration + 0.5 / SERVO_RATE, 1.0 / SERVO_RATE)


def static_reference(q: np.ndarray, tau: np.ndarray) -> Reference:
    return Reference(np.zeros(1), q[None, :], np.zeros((1, q.size)), tau[None, :], "static")


# --- reduced mechanism ------------------------------------------------------------------------------


def widest_margin_plan(problem, args: tuple, bsb, qdot0: np.ndarray):
    """The plan from the start that keeps the widest common margin to the CoP and torque limits.

    Balancing from a push below the BSB is a feasibility problem, and a bare feasible point hugs the
    limits as the boundary solution does (its CoP sits on the sole's edge: measured), so any tracking
    correction would tip the foot. Instead the limits (torque bound and BoS) are scaled by s and the
    smallest s that still balances the push is found by bisection: that plan stays (1 - s) inside
    both limits. None if the push cannot be balanced at all (then the boundary is tracked).
    """
    torque_ub, bos, mass, direction = args

    def plan(scale: float, warm):
        raw = problem.solve(scale * torque_ub, scale * bos, mass, direction, warm=warm, initial_velocity=qdot0)
        return raw if raw.success else None

    best = plan(1.0, bsb)
    if best is None:
        return None
    lo, hi = 0.0, 1.0
    for _ in range(MARGIN_BISECTIONS):
        mid = 0.5 * (lo + hi)
        raw = plan(mid, best)
        if raw is None:
            lo = mid
        else:
            best, hi = raw, mid
    return best


def reduced_push(condition: ReducedCondition, k: float, bsb=None) -> Push:
    """The push of k times the BSB for a reduced condition (`bsb`: its raw solution, else solved
    here); raises ValueError if there is no BSB."""
    from bsb_explorer.models.reduced import initial_pose
    from bsb_explorer.problems.reduced_bsb import reduced_problem

    problem = reduced_problem()
    mech = problem.mech
    args = (condition.torque_scale * mech.tau_ref, condition.bos_scale * mech.bos_ref, condition.mass,
            condition.direction)
    bsb = problem.solve(*args) if bsb is None else bsb
    if not bsb.success:
        raise ValueError(f"no BSB for this condition ({bsb.status}): nothing to push against")
    times = servo_times(problem.disc.duration)
    boundary = problem.trajectory(bsb, times)
    qdot0 = k * boundary["qdot"][0]
    plan, kind = boundary, "boundary"
    if k < 1.0:
        raw = widest_margin_plan(problem, args, bsb, qdot0)
        plan, kind = (boundary, "boundary_fallback") if raw is None else (problem.trajectory(raw, times), "from_start")
    q0 = initial_pose(mech, condition.mass)
    gravity = np.asarray(problem.fns["tau"](q0, np.zeros(2), np.zeros(2), condition.mass)).ravel()
    zeros = np.zeros(3)  # the support link's planar root: at the origin, flat, at rest
    # q1 is link 1's angle from the vertical (models/reduced.py), so the servo of joint 1 is fed the
    # support's pitch plus the joint angle, as an inclinometer on link 1 would: fed the joint angle
    # alone, its PD would act on the near-massless support link and go unstable at the servo rate.
    sensor = np.array([[0.0, 0.0, 1.0, 1.0, 0.0], [0.0, 0.0, 0.0, 0.0, 1.0]])
    return Push(
        qpos=np.r_[zeros, q0], qvel=np.r_[zeros, qdot0],
        reference=Reference(times, plan["q"], plan["qdot"], plan["tau"], kind, plan["com"][:, 1]),
        hold=static_reference(q0, gravity),
        limits=TorqueLimits(args[0], mech.qdot_max, hexagon=False), sensor=sensor,
        bsb_velocity=float(boundary["com_vel"][0, 0]), initial_velocity=float(k * boundary["com_vel"][0, 0]),
    )


# --- OP3 ------------------------------------------------------------------------------------------


def op3_boundary(condition: Op3Condition, stored: dict | None = None) -> dict:
    """The BSB a push of `condition` is measured against (`settings.OP3_BSB`): `stored` itself when
    it is a solved result (its decision vector is stored exact), else solved here, started from it."""
    from bsb_explorer.problems import op3_bsb

    if stored is not None and stored.get("success") and "warm_start" in stored:
        return stored
    return op3_bsb.solve_op3(condition, warm=stored)


def op3_push(condition: Op3Condition, k: float, bsb: dict | None = None) -> Push:
    """The push of k times the BSB for an OP3 condition (`bsb`: its solved result, else solved here)."""
    from bsb_explorer.models import op3, op3_pose
    from bsb_explorer.problems import op3_bsb
    from bsb_explorer.simulation import op3_margin

    bsb = bsb or op3_bsb.solve_op3(condition)
    if not bsb["success"]:
        raise ValueError(f"no BSB for this condition ({bsb['status']}): nothing to push against")
    prob = op3_bsb.problem(condition.step_length, condition.description, condition.limits)
    times = servo_times(prob.spline.duration)
    boundary = op3_bsb.evaluate(prob, bsb["warm_start"]["x"], condition.mass, times)
    qdot0 = k * boundary["qd"][0]
    z0 = np.asarray(bsb["warm_start"]["x"][:: prob.spline.n_ctrl][: prob.nz])
    plan, kind = boundary, "boundary"
    if k < 1.0:
        names = list(op3.JOINT_NAMES)
        free = [names.index(group[0]) for group in op3_pose.FREE_COORDINATES]
        start = {"warm_start": {"x": op3_bsb.scaled(prob, bsb["warm_start"]["x"], k).tolist()}}  # OP3_PLAN_START
        raw = op3_bsb.solve_op3(condition, warm=start, initial_rates=qdot0[free])
        plan, kind = boundary, "boundary_fallback"
        if raw["success"]:
            # a feasible plan from the start, then the one with the widest margin to the limits
            x = np.asarray(raw["warm_start"]["x"])
            widest = op3_margin.widest_margin_x(prob, z0, qdot0[free], x, condition.mass)
            plan, kind = op3_bsb.evaluate(prob, x if widest is None else widest[0], condition.mass, times), "from_start"
    hold = prob.instant(z0, np.zeros(prob.nz), np.zeros(prob.nz), FREE_SPLIT, condition.mass)
    hold = dict(zip(prob.instant.name_out(), hold))
    act = slice(len(op3.BASE_JOINTS), len(op3.JOINT_NAMES))
    q0 = np.asarray(plan["q"][0])
    return Push(
        qpos=q0, qvel=qdot0,
        reference=Reference(times, plan["q"][:, act], plan["qd"][:, act], plan["tau"], kind, plan["com"][:, 1]),
        hold=static_reference(q0[act], np.asarray(hold["tau"]).ravel()),
        limits=TorqueLimits(op3.TORQUE_LIMIT, op3.SPEED_LIMIT, hexagon=True),
        sensor=np.eye(len(op3.JOINT_NAMES))[act],
        bsb_velocity=float(boundary["com_vel"][0, 0]), initial_velocity=float(k * boundary["com_vel"][0, 0]),
    )


# --- OP3 lifting ----------------------------------------------------------------------------------
def lift_push(result: dict) -> Push:
    """The simulation case of a solved lifting task (`problems.lifting.solve_task`'s result, as
    stored): at rest in the squat, tracking the task's trajectory (both phases), the object gone from
    T1 for a release. There is no push: `initial_velocity` is the planned CoM X velocity at T1 (of the
    CoM the basin judges), `bsb_velocity` the basin's bound on it at that CoM X (None without a basin)."""
    from bsb_explorer.models import op3

    traj = result.get("trajectory")
    if not result.get("feasible") or traj is None:
        raise ValueError(f"the lifting task has no trajectory to track ({result.get('status')})")
    t = np.asarray(traj["t"], dtype=float)
    times = servo_times(t[-1])
    # T1 appears twice on the report grid (the state may jump there): interpolate each phase on its own
    phase = np.asarray(traj["phase"])
    in_phase2 = times > result["T1"]

    def on_grid(values) -> np.ndarray:
        values = np.asarray(values, dtype=float)
        out = np.empty((times.size, values.shape[1]))
        for p, mask in ((0, ~in_phase2), (1, in_phase2)):
            rows = phase == p
            out[mask] = np.column_stack([np.interp(times[mask], t[rows], col) for col in values[rows].T])
        return out

    act = slice(len(op3.BASE_JOINTS), len(op3.JOINT_NAMES))
    q, qdot, tau, com = (on_grid(traj[k]) for k in ("q", "qdot", "tau", "com"))
    mass = np.asarray(traj["object_mass"], dtype=float)
    release = int(np.searchsorted(times, result["T1"], side="right")) if mass[-1] < mass[0] else None
    state = result.get("standing_state") or {}
    bounds = state.get("bsb_velocity_range")
    return Push(
        qpos=q[0], qvel=np.zeros(q.shape[1]),
        reference=Reference(times, q[:, act], qdot[:, act], tau, "lifting", com[:, 1]),
        hold=static_reference(q[0, act], tau[0]),  # the trajectory starts at rest in the squat
        limits=TorqueLimits(op3.TORQUE_LIMIT, op3.SPEED_LIMIT, hexagon=True),
        sensor=np.eye(len(op3.JOINT_NAMES))[act],
        bsb_velocity=None if bounds is None else float(bounds[1]),
        initial_velocity=float(state.get("com_xdot", 0.0)), release_tick=release,
    )
