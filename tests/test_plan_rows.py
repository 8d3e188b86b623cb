"""The NLPs of the OP3's simulation plans (a push's initial rates given) have independent equality
rows: a row dependent on others makes IPOPT's KKT matrix singular, and MUMPS then delays pivots by
the tens of thousands (`op3_bsb.row_bounds`, `settings.MARGIN_IMPLIED_ROWS`)."""

import numpy as np
import pytest

from bsb_explorer.conditions import Op3Condition
from bsb_explorer.models import op3_pose
from bsb_explorer.problems import op3_bsb


@pytest.fixture(scope="module")
def plan():
    """The sl = 0 NLP, a start pose with rates given, and a point that starts there and is at rest
    at T (the last three control points equal, as the margin NLP's start is)."""
    condition = Op3Condition(mass=0.6, hip_height=0.17)
    prob = op3_bsb.problem(condition.step_length)
    n, nz = prob.spline.n_ctrl, prob.nz
    z0 = np.asarray(op3_pose.initial_pose(condition.hip_height, condition.step_length, condition.mass)["z"])
    rates = np.linspace(0.1, 0.3, nz)
    lbx, ubx = op3_bsb.start_bounds(prob, z0, rates)
    rng = np.random.default_rng(3)
    x = op3_bsb._cold_start(prob, z0) + rng.normal(scale=0.02, size=n * (nz + 3))
    for last in (n - 2, n - 1):
        x[last: n * nz: n] = x[n - 3: n * nz: n]
    fixed = lbx[: x.size] == ubx[: x.size]
    x[fixed] = lbx[: x.size][fixed]
    return prob, np.r_[x, np.array(prob.lift(x)).ravel()], lbx, ubx


def _equality_rank_deficit(jac_g, x, p, lbx, ubx, lbg, ubg) -> int:
    """How many of the equality rows (lbg == ubg) depend on the others, over the free variables."""
    _, jac = jac_g(x, p)
    rows = np.asarray(jac.full())[np.flatnonzero(lbg == ubg)][:, np.flatnonzero(lbx != ubx)]
    return rows.shape[0] - np.linalg.matrix_rank(rows)


def test_with_the_rates_given_the_bsb_nlps_equality_rows_are_independent(plan):
    prob, x, lbx, ubx = plan
    jac_g = prob.derivatives["jac_g"]
    assert _equality_rank_deficit(jac_g, x, [0.6, 1.0], lbx, ubx, *op3_bsb.row_bounds(prob, True)) == 0
    # the check can fail: bounded, eq. 12's CoM Y velocity row is one dependent row
    assert _equality_rank_deficit(jac_g, x, [0.6, 1.0], lbx, ubx, *op3_bsb.row_bounds(prob)) == 1


@pytest.mark.parametrize("implied, deficit", [(None, 0), ((), 5)])
def test_the_margin_nlps_equality_rows_are_independent(plan, monkeypatch, implied, deficit):
    """Without MARGIN_IMPLIED_ROWS; with all of them kept (the check can fail), five dependent rows:
    the constant CoM Y velocity at t = 0 and the final CoM velocity and acceleration the rest implies."""
    from bsb_explorer.simulation import op3_margin

    if implied is not None:
        monkeypatch.setattr(op3_margin, "MARGIN_IMPLIED_ROWS", implied)
    prob, x, lbx, ubx = plan
    nlp, derivatives, lbg, ubg = op3_margin.margin_nlp(prob)
    assert _equality_rank_deficit(derivatives["jac_g"], np.r_[x, 0.1], [0.6, 1.0], np.r_[lbx, 0.0],
                                  np.r_[ubx, 1.0], lbg, ubg) == deficit
