"""The CasADi dynamics of the reduced-order mechanism equal Pinocchio's on the same point-mass chain."""

import numpy as np
import pinocchio as pin
import pytest

from bsb_explorer.dynamics.reduced import centre_of_mass, symbolic_functions
from bsb_explorer.models.reduced import GRAVITY, ReducedMechanism, pinocchio_model

MECH = ReducedMechanism()
FNS = symbolic_functions(MECH)


@pytest.mark.parametrize("m_object", [0.0, 0.6, 2.3])
def test_inverse_dynamics_match_pinocchio_rnea(m_object):
    model = pinocchio_model(MECH, m_object)
    data = model.createData()
    rng = np.random.default_rng(7)
    for _ in range(50):
        q, qd, qdd = rng.uniform(-3, 3, 2), rng.uniform(-5, 5, 2), rng.uniform(-50, 50, 2)
        ours = np.asarray(FNS["tau"](q, qd, qdd, m_object)).ravel()
        np.testing.assert_allclose(ours, pin.rnea(model, data, q, qd, qdd), atol=1e-9, rtol=0)


def test_centre_of_mass_and_contact_force_match_pinocchio():
    m_object = 1.1
    model = pinocchio_model(MECH, m_object)
    data = model.createData()
    rng = np.random.default_rng(3)
    total = MECH.total_mass(m_object)
    for _ in range(50):
        q, qd, qdd = rng.uniform(-3, 3, 2), rng.uniform(-5, 5, 2), rng.uniform(-50, 50, 2)
        com, vel, acc = (np.asarray(a).ravel() for a in FNS["com"](q, qd, qdd, m_object))
        pin.centerOfMass(model, data, q, qd, qdd)
        np.testing.assert_allclose(com, data.com[0][:2], atol=1e-12)
        np.testing.assert_allclose(vel, data.vcom[0][:2], atol=1e-9)
        np.testing.assert_allclose(acc, data.acom[0][:2], atol=1e-9)
        force, hdot = (np.asarray(a).ravel() for a in FNS["contact"](q, qd, qdd, m_object))
        np.testing.assert_allclose(force, total * (data.acom[0][:2] + [0.0, GRAVITY]), atol=1e-9)
        # Hdot about the CoM from Pinocchio's centroidal momentum derivative
        pin.computeCentroidalMomentumTimeVariation(model, data, q, qd, qdd)
        np.testing.assert_allclose(hdot[0], data.dhg.angular[2], atol=1e-9)
        assert np.allclose(centre_of_mass(MECH, q, m_object), com)
