"""Lifting trajectories (paper Sec. 6, 8), re-checked outside the NLP with Pinocchio.

The returned trajectory has twice the NLP's constraint samples per knot interval, so every check
below also looks midway between the points where the NLP imposed its path constraints. Pinocchio's
rnea with the solved contact wrenches as external forces must give the solved joint torques and a
zero floating-base wrench (the contacts balance the motion, eq. 1-3); everything else is read from
Pinocchio's kinematics or from the stored wrenches.

The default suite solves the hold from one guess at the fine spacing; `-m slow` adds every guess
and spacing, the CoP-margin baseline and the release.
"""

import numpy as np
import pinocchio as pin
import pytest

from bsb_explorer import paths
from bsb_explorer.conditions import LiftingCondition
from bsb_explorer.dynamics import plane
from bsb_explorer.models import op3, op3_pose
from bsb_explorer.problems import lifting
from bsb_explorer.problems.lifting_settings import FEASIBLE_TOL, FINAL_COM_Y_MIN, GUESSES, KNOT_SPACING, KNOT_SPACINGS
from bsb_explorer.store import Store

MASS = 0.6
BETWEEN_SAMPLES = 1e-2
"""Allowed overshoot of a path constraint between the NLP's samples, as a fraction of its bound: 1 %,
the bound issue 13 sets (with the collision rows and the ROBOTIS ranges the hold's hexagon bulges 0.58 %)."""
SOLVER_TOL = 1e-6
"""Allowed violation of a bound that binds (friction in the release, the arm orientation): IPOPT
meets constraints to 1e-7 in their scaled units, not exactly."""


@pytest.fixture(scope="module")
def hold():
    return lifting.solve_task("hold", MASS, "bsb", guesses=("blend",), spacings=(KNOT_SPACING,))


def with_object(model: pin.Model, mass: float) -> pin.Model:
    """A copy of `model` with `mass` split as point masses at the hands (paper Sec. 4.1)."""
    model = model.copy()
    for name in op3.HAND_FRAMES:
        frame = model.frames[model.getFrameId(name)]
        model.inertias[frame.parentJoint] += pin.Inertia(mass / 2, frame.placement.translation, np.zeros((3, 3)))
    return model


def recheck(result: dict) -> dict[str, float]:
    """Worst violation of every condition along the returned trajectory (<= 0 or ~0 when met).

    Bounds are normalised: torque and speed by their limits, CoP by the half sole, friction and
    normal force by the weight; positions in m, rates in rad/s, residuals in N and N m.
    """
    tr = result["trajectory"]
    base = op3.build_model("paper")
    names = list(base.names[1:])
    act = [names.index(n) for n in op3.ACTUATED_JOINTS]
    q, v, a, tau = (np.array(tr[k]) for k in ("q", "qdot", "qddot", "tau"))
    worst: dict[str, float] = {}
    models = {}

    def note(key, value):
        worst[key] = max(worst.get(key, -np.inf), float(value))

    for k in range(len(tr["t"])):
        m = tr["object_mass"][k]
        if m not in models:
            models[m] = (model := with_object(base, m), model.createData())
        model, data = models[m]
        weight = (op3_pose.stance_model("paper")[0].mass + m) * op3.GRAVITY
        pin.framesForwardKinematics(model, data, q[k])
        fext = [pin.Force.Zero() for _ in range(model.njoints)]
        for contact, side in zip(tr["contacts"], op3_pose.STANCE_ORDER):
            fid = model.getFrameId(op3.SOLE_FRAMES[side])
            joint = model.frames[fid].parentJoint
            sole = data.oMf[fid]
            note("sole_moved", max(np.abs(plane.to_paper(sole.translation)).max(), abs(plane.angle_of(sole.rotation))))
            f3, m3 = plane.force_to_urdf(contact["force"][k], contact["moment"][k])
            fext[joint] += data.oMi[joint].actInv(pin.Force(f3, m3 + np.cross(sole.translation, f3)))
            ft, fn = contact["force"][k]
            note("normal", -fn / weight)
            note("friction", (abs(ft) - op3.MU * fn) / weight)
            cop = contact["moment"][k] / fn
            note("cop", max(cop - op3.SOLE_TOE, op3.SOLE_HEEL - cop) / op3.SOLE_TOE)
            note("cop_abs", abs(cop))
        for frame in op3.CLEARANCE_FRAMES:
            note("below_ground", -plane.to_paper(data.oMf[model.getFrameId(frame)].translation)[1])
        full = pin.rnea(model, data, q[k], v[k], a[k], fext)
        note("base_residual", np.abs(full[:3]).max())
        note("tau_mismatch", np.abs(full[act] - tau[k]).max())
        tn, vn = full[act] / op3.TORQUE_LIMIT, v[k][act] / op3.SPEED_LIMIT
        note("hexagon", max(np.abs(tn).max(), np.abs(vn).max(), np.abs(tn + vn).max()) - 1.0)
        for name, (lo, hi) in op3.JOINT_LIMITS.items():
            note("joint_range", max(lo - q[k][names.index(name)], q[k][names.index(name)] - hi))
        note("neck", abs(q[k][names.index("head_tilt")]))
        note("arms_differ", abs(q[k][names.index(op3.ARMS[0])] - q[k][names.index(op3.ARMS[1])]))
        arm = q[k][names.index("base_pitch")] + q[k][names.index(op3.ARMS[0])] - np.pi / 2
        note("arm_orientation", max(-np.pi / 4 - arm, arm - np.pi / 2))
    at_t1 = np.flatnonzero(np.isclose(tr["t"], result["T1"]))
    worst["continuity_q"] = float(np.abs(np.diff(q[at_t1], axis=0)).max())
    worst["continuity_qdot"] = float(np.abs(np.diff(v[at_t1], axis=0)).max())
    worst["initial_rest"] = float(max(np.abs(v[0]).max(), np.abs(a[0]).max()))
    worst["final_rest"] = float(max(np.abs(v[-1]).max(), np.abs(a[-1]).max()))
    return worst


