"""Points a sweep refines between its grid masses are optima, not the worse local optima SQP can stop at.

Near the peak, SQP warm-started from a neighbour can converge to a worse KKT point (at 0.4 tau_ref,
2 BoS_ref backward: 0.496 m/s at 0.038 kg between grid values of 0.505 and 0.512). Such a point lies
below the chord of the grid, and the sweep asks IPOPT for a second opinion there.
"""

import numpy as np
import pytest

from bsb_explorer.sweeps import sweep_reduced

BELOW_CHORD = 5e-3  # relative; the worse optima this guards against lie 2-3 % below it


@pytest.mark.parametrize("torque_scale, bos_scale", [(0.4, 2.0), (0.5, 1.5)])
def test_refined_points_do_not_dip_below_the_grid(torque_scale, bos_scale):
    sweep = sweep_reduced(torque_scale, bos_scale, "backward")
    points = [p for p in sweep["points"] if p["success"]]
    grid = [p for p in points if abs(p["mass"] / 0.05 - round(p["mass"] / 0.05)) < 1e-9]
    masses, speeds = [p["mass"] for p in grid], [abs(p["velocity"]) for p in grid]
    for p in points:
        if p["mass"] <= masses[-1]:
            chord = np.interp(p["mass"], masses, speeds)
            assert abs(p["velocity"]) >= chord * (1 - BELOW_CHORD), (p["mass"], p["velocity"], chord)
    assert abs(sweep["summary"]["peak_velocity"]) >= max(speeds)
