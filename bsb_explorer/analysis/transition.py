"""Closed-form limits of the reduced-order mechanism (paper eq. 9-10 and Sec. 7.1)."""

from __future__ import annotations

from ..models.reduced import GRAVITY, ReducedMechanism


def analytic_transition_mass(mech: ReducedMechanism, torque_ub: float, bos: float) -> float | None:
    """Eq. 10: the object mass at which the CoP bound and the torque limit coincide at t = 0.

    0.5 BoS (m1 + m2 + m) g = tau_UB. Returns 0 where the torque limit governs from m = 0
    (tau_UB below the CoP-activation torque), and None where eq. 10's validity bound fails
    (joint 2 could not even hold the start pose at that mass).
    """
    m_trans = 2.0 * torque_ub / (bos * GRAVITY) - mech.m1 - mech.m2
    if m_trans <= 0.0:
        return 0.0
    return m_trans if m_trans <= static_holding_mass(mech, torque_ub) else None


def static_holding_mass(mech: ReducedMechanism, torque_ub: float) -> float:
    """Eq. 10's bound: the largest object mass joint 2 can hold statically with link 2 horizontal."""
    return torque_ub / (mech.l2 * GRAVITY) - mech.m2


def cop_activation_torque(mech: ReducedMechanism, bos: float) -> float:
    """The least torque limit for which the CoP bound can be active at m = 0: 0.5 BoS (m1 + m2) g."""
    return 0.5 * bos * (mech.m1 + mech.m2) * GRAVITY