def assert_physical(result: dict) -> dict[str, float]:
    w = recheck(result)
    assert w["sole_moved"] < 1e-12  # eq. 13
    assert w["base_residual"] < 1e-9 and w["tau_mismatch"] < 1e-9  # eq. 1-3
    assert w["hexagon"] < BETWEEN_SAMPLES  # eq. 6
    assert w["normal"] < SOLVER_TOL and w["friction"] < SOLVER_TOL and w["cop"] < BETWEEN_SAMPLES  # eq. 7-8
    assert w["below_ground"] < SOLVER_TOL and w["joint_range"] < SOLVER_TOL  # eq. 14, 6
    assert w["neck"] == 0.0 and w["arms_differ"] == 0.0 and w["arm_orientation"] < SOLVER_TOL  # Sec. 6.2, eq. 16
    assert w["continuity_q"] < 1e-12 and w["continuity_qdot"] < 1e-9
    assert w["initial_rest"] < 1e-9 and w["final_rest"] < 1e-9  # eq. 18, 21
    return w


def test_hold_with_the_bsb_threshold_is_feasible_and_stands_inside_the_basin(hold):
    assert hold["feasible"] and [p["status"] for p in hold["phases"]] == ["Solve_Succeeded"] * 2
    standing = hold["standing_state"]
    assert standing["com"] == "total" and standing["inside_bsb"] and standing["in_hull"]
    assert standing["com_x"] == pytest.approx(lifting.TASKS["hold"].stand_com_x, abs=1e-9)  # eq. 19
    assert hold["cost"] > 0 and hold["cost"] == hold["phases"][0]["cost"]
    assert hold["phases"][1]["start_gap"] <= FEASIBLE_TOL  # the stabilisation starts where the lift ends
    (row,) = hold["optima"]
    assert row["chosen"] and row["cost"] == hold["cost"] and row["stabilisation_feasible"]
    assert row["trajectory"]["t"] == hold["trajectory"]["t"]


def test_hold_trajectory_passes_the_pinocchio_recheck(hold):
    assert_physical(hold)


def test_hold_starts_in_the_squat_and_ends_at_rest_over_the_feet(hold):
    tr = hold["trajectory"]
    squat = op3_pose.initial_pose(lifting.SQUAT_HIP_HEIGHT, 0.0, MASS, lifting.TASKS["hold"].squat_com_x)
    assert tr["q"][0] == pytest.approx(squat["q"], abs=1e-9)  # eq. 18
    stand = op3_pose.initial_pose(lifting.STAND_HIP_HEIGHT, 0.0, MASS, lifting.TASKS["hold"].stand_com_x)
    t1 = tr["t"].index(hold["T1"])
    assert tr["q"][t1] == pytest.approx(stand["q"], abs=1e-9)  # eq. 19-20: CoM, arms forward, level
    assert tr["com_vel"][t1][1] == pytest.approx(0.0, abs=1e-9)
    com_x, com_y = tr["com"][-1]
    assert abs(com_x) <= op3.FOOT_LENGTH / 2 + 1e-9 and com_y >= FINAL_COM_Y_MIN - 1e-9  # eq. 22
    assert tr["com_vel"][-1] == pytest.approx([0.0, 0.0], abs=1e-9)  # eq. 21
    assert tr["t"][-1] == pytest.approx(lifting.TASKS["hold"].t2)


