"""The BSB point NLP of the reduced-order mechanism (eq. 11-15 for one support contact).

Decision variables are the B-spline control points of both joints, so q, qdot, qddot are analytic and
the torques follow from inverse dynamics: there are no dynamics defects to satisfy. Joint speeds are
bounded on the derivative's control points (convex hull: holds for all t); torque, CoP, normal force
and friction are sampled several times inside every knot interval. The NLP and its derivatives are
built once per discretisation; mass, BoS, torque limit, pose and direction change only parameters and
bounds. A solve starts a new SQP solver over those derivatives, or a sweep carries one along its own
chain of solves (`SqpChain`), so that no QP state passes between sweeps or points that are not one
chain (see `reduced_settings.SQP_CHAIN`).
"""

from __future__ import annotations

import ctypes
import os
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager, redirect_stdout
from dataclasses import dataclass, field
from functools import lru_cache

import casadi as ca
import numpy as np

from .. import native
from ..conditions import ReducedCondition
from ..dynamics.reduced import symbolic_functions
from ..models.reduced import ReducedMechanism, initial_pose
from .bspline import UniformBSpline
from .reduced_settings import FRESH_SQP, IPOPT_OPTIONS, MAX_CPU_S, MAX_ITER, SQP_OPTIONS, Discretisation, settings

ACTIVE_TOL = 1e-3  # relative closeness to a bound that counts as active
ACTIVE_KEYS = ("torque_t0", "torque_any", "cop", "cop_any", "velocity_limit", "friction")
_SIGNAL_ROWS = np.cumsum([2, 2, 2, 2, 2, 1, 2, 2, 2])
"""Row ends of q, qdot, qddot, tau, contact force, Hdot, CoM, CoM velocity, CoM acceleration in the
trajectory evaluator's stacked output."""

_LIBC = ctypes.CDLL(None)


