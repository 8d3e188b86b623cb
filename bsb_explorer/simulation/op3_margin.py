"""The OP3's plan from a push below its BSB that keeps the widest margin to its limits.

A push of k < 1 times the BSB leaves the BSB NLP without an objective (qdot(0) is given), and a bare
feasible point hugs the limits as the boundary solution does: measured at 0.6 kg, hip 0.19 m, sl = 0,
the plans for k = 0.8-0.95 put a sole's CoP within 0.3 mm of its toe and end with the CoM at 0.035-0.061
m of a 0.0635 m half sole, so the first tracking error of the simulated robot tips a foot. This NLP
is the BSB NLP (`problems.op3_bsb`, the same variables and bounds, its rows but
`settings.MARGIN_IMPLIED_ROWS`) with one more variable, the margin s, maximised, and rows that keep
the limits the BSB says bind (torque, the torque-speed hexagon, both soles' CoP, the final CoM range)
a fraction s of its half range inside it, and that ends with the whole robot at rest (`_rest_rows`).
The reduced mechanism's plans do the same by bisection on a limit scale
(`reference.widest_margin_plan`); here the margin is one variable, so one solve finds it.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from bsb_explorer.models import op3, op3_pose
from bsb_explorer.problems import op3_bsb, sample_derivatives
from bsb_explorer.problems import op3_formulation as formulation
from bsb_explorer.simulation.settings import FEASIBLE, MARGIN_IMPLIED_ROWS, MARGIN_IPOPT

_SOLVERS: dict[int, tuple[ca.Function, np.ndarray, np.ndarray]] = {}
"""Margin solvers by the id of their BSB problem (`op3_bsb.problem` keeps every one for the process)."""


def _margin_rows(prob, w, params) -> ca.SX:
    """One sample's rows that are >= 0 when every bounded quantity there keeps the margin s: w is the
    sample's lifted vector (`problems.op3_bsb`) with s appended, params the NLP's (m, sign)."""
    nz, s = prob.nz, w[-1]
    out = op3_bsb.at_sample(prob.instant, nz, w, params[0])
    names = list(op3.JOINT_NAMES)
    tau = out["tau"] / op3.TORQUE_LIMIT
    speed = ca.vertcat(*[out["qd"][names.index(j)] for j in op3.ACTUATED_JOINTS]) / op3.SPEED_LIMIT
    weight = (op3_pose.stance_model(prob.description)[0].mass + 1.0) * op3.GRAVITY  # the NLP's force scale
    half = (op3.SOLE_TOE - op3.SOLE_HEEL) / 2
    fn2, m2 = out["force2"][1] / weight, out["moment2"] / weight
    rows = []
    # |value| <= 1 - s; not the joint speed itself, which the push sets at t = 0 (k times the BSB's,
    # at its bound where the BSB is speed-limited): a margin on it would be 1 - k whatever the plan
    for value in (tau, tau + speed):
        rows += [1 - s - value, 1 - s + value]
    a5 = w[3 * nz + formulation.ALPHAS.index("alpha5")]  # foot 1's CoP as a fraction of its sole
    rows += [a5 - s / 2, 1 - s / 2 - a5]
    rows += [m2 - (op3.SOLE_HEEL + s * half) * fn2, (op3.SOLE_TOE - s * half) * fn2 - m2]
    return ca.vertcat(*rows)


def _final_com_rows(prob, s, mass) -> list:
    """The final CoM X (eq. 15) a margin s inside its range (rows >= 0)."""
    out = op3_bsb.at_sample(prob.instant, prob.nz, prob.sampling["w"][:, -1], mass)
    com_lo, com_hi = op3_bsb.final_com_range(prob.step_length)
    com_half = (com_hi - com_lo) / 2
    return [out["com"][0] - com_lo - s * com_half, com_hi - s * com_half - out["com"][0]]


def _rest_rows(prob):
    """Rates and accelerations of every free coordinate at T (rows = 0): the robot at rest at the end.
    The BSB's own end (eq. 15) stills only the CoM; its solutions end with joints still turning
    (measured: the knees at 1.6 rad/s, 28 rad/s^2 in a k = 0.8 plan), and a servo that then holds
    the final pose stops them at once, which tipped the simulated feet 0.2 s after every such plan."""
    return prob.sampling["w"][prob.nz:3 * prob.nz, -1]


def margin_nlp(prob) -> tuple[dict, dict, np.ndarray, np.ndarray]:
    """The margin NLP of a built BSB problem: (nlp, its derivatives for nlpsol, lbg, ubg).

    Its rows: the BSB NLP's but MARGIN_IMPLIED_ROWS, then each sample's margin rows (`_margin_rows`), the
    final CoM's and the rest at T; derivatives assembled from one sample's
    (`problems.sample_derivatives`), as the BSB NLP's are."""
    nlp, sampling = prob.nlp, prob.sampling
    x, mass, s = nlp["x"], nlp["p"][0], ca.SX.sym("s")
    samples = sampling["w"].shape[1]
    w = ca.vertcat(sampling["w"], ca.repmat(s, 1, samples))
    ws, ps = ca.SX.sym("w", w.shape[0]), ca.SX.sym("p", nlp["p"].numel())
    margin = ca.Function("op3_margin_rows", [ws, ps], [_margin_rows(prob, ws, ps)])
    per_sample = margin.size1_out(0)
    kinds = [ca.Function(f"op3_margin_{f.name()}", [ws, ps], [ca.vertcat(f(ws[:-1], ps), margin(ws, ps))])
             for f in sampling["rows"]]
    extra = ca.vertcat(*[margin(w[:, k], nlp["p"]) for k in range(samples)], *_final_com_rows(prob, s, mass))
    rest = _rest_rows(prob)
    drop = set(sum((prob.boundary_rows[name] for name in MARGIN_IMPLIED_ROWS), []))
    keep = [i for i in range(nlp["g"].numel()) if i not in drop]  # the samples' rows come before these
    g = ca.vertcat(nlp["g"][keep], extra, rest)
    offset = len(keep)
    rows_at = [list(at) + list(range(offset + k * per_sample, offset + (k + 1) * per_sample))
               for k, at in enumerate(sampling["rows_at"])]
    lbg = np.r_[prob.lbg[keep], np.zeros(extra.shape[0] + rest.shape[0])]
    ubg = np.r_[prob.ubg[keep], np.full(extra.shape[0], np.inf), np.zeros(rest.shape[0])]
    out = {"x": ca.vertcat(x, s), "p": nlp["p"], "f": -s, "g": g}
    derivatives = sample_derivatives.derivatives(out, w, rows_at, sampling["kinds"], kinds, "op3_margin_sample")
    return out, derivatives, lbg, ubg


