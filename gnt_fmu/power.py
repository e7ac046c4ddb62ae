"""Instantaneous power accounting (chapter 5).

Signs: ``P_r0 = tau_r0 omega_r0`` and ``P_l0`` (eq. 5.3) are the drive powers
into the wheels, negative when a wheel is braked by its motor (regeneration,
eq. 5.7); ``P_mech = P_r0 + P_l0`` (eq. 5.5). The losses ``P_drag``, ``P_roll``
and ``P_brake`` are dissipated powers (>= 0); ``P_grav`` is the power spent
against gravity, ``dPE/dt`` (negative downhill). ``P_regen`` is the rate of
eq. 5.8, ``-sum min(P_i, 0)`` (>= 0).

``P_useful`` follows eq. 5.9 and also subtracts the friction-brake loss, which
eq. 5.9 does not have: it is then exactly ``dKE/dt``, the power left for
accelerating the vehicle. The efficiency eq. 5.10 uses ``P_input``, the power
the actuators deliver (``sum max(P_i, 0)``), and is defined as 0 while
``P_input`` is below :data:`EFFICIENCY_MIN_INPUT_POWER` (standstill, coasting,
pure regeneration), where the ratio has no meaning.
"""
from __future__ import annotations

POWER_NAMES = ("P_r0", "P_l0", "P_mech", "P_input", "P_regen", "P_drag", "P_roll", "P_grav",
               "P_brake", "P_useful")
EFFICIENCY_MIN_INPUT_POWER = 1e-6   # W


def instantaneous_powers(tau_r0, tau_l0, omega_r0, omega_l0, p_drag: float, p_roll: float,
                         p_brake: float, p_grav: float) -> dict[str, float]:
    """All powers of chapter 5 [W] from drive torques, wheel speeds and the losses."""
    p_r0, p_l0 = float(tau_r0 * omega_r0), float(tau_l0 * omega_l0)     # eq. 5.3
    p_mech = p_r0 + p_l0                                                # eq. 5.5
    return {
        "P_r0": p_r0,
        "P_l0": p_l0,
        "P_mech": p_mech,
        "P_input": max(p_r0, 0.0) + max(p_l0, 0.0),
        "P_regen": -(min(p_r0, 0.0) + min(p_l0, 0.0)),                  # integrand of eq. 5.8
        "P_drag": p_drag,
        "P_roll": p_roll,
        "P_grav": p_grav,
        "P_brake": p_brake,
        "P_useful": p_mech - p_drag - p_roll - p_grav - p_brake,  # eq. 5.9 (+ brake)
    }


def instantaneous_efficiency(powers: dict[str, float]) -> float:
    """eta = P_useful / P_input (eq. 5.10); 0 when P_input < EFFICIENCY_MIN_INPUT_POWER."""
    p_in = powers["P_input"]
    return powers["P_useful"] / p_in if p_in >= EFFICIENCY_MIN_INPUT_POWER else 0.0
