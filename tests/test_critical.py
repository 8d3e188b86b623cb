"""The critical mass and the interval within 0.5 % of the peak BSB (issue 13, item 4): the reading on
known curves, on the shipped OP3 results, and the interval's ends checked by fresh solves."""

import numpy as np
import pytest

from bsb_explorer import paths
from bsb_explorer.analysis import critical
from bsb_explorer.conditions import Op3Condition
from bsb_explorer.readings import curve_reading
from bsb_explorer.store import Store

GRID = np.round(np.arange(0, 1.51, 0.1), 1)


def curve(f, masses=GRID, failed=()):
    return [{"mass": m, "velocity": None if m in failed else f(m)} for m in masses]


def test_critical_mass_is_refined_below_the_grid():
    assert critical.reading(curve(lambda m: 0.5 - (m - 0.73) ** 2))["critical_mass"] == pytest.approx(0.73, abs=1e-9)


def test_interval_ends_where_the_chord_crosses_the_band():
    # a tent peaking at 0.7 kg: linear on each side, so the chord is the curve and the ends are exact
    found = critical.reading(curve(lambda m: 1.0 - 0.02 * abs(m - 0.7) / 0.1))
    assert found["critical_mass"] == pytest.approx(0.7)
    assert found["critical_mass_interval"] == pytest.approx([0.675, 0.725])
    assert found["critical_mass_interval_open"] == [False, False]


def test_interval_is_open_where_the_band_reaches_the_last_solved_mass():
    flat = critical.reading(curve(lambda m: 1.0 + 0.01 * m, failed=(1.5,)))  # rising up to a failure
    assert flat["critical_mass"] == pytest.approx(1.4)
    assert flat["critical_mass_interval"] == pytest.approx([1.4 - 0.005 * 1.014 / 0.01, 1.4])
    assert flat["critical_mass_interval_open"] == [False, True]
    # a failed solve inside the band stops the interval there too
    holed = critical.reading(curve(lambda m: 1.0 - 0.001 * abs(m - 0.7), failed=(0.5,)))
    assert holed["critical_mass_interval"][0] == pytest.approx(0.6)
    assert holed["critical_mass_interval_open"][0]


def test_reading_keeps_the_sign_of_a_backward_curve():
    found = critical.reading(curve(lambda m: -(0.5 - 0.2 * (m - 0.4) ** 2)))
    assert found["peak_velocity"] == pytest.approx(-0.5)
    low, high = found["critical_mass_interval"]
    assert low < 0.4 < high


@pytest.fixture(scope="module")
def shipped():
    return Store(paths.shipped_db(), readonly=True)


def test_the_summary_carries_both_readings_of_the_shipped_op3_results(shipped):
    rows = [r for r in shipped.summary() if r["model"] == "op3"]
    per_height = [r for r in rows if "hip_height" in r]
    at_com_y = [r for r in rows if r.get("reading") == "com_y"]
    assert per_height and {r["step_length"] for r in at_com_y} == {r["step_length"] for r in per_height}
    for r in rows:
        low, high = r["critical_mass_interval"]
        assert low <= r["critical_mass"] <= high
    # the per-height rows are read from their own stored points
    r = per_height[0]
    fixed = {k: r[k] for k in ("hip_height", "step_length", "direction", "description")}
    points = shipped.curve("op3", fixed)["points"]
    assert r["critical_mass"] == curve_reading(points)["critical_mass"]
    solved = [abs(p["velocity"]) for p in points if p["success"]]
    assert max(solved) <= abs(r["peak_velocity"]) < max(solved) * (1 + critical.BAND)


def test_fresh_solves_at_the_interval_ends_sit_on_the_band(shipped):
    """Between the stored masses the interval's ends are interpolated; a solve at each end, warm
    started from the nearest stored point, must give (1 - BAND) x the peak to within 0.2 % of it."""
    from bsb_explorer.problems.op3_bsb import solve_op3

    fixed = {"hip_height": 0.155, "step_length": 0.0, "direction": "forward", "description": "paper"}
    points = shipped.curve("op3", fixed)["points"]
    found = curve_reading(points)
    assert found["critical_mass_interval_open"] == [False, False]
    peak = abs(found["peak_velocity"])
    for end in found["critical_mass_interval"]:
        near = min(points, key=lambda p: abs(p["mass"] - end))
        warm = shipped.get_result(Op3Condition(**fixed, mass=near["mass"]))
        fresh = solve_op3(Op3Condition(**fixed, mass=round(end, 4)), warm)
        assert fresh["success"], fresh["status"]
        assert abs(fresh["velocity"]) / peak == pytest.approx(1 - critical.BAND, abs=2e-3)
