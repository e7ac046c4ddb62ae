"""Component laws of the electric drive: DC motor, gearbox, chopper, battery pack.

Sign conventions (SI): motor current ``i`` > 0 and motor torque > 0 drive the
wheel forward; ``I_batt`` > 0 discharges the pack; every ``P_loss_*`` >= 0.
Each function works on one operating point (floats); the model composes them.

Which parts are dynamic and why (the communication step of a co-simulation is
1-50 ms):

* armature current: dynamic. ``La / (Ra + La / tau_current)`` is a few ms, of
  the order of a step, and the energy in ``La`` must close the balance;
* battery RC pairs and SOC: dynamic (seconds to hours);
* gearbox, chopper, brush drop, friction, the torque allocation with its
  limits: quasi-static (no storage, or time constants of microseconds).
"""
from __future__ import annotations

import math

import numpy as np


# ------------------------------------------------------------------- motor
def brush_drop(i: float, motor) -> float:
    """Brush voltage drop [V], smooth through zero current: V_b tanh(i / I_b)."""
    return motor.V_brush_V * math.tanh(i / motor.I_brush_A)


def motor_friction(w_m: float, motor) -> float:
    """Friction torque at the motor shaft [N m]: Coulomb (smooth sign) + viscous."""
    return motor.T_coulomb_Nm * math.tanh(w_m / motor.w_coulomb_rad_s) + motor.b_viscous_Nm_s * w_m


def motor_torque(i: float, w_m: float, motor) -> float:
    """Shaft torque [N m]: kt i - friction(w_m) (ke = kt in SI)."""
    return motor.kt_Nm_per_A * i - motor_friction(w_m, motor)


def motor_loss(i: float, w_m: float, motor) -> float:
    """Copper, brush and friction losses [W] (>= 0)."""
    return motor.Ra_ohm * i * i + brush_drop(i, motor) * i + motor_friction(w_m, motor) * w_m


def steady_voltage(i: float, w_m: float, motor) -> float:
    """Terminal voltage [V] holding current i at speed w_m: Ra i + V_brush(i) + ke w_m."""
    return motor.Ra_ohm * i + brush_drop(i, motor) + motor.kt_Nm_per_A * w_m


def regeneration_floor_current(w_m: float, motor, r_on: float) -> float:
    """Largest generating current |i| [A] that the back-EMF can push through the bridge.

    Regeneration pushes power into the bus only while the back-EMF beats the
    resistive and brush drops: ``(Ra + R_on) |i| + V_b tanh(|i|/I_b) = ke |w_m|``
    (R_on of the chopper's conducting switches is in series). The chopper never
    reverses the voltage to brake (that would draw from the battery), so this is
    the most a braking current can be; at low speed it gives no power to the bus
    (the regeneration floor).
    """
    emf = motor.kt_Nm_per_A * abs(w_m)
    resistance = motor.Ra_ohm + r_on
    lo, hi = 0.0, emf / resistance
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if resistance * mid + motor.V_brush_V * math.tanh(mid / motor.I_brush_A) > emf:
            hi = mid
        else:
            lo = mid
    return lo


def regeneration_floor_speed(motor, gearbox) -> float:
    """Wheel speed [rad/s] below which the motor cannot push power into the bus: V_b / (ke G)."""
    return motor.V_brush_V / (motor.kt_Nm_per_A * gearbox.ratio)


# ----------------------------------------------------------------- gearbox
def wheel_torque(tau_m: float, w_m: float, gearbox) -> float:
    """Wheel torque [N m] from motor torque; the efficiency multiplies the power in its direction."""
    if tau_m * w_m >= 0.0:                        # motor drives the wheel
        return gearbox.ratio * gearbox.eta_forward * tau_m
    return gearbox.ratio * tau_m / gearbox.eta_backward   # wheel drives the motor


def motor_torque_for(tau_w: float, omega_w: float, gearbox) -> float:
    """Motor torque [N m] that gives wheel torque ``tau_w`` at wheel speed ``omega_w`` (inverse)."""
    if tau_w * omega_w >= 0.0:
        return tau_w / (gearbox.ratio * gearbox.eta_forward)
    return tau_w * gearbox.eta_backward / gearbox.ratio


