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
    lost: dict = field(default_factory=lambda: {c: 0.0 for c in REGEN_LIMITS})   # W lost to each limit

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
        if x < 0.5:
            held.braking[s], held.cause[s] = moving.braking[s], moving.cause[s]
    held.lost = {c: max(held.lost[c], moving.lost[c]) for c in held.lost}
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
            a = -sign[s] * i_req if -sign[s] * i_req > 0 else 0.0     # generating current magnitude
            bounds = ((SPEED_FLOOR, regeneration_floor_current(w_m, m, c.R_on_ohm)), (MOTOR_CURRENT, m.I_max_A),
                      (CHOPPER_CURRENT, c.I_max_A))
        else:
            sign[s] = math.copysign(1.0, i_req) if i_req != 0 else 1.0
            a = abs(i_req)
            v_room = c.duty_max * emf - m.kt_Nm_per_A * abs(w_m) * (1.0 if i_req * w_m >= 0 else -1.0) - m.V_brush_V
            bounds = ((DRIVE_MOTOR_CURRENT, m.I_max_A), (DRIVE_CHOPPER_CURRENT, c.I_max_A),
                      (DRIVE_VOLTAGE, max(v_room, 0.0) / m.Ra_ohm))
        for cause, bound in bounds:
            if a > bound:
                if braking:
                    plan.lost[cause] += (_regen_wheel_torque(a, sign[s], w_m, m, g)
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
            def discharge_ok(s):
                v, i, feasible = pack.terminal(emf, *bus_draw(pt, currents(scale_drive=s), omega))
                return feasible and i <= b.I_discharge_max_A and v >= pack.V_min
            scale = _scale(discharge_ok)
            v, i, _ = pack.terminal(emf, *bus_draw(pt, currents(scale_drive=1.0), omega))
            cause = DISCHARGE_LIMIT if i > b.I_discharge_max_A else VOLTAGE_FLOOR
        if scale < 1.0:
            for s in (0, 1):
                if not plan.braking[s] and magnitude[s] > 0:
                    magnitude[s] *= scale
                    plan.cause[s] = cause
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
    return plan


def _cut_regen(plan, magnitude, sign, omega, pt, scale, cause):
    m, g = pt.motor, pt.gearbox
    for s in (0, 1):
        if plan.braking[s] and magnitude[s] > 0:
            w_m = g.ratio * omega[s]
            plan.lost[cause] += (_regen_wheel_torque(magnitude[s], sign[s], w_m, m, g)
                                 - _regen_wheel_torque(magnitude[s] * scale, sign[s], w_m, m, g)) * abs(omega[s])
            magnitude[s] *= scale
            plan.cause[s] = cause