def _solver(prob) -> tuple[ca.Function, np.ndarray, np.ndarray]:
    """The margin NLP's solver, with its row bounds (built once per process)."""
    key = id(prob)
    if key not in _SOLVERS:
        nlp, derivatives, lbg, ubg = margin_nlp(prob)
        # The BSB NLP's options under MARGIN_IPOPT: its iteration cap decides where a solve ends, and
        # the BSB's CPU cap (`op3_settings.MAX_CPU_S`) comes along, which only stops a solve stuck in
        # MUMPS re-allocations (two margin solves of the simulation build ran 14 min before it).
        opts = {**prob.opts, **derivatives, "ipopt": {**prob.opts["ipopt"], **MARGIN_IPOPT}}
        _SOLVERS[key] = (ca.nlpsol("op3_margin", "ipopt", nlp, opts), lbg, ubg)
    return _SOLVERS[key]


def widest_margin_x(prob, z0: np.ndarray, initial_rates: np.ndarray, start_x: np.ndarray,
                    mass: float) -> tuple[np.ndarray, float] | None:
    """The decision vector (as `op3_bsb.evaluate` reads it) of the plan from pose `z0` with the free
    coordinates' rates `initial_rates` that keeps the widest margin, and that margin (a fraction of
    every limit's half range), started from `start_x` (a feasible plan of the same start); None if
    IPOPT finds none."""
    solver, lbg, ubg = _solver(prob)
    lbx, ubx = op3_bsb.start_bounds(prob, z0, initial_rates)
    x0 = np.array(start_x, dtype=float)
    n = prob.spline.n_ctrl
    for last in (n - 2, n - 1):  # the last three control points equal: at rest at T from the first iterate
        x0[last: n * prob.nz: n] = x0[n - 3: n * prob.nz: n]
    x0 = np.clip(x0, lbx[: len(start_x)], ubx[: len(start_x)])
    x0 = np.r_[x0, np.array(prob.lift(x0)).ravel()]
    sol = solver(x0=np.r_[x0, 0.0], lbx=np.r_[lbx, 0.0], ubx=np.r_[ubx, 1.0], lbg=lbg, ubg=ubg, p=[mass, 1.0])
    x = np.array(sol["x"]).ravel()
    g = np.array(sol["g"]).ravel()
    violation = max(np.max(lbg - g), np.max(g - ubg), np.max(np.r_[lbx, 0.0] - x), np.max(x - np.r_[ubx, 1.0]))
    if not np.isfinite(x).all() or violation > FEASIBLE:
        return None
    return x[: len(start_x)], float(x[-1])