def test_result_carries_the_issue_keys_and_the_op3_trajectory_keys(hold):
    for phase in hold["phases"]:
        assert {"name", "status", "iterations", "solve_time_s"} <= phase.keys()
    assert {"com_x", "com_xdot", "inside_bsb"} <= hold["standing_state"].keys()
    lo, hi = hold["cop_range"]
    assert op3.SOLE_HEEL - 1e-6 <= lo <= hi <= op3.SOLE_TOE + 1e-6
    tr = hold["trajectory"]
    assert tr["joint_names"] == list(op3.build_model("paper").names[1:])
    op3_keys = {"joint_names", "t", "q", "qdot", "qddot", "tau", "tau_names", "com", "com_vel", "contacts"}
    assert op3_keys <= tr.keys() and len(tr["object_mass"]) == len(tr["t"])
    assert [c["frame"] for c in tr["contacts"]] == [op3.FOOT_LINKS[s] for s in op3_pose.STANCE_ORDER]
    assert len(hold["basin"]["half_planes"]["offsets"]) == lifting.phases.N_HALF_PLANES
    assert hold["basin"]["com"] == "total" and len(hold["basin"]["rays"]) == 2


@pytest.fixture(scope="module")
def optima():
    """Every guess at both spacings, for the hold with the threshold and with the CoP margin."""
    return {c: lifting.solve_task("hold", MASS, c) for c in ("bsb", "cop-margin")}


@pytest.mark.slow
def test_every_optimum_is_reported_and_the_chosen_one_is_the_cheapest_feasible(optima):
    for result in optima.values():
        rows = result["optima"]
        assert [(r["guess"], r["knot_spacing"]) for r in rows] == [(g, s) for s in KNOT_SPACINGS for g in GUESSES]
        fine = [r for r in rows if r["knot_spacing"] == KNOT_SPACING and r["feasible"]]
        (chosen,) = [r for r in rows if r["chosen"]]
        assert chosen["cost"] == min(r["cost"] for r in fine) == result["cost"]
        for r in rows:  # a stabilisation is feasible exactly when it starts where its lift ended
            assert r["stabilisation_feasible"] == (r["start_gap"] <= 1e-4)
    for r in optima["bsb"]["optima"]:
        assert not r["lift_success"] or (r["inside_basin"] and r["in_hull"] and r["stabilisation_feasible"])


@pytest.mark.slow
def test_cop_margin_baseline_holds_its_margin_and_passes_the_recheck(optima):
    base = optima["cop-margin"]
    assert base["phases"][0]["success"]
    w = assert_physical(base)
    lo, hi = base["phases"][0]["cop_range"]
    assert -lifting.COP_MARGIN - 1e-6 <= lo and hi <= lifting.COP_MARGIN + 1e-6
    assert w["cop"] < BETWEEN_SAMPLES


@pytest.mark.slow
def test_release_drops_the_object_at_t1_and_returns_to_its_squat():
    rel = lifting.solve_task("release", MASS, "bsb", guesses=("blend",), spacings=(KNOT_SPACING,))
    assert rel["feasible"]
    assert_physical(rel)
    tr = rel["trajectory"]
    t1 = np.flatnonzero(np.isclose(tr["t"], rel["T1"]))
    assert [tr["object_mass"][k] for k in t1] == [MASS, 0.0]
    jump = tr["com"][t1[1]][0] - tr["com"][t1[0]][0]
    assert jump < -0.01  # the total CoM shifts back when the object leaves the hands
    assert tr["com"][t1[1]] == pytest.approx(tr["robot_com"][t1[0]], abs=1e-12)
    standing = rel["standing_state"]
    assert standing["com"] == "robot" and standing["inside_bsb"] and standing["in_hull"]
    assert standing["com_x"] == pytest.approx(tr["robot_com"][t1[0]][0])
    assert tr["q"][-1] == pytest.approx(tr["q"][0], abs=1e-9)  # eq. 23


def test_the_shipped_lifting_results_carry_every_optimum_and_choose_the_cheapest_feasible():
    store = Store(paths.shipped_db(), readonly=True)
    for task, constraint in (("hold", "bsb"), ("hold", "cop-margin"), ("release", "bsb")):
        stored = store.get_result(LiftingCondition(task=task, constraint=constraint))
        rows = stored["optima"]
        assert len(rows) == len(GUESSES) * len(KNOT_SPACINGS) and all(r["trajectory"]["t"] for r in rows)
        fine = [r["cost"] for r in rows if r["knot_spacing"] == KNOT_SPACING and r["feasible"]]
        (chosen,) = [r for r in rows if r["chosen"]]
        assert chosen["cost"] == pytest.approx(min(fine)) and stored["cost"] == pytest.approx(chosen["cost"])
    store.close()
