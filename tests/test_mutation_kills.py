"""Details of the allocation and the power accounting that the other tests pass over (found by the
mutation run, mutmut 3.8.1): the conventions at exact thresholds that a user input reaches (a wheel at
rest, half the hold torque, half the standstill speed, equal current limits, the efficiency's input
threshold), a light braking request met by motoring, the moving allocation below half the standstill
speed, a wheel without a request beside one cut by the battery, the SOC floor flag without a drive
request, and the scale of the battery limits when nothing binds. Hand values use the husky_24V constants
written out in test_powertrain.HUSKY, never the model's functions."""
from __future__ import annotations

import copy
import math

import pytest

from gnt_fmu.power import EFFICIENCY_MIN_INPUT_POWER, instantaneous_efficiency, instantaneous_powers
from powertrain import control
from powertrain.components import voltage_window
from test_powertrain import HUSKY, hand_friction, husky_raw, model

H = HUSKY


def plan(m, omega, tau, soc=0.8):
    return control.make_plan(m.pt, m.drive.pack, omega, tau, soc, 0.0, 0.0)


def drive_current(cmd, w):
    """Motor current [A] that gives wheel torque cmd at wheel speed w by hand: the gearbox efficiency
    multiplies the power in its direction, and the motor also turns its own friction."""
    w_m = H.G * w
    tau_m = cmd / (H.G * H.eta_f) if cmd * w >= 0.0 else cmd * H.eta_b / H.G
    return (tau_m + hand_friction(w_m)) / H.kt


# ------------------------------------------------------------------ gnt_fmu.power
def test_efficiency_is_defined_at_the_input_threshold():
    """eq. 5.10 is 0 only *below* EFFICIENCY_MIN_INPUT_POWER: at exactly 1e-6 W of input the ratio counts
    (1e-6 N m at 1 rad/s, 0.25e-6 W of drag: eta = 0.75)."""
    powers = instantaneous_powers(1e-6, 0.0, 1.0, 0.0, p_drag=0.25e-6, p_roll=0.0, p_brake=0.0, p_grav=0.0)
    assert powers["P_input"] == EFFICIENCY_MIN_INPUT_POWER
    assert instantaneous_efficiency(powers) == pytest.approx(0.75, rel=1e-12)


# ------------------------------------------------------------------ components
def test_braking_voltage_window_of_a_wheel_at_rest():
    """A held wheel at rest (omega = 0 exactly) gets the reverse-side window [-duty V, 0]; the forward
    side is for omega > 0 only."""
    class Chopper:
        duty_max = 0.9

    assert voltage_window(True, 0.0, 20.0, Chopper) == (-18.0, 0.0)


# ------------------------------------------------------------------ control: the battery-limit scale
def test_the_battery_limit_scale_never_exceeds_one():
    """Nothing binds: the scale is 1 (the largest in [0, 1]), with the voltage floor's code."""
    assert control._scale(lambda s: True) == 1.0
    assert control.tightest_discharge_limit(lambda s: True, lambda s: True) == (1.0, control.VOLTAGE_FLOOR)


def test_a_tie_of_the_discharge_limits_is_the_voltage_floor():
    """Both limits allow the same scale (as an infeasible load does, which both share): the voltage
    floor's, as the docstring says. The bisection finds the dyadic 0.25 exactly."""
    def ok(s):
        return s <= 0.25

    assert control.tightest_discharge_limit(ok, ok) == (0.25, control.VOLTAGE_FLOOR)
    assert control.tightest_discharge_limit(ok, lambda s: s <= 0.5) == (0.25, control.DISCHARGE_LIMIT)
    assert control.tightest_discharge_limit(lambda s: s <= 0.5, ok) == (0.25, control.VOLTAGE_FLOOR)


def test_a_voltage_collapse_is_flagged_as_the_voltage_floor():
    """A weak pack (R0 = 1 ohm a cell, 0.875 ohm the pack: at most EMF^2 / 4 R0 = 220 W) asked for both
    stall currents at 1 rad/s (~400 W), the floor and the current limit set out of the way: the load is cut
    to the collapse point, and that is the voltage floor's."""
    m = model(R0_ohm=1.0, V_cell_min_V=1.0, I_discharge_max_A=1e5)
    p = plan(m, (1.0, 1.0), (50.0, 50.0))
    assert p.cause == [control.VOLTAGE_FLOOR, control.VOLTAGE_FLOOR]
    assert 0.0 < p.i_ref[0] < H.I_motor and p.i_ref[0] == p.i_ref[1]


