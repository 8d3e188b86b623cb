"""Outcome classification and torque limits: pure functions on arrays."""

import numpy as np
import pytest

from bsb_explorer.simulation import controller, outcome


def _record(n=500, **over):
    t = np.arange(n) * 0.002
    base = dict(t=t, q=np.zeros((n, 3)), com=np.tile([0.0, 0.25], (n, 1)), com_vel=np.zeros((n, 2)),
                edges=np.zeros((n, 2)), sole_x=np.zeros((n, 1)), tilt=np.zeros((n, 1)),
                other_contact=np.zeros(n, bool), joint_speed=np.zeros(n))
    return outcome.Record(**(base | over))


def test_still_and_flat_is_balanced():
    result = outcome.classify(_record())
    assert result["outcome"] == "balanced" and result["contact_changes"] == 0 and result["settle_time"] == 0.0


def test_an_edge_lift_beyond_the_threshold_tips_and_counts_two_changes():
    edges = np.zeros((500, 2))
    edges[100:150, 1] = outcome.TIP_HEIGHT * 1.5  # the toe rises and comes back down
    result = outcome.classify(_record(edges=edges))
    assert result["outcome"] == "tipped" and result["recovered"]
    assert result["events"]["tipped"] == pytest.approx(0.2) and result["contact_changes"] == 2


def test_a_small_lift_and_creep_is_still_balanced():
    edges = np.full((500, 2), 0.5 * outcome.TIP_HEIGHT)
    slide = np.full((500, 1), 0.5 * outcome.SLIP_DISTANCE)
    assert outcome.classify(_record(edges=edges, sole_x=slide))["outcome"] == "balanced"


def test_the_first_event_names_it_and_a_fall_outranks_it():
    slide = np.zeros((500, 1))
    slide[50:] = 2 * outcome.SLIP_DISTANCE
    edges = np.zeros((500, 2))
    edges[80:] = 2 * outcome.TIP_HEIGHT
    assert outcome.classify(_record(sole_x=slide, edges=edges))["outcome"] == "slipped"
    touch = np.zeros(500, bool)
    touch[300:] = True
    assert outcome.classify(_record(sole_x=slide, edges=edges, other_contact=touch))["outcome"] == "fell"
    sink = np.tile([0.0, 0.25], (500, 1))
    sink[400:, 1] = 0.5 * outcome.FALL_HEIGHT * 0.25
    assert outcome.classify(_record(com=sink))["outcome"] == "fell"


def test_still_moving_at_the_end_is_not_balanced():
    speed = np.zeros(500)
    speed[-10:] = 2 * outcome.REST_JOINT_SPEED
    result = outcome.classify(_record(joint_speed=speed))
    assert result["outcome"] == "unsettled" and not result["balanced"] and result["settle_time"] is None


def test_hexagon_cuts_the_motoring_quadrants():
    limits = controller.TorqueLimits(3.56, 4.82, hexagon=True)
    lo, hi = controller.torque_bounds(np.array([0.0, 2.41, -2.41, 4.82, 6.0]), limits)
    assert np.allclose(hi, [3.56, 1.78, 3.56, 0.0, -3.56 * (6.0 / 4.82 - 1.0)])
    assert np.allclose(lo, [-3.56, -3.56, -1.78, -3.56, -3.56])
    box = controller.TorqueLimits(3.56, 4.82, hexagon=False)
    assert np.allclose(controller.torque_bounds(np.array([4.0]), box)[1], [3.56])


def test_command_is_feed_forward_plus_pd_clipped():
    limits = controller.TorqueLimits(1.0)
    kp, kd = np.array([10.0, 10.0]), np.array([1.0, 1.0])
    zero = np.zeros(2)
    tau = controller.command(np.array([0.2, 0.5]), np.array([0.01, 0.1]), zero, zero, zero, limits, kp, kd)
    assert np.allclose(tau, [0.3, 1.0])


def test_a_fall_is_measured_against_the_plans_height():
    low = np.tile([0.0, 0.25], (500, 1))
    low[200:, 1] = 0.1  # the CoM sinks to 40 % of its start...
    planned = np.full(500, 0.25)
    assert outcome.classify(_record(com=low, com_planned=planned))["outcome"] == "fell"
    planned[200:] = 0.1  # ...as the plan lowers it (a heavy object hung down): no fall
    assert outcome.classify(_record(com=low, com_planned=planned))["outcome"] == "balanced"