# ----------------------------------------------------------------- chopper
def chopper_losses(i: float, v_bus: float, chopper) -> tuple[float, float]:
    """(conduction, switching) losses [W]: R_on i^2 and V_bus |i| t_sw f_sw."""
    return chopper.R_on_ohm * i * i, v_bus * abs(i) * chopper.t_sw_s * chopper.f_sw_Hz


def voltage_window(braking: bool, omega_w: float, v_bus: float, chopper) -> tuple[float, float]:
    """Motor voltage range [V] the H-bridge may apply: +-duty_max V_bus; while braking,
    only the motion's sign (no plugging: braking never draws on the battery)."""
    v_max = chopper.duty_max * v_bus
    if not braking:
        return -v_max, v_max
    return (0.0, v_max) if omega_w > 0 else (-v_max, 0.0)


# ----------------------------------------------------------------- battery
class Pack:
    """Battery pack from cell values: Ns series, Np parallel (``battery`` of the config)."""

    def __init__(self, battery):
        b = battery
        self.b = b
        ns, np_ = b.cells_series, b.cells_parallel
        self.R0 = ns * b.R0_ohm / np_
        self.R1, self.C1 = ns * b.R1_ohm / np_, b.C1_F * np_ / ns
        self.R2, self.C2 = ns * b.R2_ohm / np_, b.C2_F * np_ / ns
        self.capacity_C = b.capacity_C
        self._soc = np.asarray(b.ocv_soc, float)
        self._ocv = np.asarray(b.ocv_V, float) * ns
        self.V_min, self.V_max = ns * b.V_cell_min_V, ns * b.V_cell_max_V

    def ocv(self, soc: float) -> float:
        """Pack open-circuit voltage [V] (linear in the OCV(SOC) table, held at its ends)."""
        return float(np.interp(soc, self._soc, self._ocv))

    def charge_limit(self, soc: float) -> float:
        """Charge acceptance [A] (>= 0): I_charge_max, tapering linearly to 0 at soc_max."""
        b = self.b
        if soc >= b.soc_max:
            return 0.0
        if soc <= b.soc_taper_start or b.soc_max <= b.soc_taper_start:
            return b.I_charge_max_A
        return b.I_charge_max_A * (b.soc_max - soc) / (b.soc_max - b.soc_taper_start)

    def terminal(self, emf: float, p0: float, k: float) -> tuple[float, float, bool]:
        """Terminal voltage and current for a load drawing ``p0 + k V`` [W] at voltage V.

        ``emf`` = OCV - RC voltages. Solves V I = p0 + k V with V = emf - R0 I.
        Returns (V, I, feasible); if the load asks more than the pack can give
        (voltage collapse) the maximum-power point is returned with feasible False.
        """
        if self.R0 == 0.0:
            return emf, p0 / emf + k, True
        a = emf + k * self.R0
        disc = a * a - 4.0 * self.R0 * (p0 + k * emf)
        feasible = disc >= 0.0
        current = (a - math.sqrt(max(disc, 0.0))) / (2.0 * self.R0)
        return emf - self.R0 * current, current, feasible

    def chemical_current(self, current: float) -> float:
        """Current that changes the charge [A]: all of a discharge, eta_c of a charge."""
        return current if current >= 0.0 else self.b.coulombic_efficiency * current

    def loss(self, current: float, v1: float, v2: float, ocv: float) -> float:
        """R0, RC-resistor and coulombic losses [W] (>= 0)."""
        p = self.R0 * current * current + (v1 * v1 / self.R1 if self.R1 > 0 else 0.0)
        p += v2 * v2 / self.R2 if self.R2 > 0 else 0.0
        if current < 0.0:
            p += (1.0 - self.b.coulombic_efficiency) * ocv * -current
        return p

    def rc_rates(self, current: float, v1: float, v2: float) -> tuple[float, float]:
        """dV1/dt, dV2/dt [V/s] of the RC pairs (a pair with R = 0 is absent)."""
        d1 = current / self.C1 - v1 / (self.R1 * self.C1) if self.R1 > 0 else 0.0
        d2 = current / self.C2 - v2 / (self.R2 * self.C2) if self.R2 > 0 else 0.0
        return d1, d2

    def stored_rc_energy(self, v1: float, v2: float) -> float:
        """Energy in the RC capacitors [J]."""
        return 0.5 * self.C1 * v1 * v1 + (0.5 * self.C2 * v2 * v2 if self.R2 > 0 else 0.0)