@contextmanager
def quiet_stdout():
    """Silence standard output for the duration: qpOASES prints a banner there, which must stay JSON-only.

    CasADi writes through Python's sys.stdout and the native libraries through file descriptor 1, so
    both are silenced. Solver failures still surface: as statuses, and CasADi errors as exceptions.
    """
    sys.stdout.flush()
    saved = os.dup(1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    os.close(devnull)
    try:
        with open(os.devnull, "w") as sink, redirect_stdout(sink):
            yield
    finally:
        _LIBC.fflush(None)  # C stdio buffers what the library printed; drop it before fd 1 comes back
        os.dup2(saved, 1)
        os.close(saved)


@dataclass
class RawSolution:
    """What one IPOPT call returns, before it is turned into a result."""

    x: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray
    objective: float
    success: bool
    status: str
    solver: str
    iterations: int
    solve_time_s: float
    params: dict = field(default_factory=dict)
    attempts: tuple[str, ...] = ()  # every attempt's return status, in order (SQP, IPOPT warm, IPOPT cold)


class SqpChain:
    """The SQP solver of one chain of neighbouring solves (a sweep): each NLP's first QP hot-starts from
    the last QP of the one before. Replaced by a new solver after an SQP attempt that did not converge,
    whose QP state may be broken (`reduced_settings.SQP_CHAIN`)."""

    def __init__(self, problem: ReducedBSB) -> None:
        self._problem = problem
        self._solver: ca.Function | None = None

    def solver(self) -> ca.Function:
        """The chain's solver (a new one at the start and after a failure); call under quiet_stdout."""
        if self._solver is None:
            self._solver = self._problem._fresh_sqp()
        return self._solver

    def failed(self) -> None:
        """The last SQP attempt did not converge: the next solve starts a new solver."""
        self._solver = None


class ReducedBSB:
    """Builds the reduced-order BSB NLP once and solves it for any (mass, torque limit, BoS, direction)."""

    def __init__(
        self,
        mech: ReducedMechanism = ReducedMechanism(),
        disc: Discretisation = Discretisation(),
        max_iter: int = MAX_ITER,
        max_cpu_s: float = MAX_CPU_S,
    ) -> None:
        self.mech, self.disc = mech, disc
        self.max_iter, self.max_cpu_s = max_iter, max_cpu_s
        self.spline = UniformBSpline(disc.n_ctrl, disc.duration)
        self.fns = symbolic_functions(mech)
        self._evaluators: dict[bytes, ca.Function] = {}
        self._build()

    def settings(self) -> dict:
        """Everything that changes a solution besides the condition; hashed into the storage key."""
        return settings(self.mech, self.disc, self.max_iter)

    # --- construction -------------------------------------------------------------------------
    def _build(self) -> None:
        n = self.disc.n_ctrl
        ctrl = ca.SX.sym("P", n, 2)
        m_obj, half_bos, sign = ca.SX.sym("m_object"), ca.SX.sym("half_bos"), ca.SX.sym("sign")
        times = self.spline.sample_times(self.disc.samples_per_interval)
        self.sample_times = times
        q, qd, qdd = self._joint_states(ctrl, times)
        k = times.size
        tau = self.fns["tau"].map(k)(q, qd, qdd, m_obj)
        force, _ = self.fns["contact"].map(k)(q, qd, qdd, m_obj)
        ft, fn = force[0, :], force[1, :]
        com, com_vel, com_acc = self.fns["com"].map(k)(q, qd, qdd, m_obj)
        mu = self.mech.mu
        hull = ca.mtimes(ca.DM(self.spline.derivative_hull()), ctrl)

        groups = {
            "tau": ca.vec(tau),  # bounds set per call: +-tau_ub
            "cop": ca.vec(ca.vertcat(tau[0, :] - half_bos * fn, -tau[0, :] - half_bos * fn)),
            "normal": fn.T,
            "friction": ca.vec(ca.vertcat(ft - mu * fn, -ft - mu * fn)),
            "speed": ca.vec(hull),
            "initial": ca.vertcat(com_vel[1, 0], com_acc[1, 0]),
            "final_x": com[0, -1],
            "final_rest": ca.vertcat(com_vel[:, -1], com_acc[:, -1]),
        }
        self._slices, start = {}, 0
        for name, expr in groups.items():
            self._slices[name] = slice(start, start + expr.numel())
            start += expr.numel()
        g = ca.vertcat(*groups.values())
        objective = -sign * com_vel[0, 0]
        x, p = ca.vec(ctrl), ca.vertcat(m_obj, half_bos, sign)
        self._nlp = ca.Function("bsb_reduced_nlp", [x, p], [objective, g], ["x", "p"], ["f", "g"])
        with quiet_stdout():
            template = ca.nlpsol("bsb_reduced_sqp", "sqpmethod", self._nlp, SQP_OPTIONS | FRESH_SQP)
            ipopt = IPOPT_OPTIONS | {"max_iter": self.max_iter, "max_cpu_time": self.max_cpu_s}
            self._ipopt = ca.nlpsol("bsb_reduced_ipopt", "ipopt", self._nlp, {"print_time": False, "ipopt": ipopt})
        # The SQP's functions, compiled in the background (`native.compiled_later`): bitwise the same
        # numbers, a third off a sweep (measured: 3 sweeps 2.18 s -> 1.53 s, the same paths), and a
        # 37 s compile once per machine that no solve waits for.
        self._sqp_functions = native.compiled_later(
            [template.get_function("nlp_jac_fg"), template.get_function("nlp_hess_l"), self._nlp], "reduced_sqp")
        self._sqp_parts: tuple[ca.Function, dict] | None = None
        self._ng = g.numel()

    def _sqp_oracle_and_derivatives(self) -> tuple[ca.Function, dict]:
        """The SQP's NLP function and derivatives, the compiled ones once they are there. The line search's
        f and g are derived from the oracle on every build: through an MX call of the SX function that is
        a wrapper (a 0.2 ms build) rather than a symbolic copy of 680 rows (1.3 ms, measured)."""
        jac_fg, hess_lag, nlp = self._sqp_functions.current()
        if self._sqp_parts is None or self._sqp_parts[1]["jac_fg"] is not jac_fg:
            xs, ps = ca.MX.sym("x", nlp.size1_in(0)), ca.MX.sym("p", nlp.size1_in(1))
            oracle = ca.Function("bsb_reduced_nlp_mx", [xs, ps], nlp(xs, ps), ["x", "p"], ["f", "g"])
            self._sqp_parts = (oracle, {"jac_fg": jac_fg, "hess_lag": hess_lag})
        return self._sqp_parts

    def _fresh_sqp(self) -> ca.Function:
        """An SQP solver whose QP solver has solved nothing yet (see SQP_CHAIN); call under quiet_stdout."""
        oracle, derivatives = self._sqp_oracle_and_derivatives()
        return ca.nlpsol("bsb_reduced_sqp", "sqpmethod", oracle, SQP_OPTIONS | FRESH_SQP | derivatives)

    def _joint_states(self, ctrl, times: np.ndarray):
        """q, qdot, qddot (2 x len(times)) of control points `ctrl` (numeric or symbolic)."""
        return tuple(ca.mtimes(ca.DM(self.spline.basis(times, d)), ctrl).T for d in range(3))

    # --- solving ------------------------------------------------------------------------------
    def bounds(self, torque_ub: float, q0: np.ndarray) -> tuple[np.ndarray, ...]:
        """Variable and constraint bounds for one condition."""
        n = self.disc.n_ctrl
        lbx, ubx = np.full(2 * n, -np.inf), np.full(2 * n, np.inf)
        lbx[[0, n]] = ubx[[0, n]] = q0  # q(0) = P0 is the sampled pose (eq. 12)
        lbg, ubg = np.full(self._ng, -np.inf), np.zeros(self._ng)
        s = self._slices
        lbg[s["tau"]], ubg[s["tau"]] = -torque_ub, torque_ub
        ubg[s["normal"]] = np.inf
        lbg[s["normal"]] = 0.0
        qmax = self.mech.qdot_max
        lbg[s["speed"]], ubg[s["speed"]] = -qmax, qmax
        lbg[s["initial"]] = 0.0
        reach = self.disc.final_com_range * self.mech.bos_ref
        lbg[s["final_x"]], ubg[s["final_x"]] = -reach, reach
        lbg[s["final_rest"]] = 0.0
        return lbx, ubx, lbg, ubg

    def static_guess(self, q0: np.ndarray) -> np.ndarray:
        """Control points of standing still in the start pose: feasible whenever the pose can be held."""
        return np.concatenate([np.full(self.disc.n_ctrl, q0[0]), np.full(self.disc.n_ctrl, q0[1])])

    def solve(
        self,
        torque_ub: float,
        bos: float,
        m_object: float,
        direction: str = "forward",
        warm: RawSolution | None = None,
        initial_velocity: np.ndarray | None = None,
        sqp: bool = True,
        chain: SqpChain | None = None,
    ) -> RawSolution:
        """One NLP: cold from the static guess, or warm from a neighbouring solution and multipliers.

        `initial_velocity` (opt-in, for the simulation's reference) fixes qdot(0), so the push is given
        rather than maximised: the NLP becomes the feasibility problem of balancing from that start.
        qdot(0) of a clamped spline depends on the first two control points only, so it is a bound.
        `sqp=False` leaves the SQP attempt out: IPOPT from the neighbour's point, then cold. The two
        methods can converge to different local optima from the same start, so this is the second
        opinion a curve asks for where a value looks too low. `chain` gives the SQP attempt the solver of a
        sweep's chain instead of a new one.
        """
        q0 = initial_pose(self.mech, m_object)
        lbx, ubx, lbg, ubg = self.bounds(torque_ub, q0)
        if initial_velocity is not None:
            n, slope = self.disc.n_ctrl, self.spline.basis(np.zeros(1), 1)[0, 1]
            lbx[[1, n + 1]] = ubx[[1, n + 1]] = q0 + np.asarray(initial_velocity, dtype=float) / slope
        sign = 1.0 if direction == "forward" else -1.0
        args = dict(p=[m_object, 0.5 * bos, sign], lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
        if warm is None:
            x0, multipliers = self.static_guess(q0), {}
        else:
            x0, multipliers = warm.x.copy(), {"lam_x0": warm.lam_x, "lam_g0": warm.lam_g}
            x0[[0, self.disc.n_ctrl]] = q0
        x0 = np.clip(x0, lbx, ubx)
        start = time.perf_counter()
        # Active-set SQP converges in a few iterations from a good guess. IPOPT is the fallback, first
        # from the neighbour's primal point (near the largest feasible mass only a neighbour finds the
        # thin feasible set), then cold from the static guess; infeasible is believed only after both.
        attempts = []
        if sqp:
            with quiet_stdout():
                attempts.append((self._fresh_sqp() if chain is None else chain.solver(), x0, multipliers))
        if warm is not None:
            attempts.append((self._ipopt, x0, {}))
        attempts.append((self._ipopt, self.static_guess(q0), {}))
        iterations, statuses = 0, []
        for solver, guess, extra in attempts:
            with quiet_stdout():
                out = solver(x0=guess, **extra, **args)
            stats = solver.stats()
            iterations += int(stats["iter_count"])
            statuses.append(str(stats["return_status"]))
            if stats["success"]:
                break
            if chain is not None and solver is not self._ipopt:
                chain.failed()
        elapsed = time.perf_counter() - start
        return RawSolution(
            x=np.asarray(out["x"]).ravel(),
            lam_x=np.asarray(out["lam_x"]).ravel(),
            lam_g=np.asarray(out["lam_g"]).ravel(),
            objective=float(out["f"]),
            success=bool(stats["success"]),
            status=str(stats["return_status"]),
            solver="ipopt" if solver is self._ipopt else "sqpmethod",
            iterations=iterations,
            solve_time_s=elapsed,
            params={"torque_ub": torque_ub, "bos": bos, "m_object": m_object, "direction": direction},
            attempts=tuple(statuses),
        )

    # --- evaluation ---------------------------------------------------------------------------
    def control_points(self, sol: RawSolution) -> np.ndarray:
        return sol.x.reshape(2, self.disc.n_ctrl).T

    def trajectory(self, sol: RawSolution, times: np.ndarray) -> dict[str, np.ndarray]:
        """Joint states, torques, CoM state, contact force and CoP of a solution at `times`."""
        evaluate = self._evaluator(np.asarray(times, dtype=float))
        # One stacked output, converted once: nine conversions of CasADi matrices cost as much as the
        # evaluation itself (a tenth of a new curve's time went to them, measured).
        rows = np.asarray(evaluate(self.control_points(sol), sol.params["m_object"]))
        q, qd, qdd, tau, force, hdot, com, com_vel, com_acc = np.split(rows, _SIGNAL_ROWS[:-1])
        with np.errstate(divide="ignore", invalid="ignore"):
            cop = np.where(force[1] > 0, tau[0] / force[1], np.nan)
        return {
            "t": np.asarray(times, dtype=float), "q": q.T, "qdot": qd.T, "qddot": qdd.T, "tau": tau.T,
            "com": com.T, "com_vel": com_vel.T, "com_acc": com_acc.T, "force": force.T, "cop": cop,
            "hdot_c": hdot.ravel(),
        }

    def _evaluator(self, times: np.ndarray) -> ca.Function:
        """A compiled map from control points and mass to every trajectory signal on `times` (cached)."""
        key = times.tobytes()
        if key not in self._evaluators:
            ctrl, m_obj = ca.SX.sym("P", self.disc.n_ctrl, 2), ca.SX.sym("m_object")
            q, qd, qdd = self._joint_states(ctrl, times)
            k = times.size
            tau = self.fns["tau"].map(k)(q, qd, qdd, m_obj)
            force, hdot = self.fns["contact"].map(k)(q, qd, qdd, m_obj)
            com = self.fns["com"].map(k)(q, qd, qdd, m_obj)
            stacked = ca.vertcat(q, qd, qdd, tau, force, hdot, *com)
            self._evaluators[key] = ca.Function("evaluate", [ctrl, m_obj], [stacked])
        return self._evaluators[key]

    def speed_hull(self, sol: RawSolution) -> np.ndarray:
        """Control points of qdot(t): their largest magnitude bounds the joint speed everywhere."""
        return self.spline.derivative_hull() @ self.control_points(sol)

    def active_constraints(self, sol: RawSolution, traj: dict[str, np.ndarray]) -> dict[str, bool]:
        """Which limits the solution touches (within ACTIVE_TOL of the bound), read on `traj`'s grid."""
        p = sol.params
        tau_ub, half_bos = p["torque_ub"], 0.5 * p["bos"]
        tau, fn, ft = traj["tau"], traj["force"][:, 1], traj["force"][:, 0]
        near = 1.0 - ACTIVE_TOL
        cop_ratio = np.abs(tau[:, 0]) / np.maximum(half_bos * fn, 1e-12)
        return {
            "torque_t0": bool(np.max(np.abs(tau[0])) >= near * tau_ub),
            "torque_any": bool(np.max(np.abs(tau)) >= near * tau_ub),
            "cop": bool(cop_ratio[0] >= near),
            "cop_any": bool(np.max(cop_ratio) >= near),
            "velocity_limit": bool(np.max(np.abs(self.speed_hull(sol))) >= near * self.mech.qdot_max),
            "friction": bool(np.max(np.abs(ft) / np.maximum(self.mech.mu * fn, 1e-12)) >= near),
        }

    def result(self, sol: RawSolution, frames: int = 41) -> dict:
        """The public result of one solve (docs/CONTRACTS.md): objective, status, limits, momenta, motion."""
        check = self.trajectory(sol, self.sample_times)
        motion = self.trajectory(sol, np.linspace(0.0, self.disc.duration, frames))
        velocity = float(motion["com_vel"][0, 0]) if sol.success else None
        names = list(self.mech.joint_names)
        return {
            "model": "reduced",
            "velocity": velocity,
            "success": sol.success,
            "status": sol.status,
            "solver": sol.solver,
            "iterations": sol.iterations,
            "solve_time_s": sol.solve_time_s,
            # Limits and momenta describe an optimum; an infeasible iterate has neither.
            "active": self.active_constraints(sol, check) if sol.success else dict.fromkeys(ACTIVE_KEYS, False),
            "momentum_rates": {
                "Hdot": float(motion["hdot_c"][0]) if sol.success else None,
                "Ldot_x": float(motion["force"][0, 0]) if sol.success else None,
            },
            "pose": {"joint_names": names, "q": motion["q"][0].tolist()},
            # An infeasible iterate's motion means nothing; leaving it out keeps the shipped store small.
            "trajectory": None if not sol.success else {
                "joint_names": names,
                "tau_names": names,
                "t": motion["t"].tolist(),
                "q": motion["q"].tolist(),
                "qdot": motion["qdot"].tolist(),
                "qddot": motion["qddot"].tolist(),
                "tau": motion["tau"].tolist(),
                "com": motion["com"].tolist(),
                "com_vel": motion["com_vel"].tolist(),
                "contacts": [
                    {"frame": "support", "force": motion["force"].tolist(), "cop": motion["cop"].tolist()}
                ],
            },
        }


def reduced_problem(disc: Discretisation | None = None) -> ReducedBSB:
    """The solver for one discretisation (the default one if None), built once per process."""
    return _problem(disc or Discretisation())


@lru_cache(maxsize=4)
def _problem(disc: Discretisation) -> ReducedBSB:
    return ReducedBSB(disc=disc)


def warm_up() -> Iterator[None]:
    """Builds the default discretisation's solver, what sweeps on demand use (`Family.warm_up`)."""
    reduced_problem()
    yield


def solve_reduced(condition: ReducedCondition) -> dict:
    """One BSB point of a reduced-model condition with the default discretisation (the family's solve)."""
    problem = reduced_problem()
    mech = problem.mech
    raw = problem.solve(condition.torque_scale * mech.tau_ref, condition.bos_scale * mech.bos_ref, condition.mass,
                        condition.direction)
    return problem.result(raw)
