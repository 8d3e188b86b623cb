"""Solved OP3 BSB points re-checked outside the NLP with Pinocchio (issue 3, item 7).

Equalities (Newton's law for the whole body, inverse dynamics with the contact wrenches, fixed
feet) hold at every time and are checked on a fine grid to solver tolerance. Inequalities are
imposed at the NLP's constraint samples, where they hold to solver tolerance; between samples they
may bulge a little (see `op3_bsb.SAMPLES`), and the fine grid checks that margin.
"""


import numpy as np
import pinocchio as pin
import pytest

from bsb_explorer.analysis.recheck import recheck_op3 as inequality_slacks
from bsb_explorer.conditions import Op3Condition
from bsb_explorer.dynamics import plane
from bsb_explorer.models import op3, op3_pose
from bsb_explorer.problems import op3_bsb

FINE = 761
EQ_TOL = 1e-8
SOLVER_TOL = 1e-6
BETWEEN_SAMPLES = 0.01  # relative bulge allowed between samples: issue 13's 1 % (see op3_settings.SAMPLES)
PENETRATION_TOL = 5e-4  # m between samples: 1 % of COLLISION_SCALE, the bound of the re-check


CONDITIONS = [
    Op3Condition(mass=0.6, hip_height=0.19),
    Op3Condition(mass=1.2, hip_height=0.12, step_length=0.0635, direction="backward"),
]


@pytest.fixture(scope="module", params=CONDITIONS, ids=["sl0-forward", "sl-half-fl-backward"])
def solved(request):
    result = op3_bsb.solve_op3(request.param)
    assert result["success"], result["status"]
    return request.param, result


def test_result_keys_follow_the_contract(solved):
    _, result = solved
    for key in ("model", "condition", "velocity", "success", "status", "iterations", "solve_time_s",
                "active", "momentum_rates", "pose", "trajectory"):
        assert key in result
    traj = result["trajectory"]
    assert traj["joint_names"] == list(op3.JOINT_NAMES)
    assert traj["tau_names"] == list(op3.ACTUATED_JOINTS)
    assert [c["frame"] for c in traj["contacts"]] == [op3.FOOT_LINKS[s] for s in op3_pose.STANCE_ORDER]
    n = len(traj["t"])
    assert np.shape(traj["q"]) == (n, 12) and np.shape(traj["tau"]) == (n, 9)
    assert np.shape(traj["contacts"][0]["force"]) == (n, 2)
    assert set(result["active"]) == {"torque_t0", "torque_any", "cop", "cop_any", "velocity_limit", "friction"}


def test_equalities_hold_on_a_fine_grid(solved):
    condition, result = solved
    model = op3.with_object(op3.build_model(condition.description), condition.mass)
    data = model.createData()
    traj = op3_bsb.resample(result, FINE)
    total = sum(i.mass for i in model.inertias)
    weight = total * op3.GRAVITY
    g = plane.to_paper(model.gravity.linear)
    soles = op3_pose.sole_positions(condition.step_length)
    for k in range(FINE):
        q, v, a = (np.array(traj[key][k]) for key in ("q", "qdot", "qddot"))
        forces = [np.array(c["force"][k]) for c in traj["contacts"]]
        moments = [c["moment"][k] for c in traj["contacts"]]
        # Newton's law for the whole body: sum of contact forces = M (CoM acceleration - g)
        pin.centerOfMass(model, data, q, v, a)
        assert np.max(np.abs(sum(forces) - total * (plane.to_paper(data.acom[0]) - g))) < EQ_TOL * weight
        # inverse dynamics with the contact wrenches: base rows vanish, joint rows are the torques
        pin.framesForwardKinematics(model, data, q)
        fext = [pin.Force.Zero() for _ in range(model.njoints)]
        for side, x, force, moment in zip(op3_pose.STANCE_ORDER, soles, forces, moments):
            sole = data.oMf[model.getFrameId(op3.SOLE_FRAMES[side])]
            assert plane.to_paper(sole.translation) == pytest.approx([x, 0.0], abs=1e-12)  # feet fixed
            assert plane.angle_of(sole.rotation) == pytest.approx(0.0, abs=1e-12)  # and flat
            f3, m3 = plane.force_to_urdf(force, moment)
            joint = model.frames[model.getFrameId(op3.SOLE_FRAMES[side])].parentJoint
            fext[joint] += data.oMi[joint].actInv(pin.Force(f3, m3 + np.cross(sole.translation, f3)))
        tau = pin.rnea(model, data, q, v, a, fext)
        assert np.max(np.abs(tau[:3])) < EQ_TOL * weight
        assert np.max(np.abs(tau[3:] - np.array(traj["tau"][k]))) < EQ_TOL * weight
        assert q[op3.JOINT_NAMES.index("r_sho_pitch")] == q[op3.JOINT_NAMES.index("l_sho_pitch")]


