"""The linearised balanced state basin (paper eq. 24-25): fitting, inner approximation, membership."""

import numpy as np
import pytest

from bsb_explorer.analysis.basin import HalfPlanes, fit_line, linear_basin

X = np.linspace(-0.05, 0.05, 7)
FORWARD = 0.35 - 4.0 * X + 0.01 * np.sin(60 * X)  # a nearly linear boundary, as the OP3's
BACKWARD = -0.6 - 5.0 * X - 0.01 * np.cos(50 * X)


def test_fit_line_recovers_a_line_and_inner_moves_it_past_every_point():
    assert fit_line(X, 2.0 * X + 1.0) == pytest.approx((2.0, 1.0))
    slope, below = fit_line(X, FORWARD, inner=+1)
    assert np.all(slope * X + below <= FORWARD + 1e-12)
    assert slope == pytest.approx(fit_line(X, FORWARD)[0])
    slope, above = fit_line(X, BACKWARD, inner=-1)
    assert np.all(slope * X + above >= BACKWARD - 1e-12)
    with pytest.raises(ValueError):
        fit_line([0.0], [1.0])


def test_inner_basin_lies_inside_every_sampled_velocity_interval():
    basin = linear_basin(X, FORWARD, BACKWARD)
    for x, hi, lo in zip(X, FORWARD, BACKWARD):
        v_lo, v_hi = basin.velocity_bounds(x)
        assert lo - 1e-12 <= v_lo < v_hi <= hi + 1e-12
        assert basin.contains([x, 0.5 * (v_lo + v_hi)])
        assert not basin.contains([x, hi + 0.05]) and not basin.contains([x, lo - 0.05])


def test_plain_fit_is_wider_than_the_inner_one_and_the_sampled_range_bounds_it():
    inner, plain = linear_basin(X, FORWARD, BACKWARD), linear_basin(X, FORWARD, BACKWARD, inner=False)
    (ilo, ihi), (plo, phi) = inner.velocity_bounds(0.0), plain.velocity_bounds(0.0)
    assert plo <= ilo and ihi <= phi
    assert inner.velocity_bounds(X.max() + 0.01) is None
    assert not inner.contains([X.min() - 0.01, 0.0])


def test_failed_points_are_left_out_and_too_few_give_no_basin():
    fwd = FORWARD.copy()
    fwd[[0, -1]] = np.nan  # the ends infeasible: the range shrinks to the points known both ways
    basin = linear_basin(X, fwd, BACKWARD)
    assert basin.velocity_bounds(X[0]) is None and basin.velocity_bounds(X[1]) is not None
    assert linear_basin(X[:2], [0.3, np.nan], [-0.5, -0.6]) is None


def test_half_planes_round_trip_and_slack_sign():
    basin = linear_basin(X, FORWARD, BACKWARD)
    again = HalfPlanes.from_dict(basin.to_dict())
    state = [0.01, 0.1]
    assert np.allclose(again.slack(state), basin.slack(state))
    assert np.all(basin.slack(state) > 0) == basin.contains(state, tol=0.0)
