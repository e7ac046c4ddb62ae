"""Torque allocation for one communication step (quasi-static).

Given the wheel speeds and the torque each wheel is asked for, decide the
motor current references, the friction-brake torques and which limit acted.

A braking request (torque against the motion, more than the drive's own drag;
a lighter one is met by motoring the difference, so that the wheel torque is
continuous in the request) is met first by the motor as a generator, within, in this order: the speed floor (the back-EMF must beat
resistance and brush drop), the motor current limit, the chopper current
limit, the battery's charge acceptance (with its voltage ceiling) and the SOC
ceiling. Each reduction of regenerative wheel torque is attributed to the limit
that caused it (``lost`` [W]); what regeneration cannot take is friction-brake
torque. A driving request is cut by the motor and chopper current limits, the
chopper voltage (duty) limit, the battery discharge current, the battery
voltage floor and the SOC floor (``torque_limited``). At standstill (wheel
speed below ``STANDSTILL_RAD_S``) a positive request drives and a negative
request is a braking request: the friction brakes hold the wheel (blended
with the moving allocation between half that speed and it, so that the
allocation is continuous in the wheel speed).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from .components import (motor_friction, motor_torque, motor_torque_for, regeneration_floor_current,
                         steady_voltage, wheel_torque)

# cause codes (per wheel): regeneration limits, then driving limits
NONE, SPEED_FLOOR, MOTOR_CURRENT, CHOPPER_CURRENT, CHARGE_LIMIT, SOC_CEILING, OVERSPEED = 0, 1, 2, 3, 4, 5, 6
DRIVE_MOTOR_CURRENT, DRIVE_CHOPPER_CURRENT, DRIVE_VOLTAGE, DISCHARGE_LIMIT, VOLTAGE_FLOOR, SOC_FLOOR = (
    11, 12, 13, 14, 15, 16)
STANDSTILL_RAD_S = 0.01   # rad/s: below it a positive request drives and a negative one holds on the brakes
HOLD_TORQUE_NM = 0.1      # N m: a negative request smaller than this at standstill is only partly held
REGEN_LIMITS = {SPEED_FLOOR: "speed_floor", MOTOR_CURRENT: "motor_current", CHOPPER_CURRENT: "chopper_current",
                CHARGE_LIMIT: "charge_limit", SOC_CEILING: "soc_ceiling"}
CAUSE_TEXT = {
    SPEED_FLOOR: "regeneration limited by the speed floor (back-EMF below resistive and brush drops)",
    MOTOR_CURRENT: "regeneration limited by the motor current limit",
    CHOPPER_CURRENT: "regeneration limited by the chopper current limit",
    CHARGE_LIMIT: "regeneration limited by the battery charge acceptance",
    SOC_CEILING: "regeneration off: battery at its SOC ceiling",
    OVERSPEED: "overspeed: the back-EMF exceeds the chopper's voltage range, the current is not controlled",
    DRIVE_MOTOR_CURRENT: "drive torque limited by the motor current limit",
    DRIVE_CHOPPER_CURRENT: "drive torque limited by the chopper current limit",
    DRIVE_VOLTAGE: "drive torque limited by the chopper voltage (duty x battery voltage)",
    DISCHARGE_LIMIT: "drive torque limited by the battery discharge current",
    VOLTAGE_FLOOR: "drive torque limited by the battery voltage floor",
    SOC_FLOOR: "drive torque off: battery at its SOC floor",
}


@dataclass
class Plan:
    """Decisions for one step, per wheel (right, left)."""

    i_ref: list = field(default_factory=lambda: [0.0, 0.0])        # A
    braking: list = field(default_factory=lambda: [False, False])
    tau_brake: list = field(default_factory=lambda: [0.0, 0.0])    # N m, friction-brake magnitude
    cause: list = field(default_factory=lambda: [NONE, NONE])
    # W of regenerative wheel power each limit took, per wheel: it becomes friction-brake power, so
    # sum over limits of lost_wheel[s] = tau_brake[s] |omega[s]| (a wheel held at standstill: the speed floor)
    lost_wheel: list = field(default_factory=lambda: [{c: 0.0 for c in REGEN_LIMITS} for _ in range(2)])

    @property
    def lost(self) -> dict:
        """W lost to each limit, both wheels."""
        return {c: self.lost_wheel[0][c] + self.lost_wheel[1][c] for c in REGEN_LIMITS}

    @property
    def regen_limited(self) -> bool:
        return any(b and NONE < c <= SOC_CEILING for b, c in zip(self.braking, self.cause)) or OVERSPEED in self.cause

    @property
    def torque_limited(self) -> bool:
        return any(c >= DRIVE_MOTOR_CURRENT for c in self.cause)


def _regen_wheel_torque(magnitude: float, sign: float, w_m: float, motor, gearbox) -> float:
    """|wheel torque| [N m] with a generating current of the given magnitude."""
    return abs(wheel_torque(motor_torque(-sign * magnitude, w_m, motor), w_m, gearbox))


def bus_draw(pt, currents, omega) -> tuple[float, float]:
    """Quasi-static load on the battery: (p0 [W], k [A]) with P = p0 + k V_bus."""
    m, g, c = pt.motor, pt.gearbox, pt.chopper
    p0 = pt.P_aux_W + 2.0 * c.P_quiescent_W
    k = 0.0
    for i, w in zip(currents, omega):
        p0 += steady_voltage(i, g.ratio * w, m) * i + c.R_on_ohm * i * i
        k += abs(i) * c.t_sw_s * c.f_sw_Hz
    return p0, k


def _scale(limit_ok, lo=0.0, hi=1.0) -> float:
    """Largest s in [lo, hi] with limit_ok(s) (monotonic), by bisection."""
    if limit_ok(hi):
        return hi
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        if limit_ok(mid):
            lo = mid
        else:
            hi = mid
    return lo


def hold_weight(w: float, cmd: float) -> float:
    """How much a wheel is held on the brakes [0, 1]: 1 below half the standstill speed with a
    request below -HOLD_TORQUE_NM, 0 above the standstill speed or for a request >= 0, linear
    between in both (so that the allocation is continuous for integrators)."""
    if cmd >= 0.0:
        return 0.0
    speed = min(max(2.0 - 2.0 * abs(w) / STANDSTILL_RAD_S, 0.0), 1.0)
    return speed * min(-cmd / HOLD_TORQUE_NM, 1.0)


def make_plan(pt, pack, omega, tau_cmd, soc: float, v1: float, v2: float) -> Plan:
    """Allocate the requested wheel torques for one step (see module docstring)."""
    weights = [hold_weight(w, cmd) for w, cmd in zip(omega, tau_cmd)]
    if all(x in (0.0, 1.0) for x in weights):
        return _make_plan(pt, pack, omega, tau_cmd, soc, v1, v2, [x == 1.0 for x in weights])
    held = _make_plan(pt, pack, omega, tau_cmd, soc, v1, v2, [x > 0.0 for x in weights])
    moving = _make_plan(pt, pack, omega, tau_cmd, soc, v1, v2, [x == 1.0 for x in weights])
    for s, x in enumerate(weights):
        held.i_ref[s] = x * held.i_ref[s] + (1.0 - x) * moving.i_ref[s]
        held.tau_brake[s] = x * held.tau_brake[s] + (1.0 - x) * moving.tau_brake[s]
        held.lost_wheel[s] = {c: x * held.lost_wheel[s][c] + (1.0 - x) * moving.lost_wheel[s][c]
                              for c in REGEN_LIMITS}       # blended as the brake torque is
        if x < 0.5:
            held.braking[s], held.cause[s] = moving.braking[s], moving.cause[s]
    return held


def _make_plan(pt, pack, omega, tau_cmd, soc, v1, v2, hold) -> Plan:
    """The allocation with the wheels flagged in ``hold`` held on the friction brakes."""
    m, g, c, b = pt.motor, pt.gearbox, pt.chopper, pt.battery
    emf = pack.ocv(soc) - v1 - v2
    plan = Plan()
    magnitude, sign = [0.0, 0.0], [1.0, 1.0]
    for s in (0, 1):
        w, cmd = omega[s], tau_cmd[s]
        w_m = g.ratio * w
        i_req = (motor_torque_for(cmd, w, g) + motor_friction(w_m, m)) / m.kt_Nm_per_A
        holding = hold[s]                                   # "negative = braking": hold on the brakes
        # braking = the motor generates; a request below the drive's own drag is met by motoring the
        # difference, so that the wheel torque is continuous in the request (no jump at zero torque)
        generating = i_req * w < 0.0
        braking = (cmd * w < 0.0 and abs(w) > 0.5 * STANDSTILL_RAD_S and generating) or holding
        plan.braking[s] = braking
        if holding:
            sign[s], a = 1.0, 0.0
            plan.cause[s] = SPEED_FLOOR                    # nothing to regenerate at standstill
            bounds = ()
        elif braking:
            sign[s] = math.copysign(1.0, w)
            a = -sign[s] * i_req                                      # generating: > 0 by the test above
            bounds = ((SPEED_FLOOR, regeneration_floor_current(w_m, m, c.R_on_ohm)), (MOTOR_CURRENT, m.I_max_A),
                      (CHOPPER_CURRENT, c.I_max_A))
        else:
            sign[s] = math.copysign(1.0, i_req)
            a = abs(i_req)
            bounds = ((DRIVE_MOTOR_CURRENT, m.I_max_A), (DRIVE_CHOPPER_CURRENT, c.I_max_A),   # at the EMF: the
                      (DRIVE_VOLTAGE, duty_current_bound(c.duty_max * emf, w_m, sign[s], m)))  # sag comes later
        for cause, bound in bounds:
            if a > bound:
                if braking:
                    plan.lost_wheel[s][cause] += (_regen_wheel_torque(a, sign[s], w_m, m, g)
                                                  - _regen_wheel_torque(bound, sign[s], w_m, m, g)) * abs(w)
                plan.cause[s] = cause            # the tightest (last) cut is the one that binds
                a = bound
        magnitude[s] = a

    def currents(scale_brake=1.0, scale_drive=1.0):
        return [(-sign[s] * magnitude[s] * scale_brake) if plan.braking[s] else sign[s] * magnitude[s] * scale_drive
                for s in (0, 1)]

    # battery limits on charging (regeneration)
    if any(plan.braking[s] and magnitude[s] > 0 for s in (0, 1)):
        if soc >= b.soc_max:
            _cut_regen(plan, magnitude, sign, omega, pt, 0.0, SOC_CEILING)
        else:
            accept = pack.charge_limit(soc)
            if pack.R0 > 0:
                accept = min(accept, max(pack.V_max - emf, 0.0) / pack.R0)     # voltage ceiling
            def charge_ok(s):
                return pack.terminal(emf, *bus_draw(pt, currents(scale_brake=s), omega))[1] >= -accept
            scale = _scale(charge_ok)
            if scale < 1.0:
                _cut_regen(plan, magnitude, sign, omega, pt, scale, CHARGE_LIMIT)
    # battery limits on discharging (driving)
    if any(not plan.braking[s] and magnitude[s] > 0 for s in (0, 1)):
        if soc <= b.soc_min:
            scale, cause = 0.0, SOC_FLOOR
        else:
            def terminal(s):
                return pack.terminal(emf, *bus_draw(pt, currents(scale_drive=s), omega))

            scale, cause = tightest_discharge_limit(lambda s: terminal(s)[2] and terminal(s)[1] <= b.I_discharge_max_A,
                                                    lambda s: terminal(s)[2] and terminal(s)[0] >= pack.V_min)
        if scale < 1.0:
            for s in (0, 1):
                if not plan.braking[s] and magnitude[s] > 0:
                    magnitude[s] *= scale
                    plan.cause[s] = cause
    _limit_duty_on_the_loaded_bus(plan, magnitude, sign, omega, pt, pack, emf, currents)
    plan.i_ref = currents()
    if soc <= b.soc_min:                     # an empty pack is flagged even without a drive request
        for s in (0, 1):
            if not plan.braking[s]:
                plan.cause[s] = SOC_FLOOR
    for s in (0, 1):     # beyond the duty range the bridge cannot hold the current (see model.motor_voltage)
        if m.kt_Nm_per_A * abs(g.ratio * omega[s]) + m.V_brush_V > c.duty_max * emf:
            plan.cause[s] = OVERSPEED
    for s in (0, 1):
        if plan.braking[s]:
            w_m = g.ratio * omega[s]
            delivered = abs(wheel_torque(motor_torque(plan.i_ref[s], w_m, m), w_m, g))
            plan.tau_brake[s] = max(abs(tau_cmd[s]) - delivered, 0.0)
            if hold[s]:                      # held at standstill: all brake power, lost to the speed floor
                plan.lost_wheel[s][SPEED_FLOOR] = plan.tau_brake[s] * abs(omega[s])
    return plan


def duty_current_bound(v_max: float, w_m: float, sign: float, motor) -> float:
    """Largest current magnitude [A] of sign ``sign`` that a motor voltage of at most ``v_max`` [V] holds
    at motor speed ``w_m``, with the full brush drop (the rule of the overspeed cause as well)."""
    back_emf = motor.kt_Nm_per_A * sign * w_m        # against the current; helping it when of the other sign
    return max(v_max - back_emf - motor.V_brush_V, 0.0) / motor.Ra_ohm


def tightest_discharge_limit(current_ok, voltage_ok) -> tuple[float, int]:
    """(scale of the drive currents, cause) for the battery's discharge current and voltage floor:
    the limit that allows the smaller scale binds (an infeasible load is the voltage floor's)."""
    by_current, by_voltage = _scale(current_ok), _scale(voltage_ok)
    return (by_current, DISCHARGE_LIMIT) if by_current < by_voltage else (by_voltage, VOLTAGE_FLOOR)


def _limit_duty_on_the_loaded_bus(plan, magnitude, sign, omega, pt, pack, emf, currents) -> None:
    """The bridge applies at most duty_max times the terminal voltage, which sags under the load.

    Each driving current is a_s(V) = min(request_s, bound_s(duty_max V)) at the bus voltage V, and V
    is the terminal voltage those currents leave, V = V_bus(a(V)). a(V) grows with V and V_bus falls
    as the currents grow, so V_bus(a(V)) - V falls: one root, found by bisection on V in
    [0, V_bus(a(0))]. (A plain fixed-point iteration contracts only by about R0 / Ra and cycles
    between two currents on a pack with a large R0.)
    """
    driving = [s for s in (0, 1) if not plan.braking[s] and magnitude[s] > 0.0]
    requested = list(magnitude)

    def bus_voltage_at(v: float) -> float:          # the currents a(v) are left in magnitude
        for s in driving:
            magnitude[s] = min(requested[s], duty_current_bound(pt.chopper.duty_max * v, pt.gearbox.ratio * omega[s],
                                                                sign[s], pt.motor))
        return pack.terminal(emf, *bus_draw(pt, currents(), omega))[0]

    if not driving:
        return
    bus_voltage_at(pack.terminal(emf, *bus_draw(pt, currents(), omega))[0])   # at the requests' own voltage
    if all(magnitude[s] == requested[s] for s in driving):
        return                                      # the requests hold at the voltage they leave: the root
    lo, hi = 0.0, max(bus_voltage_at(0.0), 0.0)
    for _ in range(80):                             # 2^-80 of the bracket: round-off
        mid = 0.5 * (lo + hi)
        if bus_voltage_at(mid) > mid:
            lo = mid
        else:
            hi = mid
    bus_voltage_at(lo)                              # the currents at the root (from below: within limits)
    for s in driving:
        if magnitude[s] < requested[s] * (1.0 - 1e-12):
            plan.cause[s] = DRIVE_VOLTAGE


def _cut_regen(plan, magnitude, sign, omega, pt, scale, cause):
    m, g = pt.motor, pt.gearbox
    for s in (0, 1):
        if plan.braking[s] and magnitude[s] > 0:
            w_m = g.ratio * omega[s]
            plan.lost_wheel[s][cause] += (_regen_wheel_torque(magnitude[s], sign[s], w_m, m, g)
                                          - _regen_wheel_torque(magnitude[s] * scale, sign[s], w_m, m, g)
                                          ) * abs(omega[s])
            magnitude[s] *= scale
            plan.cause[s] = cause