def test_initial_and_final_conditions(solved):
    condition, result = solved
    traj = result["trajectory"]
    assert np.array(traj["q"][0]) == pytest.approx(result["pose"]["q"], abs=1e-9)  # eq. 12
    assert traj["com_vel"][0][0] == pytest.approx(result["velocity"], abs=1e-12)
    assert np.sign(result["velocity"]) == (1 if condition.direction == "forward" else -1)
    model = op3.with_object(op3.build_model(condition.description), condition.mass)
    data = model.createData()
    pin.centerOfMass(model, data, np.array(traj["q"][0]), np.array(traj["qdot"][0]), np.array(traj["qddot"][0]))
    assert plane.to_paper(data.vcom[0])[0] == pytest.approx(result["velocity"], abs=1e-9)
    assert abs(plane.to_paper(data.vcom[0])[1]) < SOLVER_TOL
    assert abs(plane.to_paper(data.acom[0])[1]) < SOLVER_TOL
    pin.centerOfMass(model, data, np.array(traj["q"][-1]), np.array(traj["qdot"][-1]), np.array(traj["qddot"][-1]))
    low, high = op3_bsb.final_com_range(condition.step_length)
    assert low - SOLVER_TOL <= plane.to_paper(data.com[0])[0] <= high + SOLVER_TOL  # eq. 15
    assert np.max(np.abs(plane.to_paper(data.vcom[0]))) < SOLVER_TOL
    assert np.max(np.abs(plane.to_paper(data.acom[0]))) < SOLVER_TOL


def test_inequalities_hold_at_the_samples_to_solver_tolerance(solved):
    condition, result = solved
    slacks = inequality_slacks(condition, op3_bsb.resample(result))
    assert max(slacks.values()) < SOLVER_TOL, slacks


def test_inequalities_bulge_little_between_samples(solved):
    condition, result = solved
    slacks = inequality_slacks(condition, op3_bsb.resample(result, FINE))
    assert max(slacks.values()) < BETWEEN_SAMPLES, slacks


def test_the_results_recheck_is_the_fine_grid_excess(solved):
    """`result["recheck"]` (what `solve op3 --json` prints) is the worst excess on a grid ten times finer
    than the samples, the same as this file's own reading of the trajectory there."""
    condition, result = solved
    check = result["recheck"]
    assert check["grid_points"] == 10 * (len(op3_bsb.problem(condition.step_length).times) - 1) + 1
    mine = inequality_slacks(condition, op3_bsb.resample(result, check["grid_points"]))
    for key in ("torque", "speed", "hexagon"):
        assert check[key] == pytest.approx(mine[key], abs=1e-9)
    assert check["cop"] == pytest.approx(max(v for k, v in mine.items() if k.endswith(" cop")), abs=1e-9)
    assert max(v for k, v in check.items() if k != "grid_points") < BETWEEN_SAMPLES, check


def test_other_body_points_stay_above_ground(solved):
    condition, result = solved
    model = op3.build_model(condition.description)
    data = model.createData()
    for q in op3_bsb.resample(result, 191)["q"]:
        pin.framesForwardKinematics(model, data, np.array(q))
        for name in op3.CLEARANCE_FRAMES:
            assert data.oMf[model.getFrameId(name)].translation[2] > -BETWEEN_SAMPLES * 0.01


def test_coal_finds_no_penetration_on_the_exported_urdf(solved):
    """Independent of the NLP's planar clearances: Pinocchio's collision module on the URDF that
    `bsb-explorer model urdf op3` prints, at every time of the fine grid."""
    from test_op3_collision import penetrations

    condition, result = solved
    urdf = op3.planar_urdf(condition.description, condition.limits)
    worst, ground = penetrations(urdf, op3_bsb.resample(result, FINE))
    assert worst > -PENETRATION_TOL and ground > -PENETRATION_TOL


def test_object_mass_changes_the_boundary():
    """At hip height 0.19 m the paper finds BSB(0.6 kg) larger than BSB(0 kg) (its Fig. 9)."""
    light = op3_bsb.solve_op3(Op3Condition(mass=0.0, hip_height=0.19))
    heavy = op3_bsb.solve_op3(Op3Condition(mass=0.6, hip_height=0.19), warm=light)
    assert light["success"] and heavy["success"]
    assert heavy["velocity"] > light["velocity"] > 0.3


def test_a_cold_start_does_not_stop_short_of_its_neighbours():
    """Cold starts along hip height give a smooth boundary: the middle one (the shipped database's one
    outlier before the objective-change test) lies within 2e-3 m/s of its neighbours' mean."""
    solved = [op3_bsb.solve_op3(Op3Condition(mass=0.0, hip_height=h, step_length=0.0)) for h in (0.17, 0.1725, 0.175)]
    assert all(r["success"] for r in solved), [r["status"] for r in solved]
    low, mid, high = (r["velocity"] for r in solved)
    assert mid == pytest.approx((low + high) / 2, abs=2e-3)


def test_infeasible_pose_is_reported_not_raised():
    result = op3_bsb.solve_op3(Op3Condition(mass=0.0, hip_height=0.19, com_x=0.2))
    assert result["success"] is False and result["status"] == "Initial_Pose_Infeasible"