# ------------------------------------------------------------------ control: per-wheel requests
def test_a_light_braking_request_is_met_by_motoring():
    """At 2 rad/s a braking request of 0.01 N m is less than the drive's own drag (G friction / eta_b =
    1.0 N m): the motor drives the difference (0.215 A), it is not a braking wheel, and at the SOC floor
    that drive is switched off like any other."""
    w, cmd = 2.0, -0.01
    i = drive_current(cmd, w)
    assert 0.0 < i * w < 1.0                                   # i = 0.215 A: motoring, not generating
    p = plan(model(), (w, w), (cmd, cmd))
    assert p.braking == [False, False] and p.cause == [control.NONE, control.NONE]
    assert p.i_ref[0] == pytest.approx(i, rel=1e-12) and p.tau_brake == [0.0, 0.0]
    empty = plan(model(), (w, w), (cmd, cmd), soc=0.10)             # soc_min
    assert empty.i_ref == [0.0, 0.0] and empty.cause == [control.SOC_FLOOR, control.SOC_FLOOR]
    assert empty.braking == [False, False]


def test_below_half_the_standstill_speed_the_moving_allocation_drives():
    """At 1e-4 rad/s (below half the standstill speed) a request of -0.05 N m is half held (weight
    0.05 / 0.1): the other half, the moving allocation, drives the current that gives the request (the
    motor does not regenerate this slowly), so i_ref = i / 2, and the brake takes half of what the
    held wheel's drag leaves: (0.05 - G friction / eta_b) / 2."""
    w, cmd = 1e-4, -0.05
    assert control.hold_weight(w, cmd) == 0.5
    i = drive_current(cmd, w)                                   # -0.0094 A, against the motion
    drag = H.G * hand_friction(H.G * w) / H.eta_b
    p = plan(model(), (w, w), (cmd, cmd))
    assert p.i_ref[0] == pytest.approx(0.5 * i, rel=1e-12)
    assert p.tau_brake[0] == pytest.approx(0.5 * (-cmd - drag), rel=1e-12)


def test_at_exactly_half_the_standstill_speed_the_moving_allocation_drives():
    """|omega| = 0.005 rad/s exactly is not above half the standstill speed: the moving allocation still
    drives there. A motor without Coulomb friction (T_coulomb = 0) would generate at this speed, so the
    threshold shows: i_ref = i / 2 (weight 0.5), not half the regeneration floor current."""
    raw = copy.deepcopy(husky_raw())
    raw["motor"]["T_coulomb_Nm"] = 0.0
    w, cmd = 0.5 * control.STANDSTILL_RAD_S, -0.05
    assert w == 0.005 and control.hold_weight(w, cmd) == 0.5
    w_m = H.G * w
    i = (cmd * H.eta_b / H.G + H.bv * w_m) / H.kt               # -0.0107 A, by hand without Coulomb friction
    p = plan(model(raw), (w, w), (cmd, cmd))
    assert p.i_ref[0] == pytest.approx(0.5 * i, rel=1e-12)
    assert p.tau_brake[0] == pytest.approx(0.5 * (-cmd - H.G * H.bv * w_m / H.eta_b), rel=1e-12)


@pytest.mark.parametrize("x", [0.5, 0.8])
def test_a_hold_blend_of_half_or_more_keeps_the_held_flags(x):
    """Weight 0.5 exactly (a request of half HOLD_TORQUE_NM at rest) or more: the flags are the held
    plan's (braking, speed floor); the currents and brake torques are the blend."""
    cmd = -x * control.HOLD_TORQUE_NM
    weight = control.hold_weight(0.0, cmd)
    assert weight == pytest.approx(x, abs=1e-15) and weight >= 0.5          # 0.5 exactly for x = 0.5
    p = plan(model(), (0.0, 0.0), (cmd, cmd))
    assert p.braking == [True, True] and p.cause == [control.SPEED_FLOOR, control.SPEED_FLOOR]
    assert p.i_ref[0] == pytest.approx((1.0 - weight) * drive_current(cmd, 0.0), rel=1e-12)
    assert p.tau_brake[0] == pytest.approx(weight * -cmd, rel=1e-12)


def test_the_moving_blend_does_not_drive_a_fully_held_wheel():
    """Right wheel fully held at rest (-50 N m, weight 1), left wheel 0.2 held (-0.02 N m at rest), a pack
    fused at 2 A. The moving allocation the left wheel blends with holds the right wheel as well: its
    small drive current (0.8 of the request's) is not cut by a battery limit, as it would be if the right
    wheel drove its -50 N m (18 A) there."""
    x = 0.02 / control.HOLD_TORQUE_NM
    p = plan(model(I_discharge_max_A=2.0), (0.0, 0.0), (-50.0, -0.02))
    assert p.i_ref[0] == 0.0 and p.tau_brake[0] == pytest.approx(50.0, rel=1e-12)
    assert p.braking[0] and p.cause[0] == control.SPEED_FLOOR
    assert p.i_ref[1] == pytest.approx((1.0 - x) * -0.02 / (H.G * H.eta_f * H.kt), rel=1e-12)
    assert p.tau_brake[1] == pytest.approx(x * 0.02, rel=1e-12)
    assert not p.braking[1] and p.cause[1] == control.NONE


