"""Pushes below the BSB are absorbed, pushes well above it are not (MuJoCo, `ideal` variant), and the
plan from the push's actual start is the NLP with qdot(0) given."""

import json

import numpy as np
import pytest

from bsb_explorer.cli import main
from bsb_explorer.conditions import Op3Condition, ReducedCondition
from bsb_explorer.simulation import cases, reference

REDUCED = ReducedCondition(torque_scale=1.0, bos_scale=1.0, mass=0.5)
OP3 = Op3Condition(mass=0.6, hip_height=0.19, step_length=0.0)
CONTRACT = {"outcome", "balanced", "bsb_velocity", "initial_velocity", "variant", "t", "q", "com", "com_velocity",
            "foot_tilt_max", "contact_changes", "settle_time"}


@pytest.fixture(scope="module")
def op3_bsb():
    from bsb_explorer.problems.op3_bsb import solve_op3

    result = solve_op3(OP3)
    assert result["success"]
    return result


@pytest.mark.parametrize("k,balanced", [(0.8, True), (1.5, False)])
def test_reduced_push(k, balanced):
    result = cases.simulate_reduced(REDUCED, k)
    assert result["balanced"] is balanced, result["outcome"]
    assert result["initial_velocity"] == pytest.approx(k * result["bsb_velocity"])
    assert result["reference"] == ("from_start" if k < 1 else "boundary")
    if balanced:
        assert result["contact_changes"] == 0 and result["settle_time"] is not None
        assert result["foot_tilt_max"] < 0.01
    else:
        assert result["outcome"] in ("tipped", "fell")


@pytest.mark.parametrize("k,balanced", [(0.8, True), (1.5, False)])
def test_op3_push(op3_bsb, k, balanced):
    result = cases.simulate_op3(OP3, k, bsb=op3_bsb)
    assert result["balanced"] is balanced, result["outcome"]
    # the simulated push is the NLP's initial CoM velocity, k times the BSB
    assert result["com_velocity"][0][0] == pytest.approx(k * result["bsb_velocity"], abs=0.01)


def test_plan_from_the_start_begins_with_the_push(reduced):
    mech = reduced.mech
    bsb = reduced.solve(mech.tau_ref, mech.bos_ref, 0.5)
    t0 = np.zeros(1)
    qdot0 = 0.7 * reduced.trajectory(bsb, t0)["qdot"][0]
    plan = reference.widest_margin_plan(reduced, (mech.tau_ref, mech.bos_ref, 0.5, "forward"), bsb, qdot0)
    start = reduced.trajectory(plan, t0)
    assert np.allclose(start["qdot"][0], qdot0, atol=1e-9)
    assert start["com_vel"][0, 0] == pytest.approx(0.7 * reduced.trajectory(bsb, t0)["com_vel"][0, 0])
    # the widest-margin plan keeps clear of the CoP bound that the boundary solution touches
    times = reduced.sample_times
    traj = reduced.trajectory(plan, times)
    cop = np.abs(traj["tau"][:, 0]) / (0.5 * mech.bos_ref * traj["force"][:, 1])
    assert cop.max() < 0.95


def test_default_nlp_settings_are_untouched(reduced):
    # the opt-in start velocity is a bound of one solve, not part of the NLP or its settings hash
    from bsb_explorer import engine
    from bsb_explorer.conditions import stable_hash

    assert "initial_velocity" not in json.dumps(reduced.settings())
    assert engine.settings_hash("reduced") == stable_hash(reduced.settings())


def test_cli_simulate_json(capsys):
    assert main(["simulate", "reduced", "--torque-scale", "1", "--bos-scale", "1", "--mass", "0.5",
                 "--velocity-scale", "0.8", "--variant", "servo", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert CONTRACT <= set(doc)
    assert doc["variant"] == "servo" and doc["outcome"] == "balanced"
    assert len(doc["t"]) == len(doc["q"]) == len(doc["com"]) == len(doc["com_velocity"])


def test_cli_simulate_rejects_a_bad_scale(capsys):
    assert main(["simulate", "reduced", "--velocity-scale", "-1"]) == 2
    assert "--velocity-scale" in capsys.readouterr().err


def test_op3_plan_below_the_bsb_ends_at_rest_inside_its_limits(op3_bsb):
    from bsb_explorer.models import op3, op3_pose
    from bsb_explorer.problems import op3_bsb as nlp
    from bsb_explorer.simulation import op3_margin

    prob = nlp.problem(OP3.step_length, OP3.description)
    start = nlp.evaluate(prob, op3_bsb["warm_start"]["x"], OP3.mass, np.zeros(1))
    names = list(op3.JOINT_NAMES)
    rates = 0.8 * start["qd"][0][[names.index(g[0]) for g in op3_pose.FREE_COORDINATES]]
    z0 = np.asarray(op3_bsb["warm_start"]["x"][:: prob.spline.n_ctrl][: prob.nz])
    scaled = nlp.scaled(prob, op3_bsb["warm_start"]["x"], 0.8)  # the start `reference.op3_push` takes
    assert np.allclose(nlp.evaluate(prob, scaled, OP3.mass, np.zeros(1))["qd"][0], 0.8 * start["qd"][0], atol=1e-9)
    feasible = nlp.solve_op3(OP3, warm={"warm_start": {"x": scaled.tolist()}}, initial_rates=rates)
    assert feasible["success"] and feasible["iterations"] < 50, feasible["status"]
    x, margin = op3_margin.widest_margin_x(prob, z0, rates, np.asarray(feasible["warm_start"]["x"]), OP3.mass)
    plan = nlp.evaluate(prob, x, OP3.mass, np.linspace(0.0, prob.spline.duration, 41))
    assert margin > 0.05
    assert np.allclose(plan["qd"][0], 0.8 * start["qd"][0], atol=1e-6)  # it starts with the push
    assert np.abs(plan["qd"][-1]).max() < 1e-6  # and ends at rest, every joint (not only the CoM)
    cop = plan["moment1"][:, 0] / plan["force1"][:, 1]
    assert np.abs(cop).max() <= (1 - margin) * op3.SOLE_TOE + 1e-4
