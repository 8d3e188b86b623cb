"""The paper's published Table I row (tau_ref, BoS_ref) from real solves."""

import pytest

from bsb_explorer.analysis.curve import spurious_dips
from bsb_explorer.sweeps import sweep_reduced


@pytest.fixture(scope="module")
def reference_sweep():
    return sweep_reduced(1.0, 1.0)


def test_published_row(reference_sweep):
    s = reference_sweep["summary"]
    assert s["transition_mass"] == pytest.approx(2.15, abs=0.15)
    assert s["peak_velocity"] == pytest.approx(0.45, rel=0.10)
    assert s["max_feasible_mass"] == pytest.approx(2.8, abs=0.15)
    assert s["critical_mass"] <= s["transition_mass"] + 0.05  # the paper: transition equal or slightly above


def test_curve_rises_to_the_critical_mass_then_falls_without_dips(reference_sweep):
    points = [p for p in reference_sweep["points"] if p["success"]]
    velocities = [p["velocity"] for p in points]
    assert not spurious_dips(velocities)
    crit = reference_sweep["summary"]["critical_mass"]
    below = [p["velocity"] for p in points if p["mass"] < crit - 0.05]
    assert below == sorted(below)  # the object mass helps up to the critical mass


def test_limiting_constraint_switches_from_cop_to_torque(reference_sweep):
    trans = reference_sweep["summary"]["transition_mass"]
    for p in reference_sweep["points"]:
        if not p["success"] or abs(p["mass"] - trans) < 0.02 or p["mass"] < 0.3:
            continue
        if p["mass"] < trans:
            assert p["active"]["cop"] and not p["active"]["torque_t0"], p["mass"]
        else:
            assert p["active"]["torque_t0"], p["mass"]


def test_momentum_rates_at_onset_have_the_papers_signs(reference_sweep):
    p = next(p for p in reference_sweep["points"] if p["mass"] == 1.0)
    assert p["momentum_rates"]["Hdot"] > 0 and p["momentum_rates"]["Ldot_x"] < 0
