"""The BSB start pose of the reduced-order mechanism (paper Sec. 4.2)."""

import pytest

from bsb_explorer.dynamics.reduced import centre_of_mass, point_positions
from bsb_explorer.models.reduced import ReducedMechanism, initial_pose

MECH = ReducedMechanism()


@pytest.mark.parametrize("m_object", [0.0, 0.5, 1.0, 2.15, 5.0])
def test_start_pose_has_com_over_support_centre_and_link2_horizontal_forward(m_object):
    q = initial_pose(MECH, m_object)
    x, _ = centre_of_mass(MECH, q, m_object)
    assert abs(float(x)) < 1e-12
    (x1, y1), (x2, y2) = point_positions(MECH, q)
    assert abs(float(y2 - y1)) < 1e-12
    assert float(x2 - x1) == pytest.approx(MECH.l2)