def test_equal_motor_and_chopper_limits_report_the_motor():
    """With the chopper's current limit equal to the motor's (20 A), a request beyond both is the motor
    current's (the first limit in the chain), driving and regenerating."""
    raw = copy.deepcopy(husky_raw())
    raw["chopper"]["I_max_A"] = raw["motor"]["I_max_A"]
    m = model(raw)
    drive = plan(m, (1.0, 1.0), (60.0, 60.0))                   # 21.9 A asked
    assert drive.i_ref[0] == pytest.approx(H.I_motor, rel=1e-15)
    assert drive.cause == [control.DRIVE_MOTOR_CURRENT, control.DRIVE_MOTOR_CURRENT]
    a = -drive_current(-150.0, 2.0)                              # 32 A asked; the speed floor allows 23.6 A
    assert a > 23.6
    brake = plan(m, (2.0, 2.0), (-150.0, -150.0))
    assert brake.i_ref[0] == pytest.approx(-H.I_motor, rel=1e-15)
    assert brake.cause == [control.MOTOR_CURRENT, control.MOTOR_CURRENT]


def test_a_wheel_without_request_is_not_flagged_by_the_discharge_cut():
    """Right wheel asking 18 A at 1 rad/s, left wheel at rest without a request, a pack fused at 5 A: the
    right drive is cut to draw exactly 5 A, and only it is flagged."""
    m = model(I_discharge_max_A=5.0)
    w = 1.0
    p = plan(m, (w, 0.0), (50.0, 0.0))
    assert p.cause == [control.DISCHARGE_LIMIT, control.NONE] and p.i_ref[1] == 0.0
    a = p.i_ref[0]
    v = H.ns * 3.97 - H.R0 * 5.0                                 # OCV(0.8) = 7 x 3.97 V, 5 A through R0
    drawn = (H.aux + 2 * H.Pq + (H.Ra * a + H.Vb * math.tanh(a / H.Ib) + H.kt * H.G * w) * a
             + H.Ron * a * a + v * a * H.t_sw * H.f_sw)
    assert drawn == pytest.approx(5.0 * v, rel=1e-9)


def test_the_soc_floor_flags_idle_wheels_not_braking_ones():
    """At the SOC floor a wheel without a request is flagged (the pack is empty), a regenerating wheel
    beside it is not (10 N m at 2 rad/s: 1.9 A, within every regeneration limit)."""
    p = plan(model(), (0.0, 2.0), (0.0, -10.0), soc=0.10)
    assert p.braking == [False, True]
    assert p.cause == [control.SOC_FLOOR, control.NONE]
    assert p.i_ref[1] == pytest.approx(drive_current(-10.0, 2.0), rel=1e-12)


# ------------------------------------------------------------------ the defect mutant 12 of the duty limit showed
def test_the_duty_limit_on_a_stiff_pack_is_its_fixed_point():
    """A plain fixed-point iteration cycled here between 0.51 A and 18.34 A and returned the unlimited request
    with cause NONE (mutant _limit_duty_on_the_loaded_bus 12 survived because of it); the bisection on the
    bus voltage finds the fixed point. R0 = 0.13 ohm a cell (0.114 ohm the pack), both wheels asking 50 N m
    at 6 rad/s, the voltage floor
    and discharge limit set out of the way: the current is the fixed point a = (duty V(a) - kt G w - V_b) / Ra
    (the brush drop at its full value, as duty_current_bound has it), V(a) the loaded bus by hand."""
    from scipy.optimize import brentq

    w, r0, emf = 6.0, H.ns * 0.13 / H.np, H.ns * 3.97
    p = plan(model(R0_ohm=0.13, V_cell_min_V=1.0, I_discharge_max_A=1000.0), (w, w), (50.0, 50.0))

    def bus(a):
        p0 = H.aux + 2 * H.Pq + 2 * ((H.Ra * a + H.Vb * math.tanh(a / H.Ib) + H.kt * H.G * w) * a + H.Ron * a * a)
        k = 2 * a * H.t_sw * H.f_sw                 # V I = p0 + k V, V = emf - R0 I
        b = emf - k * r0
        return 0.5 * (b + math.sqrt(b * b - 4.0 * r0 * p0))

    fixed = brentq(lambda a: a - (H.duty * bus(a) - H.kt * H.G * w - H.Vb) / H.Ra, 0.0, 18.0, xtol=1e-13)
    assert p.i_ref[0] == pytest.approx(fixed, rel=1e-9)
    assert p.cause[0] == control.DRIVE_VOLTAGE
