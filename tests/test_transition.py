"""Analytic limits (eq. 9-10) against the solver's behaviour."""

import pytest

from bsb_explorer.analysis.transition import analytic_transition_mass, cop_activation_torque, static_holding_mass
from bsb_explorer.models.reduced import ReducedMechanism
from bsb_explorer.sweeps import sweep_reduced

MECH = ReducedMechanism()


def test_cop_activation_torque_is_the_papers_0_344_tau_ref():
    assert cop_activation_torque(MECH, MECH.bos_ref) == pytest.approx(1.2267, abs=1e-4)
    assert cop_activation_torque(MECH, MECH.bos_ref) / MECH.tau_ref == pytest.approx(0.344, abs=1e-3)


def test_eq10_validity_bound():
    # (1, 1): eq. 10 gives 3.75 kg, beyond what joint 2 can hold (2.56 kg): not valid
    assert analytic_transition_mass(MECH, MECH.tau_ref, MECH.bos_ref) is None
    assert static_holding_mass(MECH, MECH.tau_ref) == pytest.approx(2.5626, abs=1e-3)
    # torque below the CoP-activation torque: the torque limit governs from m = 0
    assert analytic_transition_mass(MECH, 0.2 * MECH.tau_ref, MECH.bos_ref) == 0.0


@pytest.mark.parametrize("torque_scale,bos_scale", [(0.5, 1.0), (1.0, 2.0), (2.0, 2.0), (0.2, 1.0)])
def test_numerical_transition_mass_matches_eq10_where_valid(torque_scale, bos_scale):
    analytic = analytic_transition_mass(MECH, torque_scale * MECH.tau_ref, bos_scale * MECH.bos_ref)
    assert analytic is not None
    summary = sweep_reduced(torque_scale, bos_scale, mass_step=0.1)["summary"]
    assert summary["transition_mass"] == pytest.approx(analytic, abs=0.1)
