"""OP3 sweeps: resumable runs and the post-processing of Fig. 6-7."""

import numpy as np
import pytest

from bsb_explorer import sweeps_op3
from bsb_explorer.analysis import critical


def test_run_skips_every_stored_condition_without_solving():
    chains = sweeps_op3.height_chains(0.0, mass_grid=(0.0, 0.3), hip_heights=(0.19, 0.12))
    skip = {sweeps_op3.condition_key(c) for chain in chains for c in chain}
    assert sweeps_op3.run(chains, skip=skip, workers=1, progress=False) == []


def test_each_basin_chain_starts_where_its_push_has_room():
    forward, backward = sweeps_op3.basin_chains(0.0, com_xs=(0.02, -0.05, 0.05))
    assert {c.direction for c in forward} == {"forward"} and {c.direction for c in backward} == {"backward"}
    assert [c.com_x for c in forward] == [-0.05, 0.02, 0.05]  # from the heel towards the toe edge
    assert [c.com_x for c in backward] == [0.05, 0.02, -0.05]  # from the toe towards the heel edge


@pytest.mark.slow
def test_run_resumes_and_reports_every_point():
    chains = sweeps_op3.height_chains(0.0, mass_grid=(0.0, 0.3), hip_heights=(0.19,))
    seen = []
    first = sweeps_op3.run(chains, on_result=seen.append, workers=1, progress=False)
    assert [r["condition"]["mass"] for r in first] == [0.0, 0.3] and seen == first
    assert all(r["success"] for r in first)
    again = sweeps_op3.run(chains, skip={sweeps_op3.condition_key(c) for c in chains[0]}, workers=1, progress=False)
    assert again == []


def test_polynomial_fit_picks_a_degree_between_three_and_five():
    x = np.linspace(0.19, 0.26, 21)
    fit = critical.polynomial_fit(x, 1 - 3 * (x - 0.2) ** 3)
    assert fit.degree() in (3, 4, 5)
    assert fit(0.22) == pytest.approx(1 - 3 * 0.02**3, abs=1e-9)


def test_mass_curve_reads_each_mass_fit_at_the_sample_height():
    points = [{"condition": {"mass": m}, "success": True, "com_y": y, "velocity": m + y}
              for m in (0.0, 0.5) for y in np.linspace(0.19, 0.25, 8)]
    curve = critical.mass_curve(points, com_y=0.22)
    assert [c["mass"] for c in curve] == [0.0, 0.5]
    assert [c["velocity"] for c in curve] == pytest.approx([0.22, 0.72], abs=1e-9)
    # a height it cannot reach without extrapolating leaves the mass on the curve, unsolved
    assert [c["velocity"] for c in critical.mass_curve(points, com_y=0.3)] == [None, None]


def test_chain_summary_reads_critical_transition_and_largest_feasible_mass():
    def point(m, v, saturated, ok=True):
        return {"condition": {"mass": m}, "success": ok, "velocity": v if ok else None, "com_y": 0.25,
                "active": {"torque_t0": saturated}}

    points = [point(m, 0.5 - (m - 0.62) ** 2, m >= 0.9) for m in np.round(np.arange(0, 1.21, 0.1), 1)]
    points.append(point(1.3, None, True, ok=False))
    summary = sweeps_op3.chain_summary(points)
    assert summary["critical_mass"] == pytest.approx(0.62, abs=1e-9)
    assert summary["transition_mass"] == 0.9
    assert summary["max_feasible_mass"] == 1.2
    assert summary["peak_velocity"] == pytest.approx(0.5)  # the parabola's top, at the critical mass
    # the band 0.5 - (m - 0.62)^2 >= 0.995 x 0.5 is [0.57, 0.67]; the chords between the 0.1 kg
    # samples lie below the parabola, so they cross the level inside it: an inner bound
    assert summary["critical_mass_interval"] == pytest.approx([0.585, 0.635])
