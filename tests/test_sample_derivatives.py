"""The OP3 BSB NLP's derivatives assembled from one sample's (`problems.sample_derivatives`) are
CasADi's own derivatives of the same NLP, and `native` compiles them once, keeps them, and falls back
to CasADi's virtual machine where it cannot compile."""

import logging

import casadi as ca
import numpy as np
import pytest

from bsb_explorer import native
from bsb_explorer.conditions import Op3Condition
from bsb_explorer.models import op3_pose
from bsb_explorer.problems import op3_bsb


@pytest.fixture(scope="module")
def point():
    """The OP3 NLP (sl = 0.5 fl) and a point of it off every solution: a pose's cold start, shaken."""
    condition = Op3Condition(mass=0.6, hip_height=0.16, step_length=0.0635)
    prob = op3_bsb.problem(condition.step_length)
    z0 = op3_pose.initial_pose(condition.hip_height, condition.step_length, condition.mass)["z"]
    rng = np.random.default_rng(7)
    x = op3_bsb._cold_start(prob, z0) + rng.normal(scale=0.02, size=prob.spline.n_ctrl * (prob.nz + 3))
    return prob, np.r_[x, np.array(prob.lift(x)).ravel()] + rng.normal(scale=0.01, size=prob.lbx.size), rng


def _assert_casadis_own(nlp: dict, derivatives: dict, x, p, lam) -> None:
    """`derivatives` (nlpsol's jac_g, hess_lag) are CasADi's own of `nlp` at x, p, lam_g = lam."""
    lam_f, lam_g = ca.SX.sym("lam_f"), ca.SX.sym("lam_g", nlp["g"].numel())
    jac = ca.Function("reference_jac", [nlp["x"], nlp["p"]], [ca.jacobian(nlp["g"], nlp["x"])])
    hess = ca.Function("reference_hess", [nlp["x"], nlp["p"], lam_f, lam_g],
                       [ca.triu(ca.hessian(lam_f * nlp["f"] + ca.dot(lam_g, nlp["g"]), nlp["x"])[0])])
    g, J = derivatives["jac_g"](x, p)
    H = derivatives["hess_lag"](x, p, 0.7, lam)
    for ours, theirs in ((J, jac(x, p)), (H, hess(x, p, 0.7, lam))):
        assert ours.sparsity() == theirs.sparsity()
        a, b = np.array(ours.nonzeros()), np.array(theirs.nonzeros())
        assert np.all(np.abs(a - b) <= 1e-10 * (1.0 + np.abs(b)))
    reference_g = ca.Function("reference_g", [nlp["x"], nlp["p"]], [nlp["g"]])
    assert np.array_equal(np.array(g).ravel(), np.array(reference_g(x, p)).ravel())


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_the_assembled_derivatives_are_casadis_own(point, sign):
    prob, x, rng = point
    _assert_casadis_own(prob.nlp, prob.derivatives, x, [0.6, sign], rng.normal(size=prob.lbg.size))


def test_the_margin_nlps_derivatives_are_casadis_own(point):
    from bsb_explorer.simulation import op3_margin

    prob, x, rng = point
    nlp, derivatives, lbg, _ = op3_margin.margin_nlp(prob)
    _assert_casadis_own(nlp, derivatives, np.r_[x, 0.2], [0.6, 1.0], rng.normal(size=lbg.size))


def _tiny() -> ca.Function:
    x = ca.SX.sym("x", 3)
    return ca.Function("tiny", [x], [ca.sin(x) * x[0] + ca.sqrt(x[2] ** 2 + 1)])


def test_a_compiled_function_is_kept_and_computes_the_same(tmp_path, monkeypatch):
    if native._compiler() is None:
        pytest.skip("no C compiler on this machine")
    monkeypatch.setenv("BSB_EXPLORER_CACHE", str(tmp_path))
    path = native.library([_tiny()], "tiny")
    assert path is not None and path.parent == tmp_path
    (fast,) = native.compiled([_tiny()], "tiny")
    assert np.allclose(np.array(fast([0.3, -1.2, 2.0])), np.array(_tiny()([0.3, -1.2, 2.0])), rtol=1e-14)

    def no_compiling(*args, **kwargs):
        raise AssertionError("compiled again")

    monkeypatch.setattr(native.subprocess, "run", no_compiling)
    assert native.library([_tiny()], "tiny") == path


@pytest.mark.parametrize("how", ["disabled", "no compiler", "compiler fails"])
def test_without_a_compiler_the_functions_themselves_are_used(tmp_path, monkeypatch, caplog, how):
    monkeypatch.setenv("BSB_EXPLORER_CACHE", str(tmp_path))
    if how == "disabled":
        monkeypatch.setenv("BSB_EXPLORER_NATIVE", "0")
    else:
        monkeypatch.setenv("CC", "no-such-compiler" if how == "no compiler" else "false")
    tiny = _tiny()
    with caplog.at_level(logging.WARNING, logger="bsb_explorer.native"):
        assert native.compiled([tiny], "tiny") == [tiny]
    assert not list(tmp_path.glob("*.so"))
    assert ("failed" in caplog.text) == (how == "compiler fails")
