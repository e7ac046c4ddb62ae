"""The allocation's details that the drive cycles pass over (found by the mutation run): the standstill
hold weight and its blend, continuity of the allocation in wheel speed and request, the RC voltages in
the pack EMF, one wheel driving while the other brakes against a battery limit, and the component laws
with constants other than the presets' (a Coulomb width of 1 rad/s hides a swapped division)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from powertrain import control
from powertrain.components import Pack, motor_friction, voltage_window
from test_powertrain import HUSKY, model

H = HUSKY


@pytest.mark.parametrize("w, cmd, weight", [
    (0.0, -1.0, 1.0),            # held: at rest, a firm braking request
    (0.004, -1.0, 1.0),          # below half the standstill speed (0.005 rad/s): fully held
    (0.0075, -1.0, 0.5),         # halfway up the speed blend: 2 - 2 * 0.0075 / 0.01
    (-0.0075, -1.0, 0.5),        # either direction
    (0.012, -1.0, 0.0),          # above the standstill speed: moving
    (0.0, -0.05, 0.5),           # half of HOLD_TORQUE_NM (0.1 N m)
    (0.0075, -0.05, 0.25),       # both blends at once
    (0.0, 0.0, 0.0),             # no request: nothing to hold
    (0.0, 0.5, 0.0),             # a drive request is never held
])
def test_hold_weight_by_hand(w, cmd, weight):
    assert control.hold_weight(w, cmd) == pytest.approx(weight, abs=1e-15)


def plan_at(pt, pack, w, cmd, soc=0.8, v1=0.0, v2=0.0):
    return control.make_plan(pt, pack, (w, w), (cmd, cmd), soc, v1, v2)


def jumps(values, factor=4.0):
    """Indices where a step of ``values`` is ``factor`` times larger than both its neighbours' steps:
    a jump in an otherwise smooth sweep."""
    d = np.abs(np.diff(values))
    return [k for k in range(1, len(d) - 1) if d[k] > factor * max(d[k - 1], d[k + 1]) + 1e-12]


@pytest.mark.parametrize("cmd", [-1.0, -0.05, -0.2])
def test_allocation_is_continuous_through_the_standstill_blend(cmd):
    """Sweeping the wheel speed through the blend band (0.005 to 0.01 rad/s) and beyond: no jump in the
    current reference or the brake torque at the band's edges or inside (a blend written wrong jumps
    there by the moving allocation's current). The sweep starts just above 0: at exactly 0 the gearbox
    efficiency's direction flips with the sign of the power, which is a jump of the model, not the blend."""
    m = model()
    pt, pack = m.pt, m.drive.pack
    speeds = np.linspace(1e-6, 0.015, 601)
    plans = [plan_at(pt, pack, w, cmd) for w in speeds]
    for field in ("i_ref", "tau_brake"):
        values = np.array([getattr(p, field)[0] for p in plans])
        assert jumps(values) == [], (field, [speeds[k] for k in jumps(values)])
    if cmd <= -control.HOLD_TORQUE_NM:      # held at rest: no current, the request on the brakes (no drag)
        held = plan_at(pt, pack, 0.0, cmd)
        assert held.i_ref[0] == 0.0 and held.tau_brake[0] == pytest.approx(-cmd, rel=1e-12)


def test_light_request_at_standstill_blends_hold_and_drive():
    """-0.05 N m at rest is half held (weight 0.5): half the brake torque of a full hold and half the
    current the moving allocation uses to motor the difference to the drive's drag."""
    m = model()
    pt, pack = m.pt, m.drive.pack
    full = control._make_plan(pt, pack, (0.0, 0.0), (-0.05, -0.05), 0.8, 0.0, 0.0, [True, True])
    free = control._make_plan(pt, pack, (0.0, 0.0), (-0.05, -0.05), 0.8, 0.0, 0.0, [False, False])
    blended = control.make_plan(pt, pack, (0.0, 0.0), (-0.05, -0.05), 0.8, 0.0, 0.0)
    assert full.tau_brake[0] == pytest.approx(0.05, rel=1e-12) and full.i_ref[0] == 0.0
    assert blended.tau_brake[0] == pytest.approx(0.5 * full.tau_brake[0] + 0.5 * free.tau_brake[0], rel=1e-12)
    assert blended.i_ref[0] == pytest.approx(0.5 * free.i_ref[0], rel=1e-12)
    # the free allocation at rest (no power flows, the gearbox counts forward, no friction at rest):
    # the motor torque for -0.05 N m at the wheel, i = tau / (G eta_f kt), negative
    assert free.i_ref[0] == pytest.approx(-0.05 / (H.G * H.eta_f * H.kt), rel=1e-12)


def test_rc_voltages_lower_the_emf_that_limits_the_drive():
    """The pack EMF is OCV - v1 - v2 (the RC pairs' voltages, positive while discharging): with them the
    duty limit binds at a lower current. Each pair's voltage counts with its sign."""
    m = model()
    pt, pack = m.pt, m.drive.pack
    w, cmd = 6.5, 40.0                         # at the duty limit (code 13)
    base = plan_at(pt, pack, w, cmd)
    one = plan_at(pt, pack, w, cmd, v1=0.5)
    two = plan_at(pt, pack, w, cmd, v2=0.5)
    both = plan_at(pt, pack, w, cmd, v1=0.25, v2=0.25)
    assert base.cause[0] == one.cause[0] == control.DRIVE_VOLTAGE
    assert one.i_ref[0] < base.i_ref[0]
    assert one.i_ref[0] == pytest.approx(two.i_ref[0], rel=1e-12) == pytest.approx(both.i_ref[0], rel=1e-12)
    # by hand: 0.5 V less EMF is at most duty_max * 0.5 V less across Ra, 1.9 A less current; less current
    # sags the bus less, which gives some of it back (measured 1.685 A)
    assert 0.8 * H.duty * 0.5 / H.Ra < base.i_ref[0] - one.i_ref[0] < H.duty * 0.5 / H.Ra
    opposite = plan_at(pt, pack, w, cmd, v1=0.5, v2=-0.5)
    assert opposite.i_ref[0] == pytest.approx(base.i_ref[0], rel=1e-12)


def test_a_driving_wheel_is_not_cut_by_a_regeneration_limit():
    """At the SOC ceiling the braking wheel loses its regeneration; the other wheel, driving, keeps its
    current and is not counted in E_lost."""
    m = model(soc_initial=0.95)
    pt, pack = m.pt, m.drive.pack
    soc = pt.battery.soc_max
    mixed = control.make_plan(pt, pack, (3.0, 3.0), (10.0, -10.0), soc, 0.0, 0.0)
    alone = control.make_plan(pt, pack, (3.0, 3.0), (10.0, 10.0), soc, 0.0, 0.0)
    assert mixed.cause[1] == control.SOC_CEILING and not mixed.braking[0]
    assert mixed.i_ref[0] == pytest.approx(alone.i_ref[0], rel=1e-12)
    assert mixed.lost_wheel[0][control.SOC_CEILING] == 0.0
    assert mixed.lost_wheel[1][control.SOC_CEILING] == pytest.approx(mixed.tau_brake[1] * 3.0, rel=1e-12)


def test_lost_power_of_two_braking_wheels_adds_up():
    """Both wheels braking into a full pack: each wheel's lost power is its own brake power, and the
    total is their sum (not the last wheel's)."""
    m = model(soc_initial=0.95)
    pt, pack = m.pt, m.drive.pack
    plan = control.make_plan(pt, pack, (3.0, 2.0), (-10.0, -6.0), pt.battery.soc_max, 0.0, 0.0)
    for s, w in enumerate((3.0, 2.0)):
        assert plan.lost_wheel[s][control.SOC_CEILING] == pytest.approx(plan.tau_brake[s] * w, rel=1e-12)
    assert plan.lost[control.SOC_CEILING] == pytest.approx(plan.tau_brake[0] * 3.0 + plan.tau_brake[1] * 2.0,
                                                           rel=1e-12)


@pytest.mark.parametrize("w_c", [0.2, 5.0])
def test_motor_friction_with_other_coulomb_widths(w_c):
    """T_c tanh(w / w_c) + b w, by hand, with a Coulomb width other than the presets' 1 rad/s."""
    class Motor:
        T_coulomb_Nm, w_coulomb_rad_s, b_viscous_Nm_s = 0.3, w_c, 2e-3

    for w in (-7.0, 0.1, 1.0, 40.0):
        assert motor_friction(w, Motor) == pytest.approx(0.3 * math.tanh(w / w_c) + 2e-3 * w, rel=1e-15)


def test_voltage_window_never_plugs():
    """Braking, the bridge applies only the motion's sign: [0, V] forward, [-V, 0] backward; driving,
    [-V, V] (V = duty_max V_bus)."""
    class Chopper:
        duty_max = 0.9

    assert voltage_window(True, 2.0, 20.0, Chopper) == (0.0, 18.0)
    assert voltage_window(True, -2.0, 20.0, Chopper) == (-18.0, 0.0)
    assert voltage_window(False, -2.0, 20.0, Chopper) == (-18.0, 18.0)


def test_pack_is_the_preset():
    assert isinstance(model().drive.pack, Pack)


def test_small_regeneration_into_a_full_pack_is_cut_too():
    """At the SOC ceiling even a regeneration current below 1 A is cut (all of it to the brakes), and a
    wheel held at standstill (nothing to regenerate) keeps the speed floor as its cause."""
    m = model(soc_initial=0.95)
    pt, pack = m.pt, m.drive.pack
    soc = pt.battery.soc_max
    light = control.make_plan(pt, pack, (3.0, 3.0), (-2.0, -2.0), soc, 0.0, 0.0)     # about 0.5 A each
    free = control.make_plan(pt, pack, (3.0, 3.0), (-2.0, -2.0), 0.8, 0.0, 0.0)
    assert 0.0 < -free.i_ref[0] < 1.0
    assert light.cause == [control.SOC_CEILING] * 2 and light.i_ref == [0.0, 0.0]
    held = control.make_plan(pt, pack, (0.003, 0.003), (-5.0, -5.0), soc, 0.0, 0.0)   # held at standstill
    assert held.cause == [control.SPEED_FLOOR] * 2 and held.i_ref == [0.0, 0.0]
    assert held.lost_wheel[0][control.SOC_CEILING] == 0.0
    assert held.lost_wheel[0][control.SPEED_FLOOR] == pytest.approx(held.tau_brake[0] * 0.003, rel=1e-12)


# ------------------------------------------------------------------ each wheel on its own
def test_the_right_wheel_alone_is_limited_like_the_left():
    """Either wheel alone meets the battery limits: the right one braking into a full pack, the right one
    driving into an empty one (the other wheel idle)."""
    m = model(soc_initial=0.95)
    pt, pack = m.pt, m.drive.pack
    full = control.make_plan(pt, pack, (3.0, 3.0), (-10.0, 0.5), pt.battery.soc_max, 0.0, 0.0)
    assert full.braking == [True, False] and full.cause[0] == control.SOC_CEILING and full.i_ref[0] == 0.0
    empty = control.make_plan(pt, pack, (3.0, 3.0), (20.0, 0.0), pt.battery.soc_min, 0.0, 0.0)
    assert empty.cause[0] == control.SOC_FLOOR and empty.i_ref[0] == 0.0


def test_discharge_limit_scales_only_the_driving_wheel():
    """One wheel drives at the battery's discharge limit while the other regenerates: the drive current is
    scaled down, the regeneration current is untouched (it is the charging side's business)."""
    m = model(I_discharge_max_A=2.0)
    pt, pack = m.pt, m.drive.pack
    plan = control.make_plan(pt, pack, (3.0, 3.0), (-6.0, 40.0), 0.8, 0.0, 0.0)
    alone = control.make_plan(pt, pack, (3.0, 3.0), (-6.0, 0.0), 0.8, 0.0, 0.0)
    assert plan.braking == [True, False] and plan.cause[1] in (control.DISCHARGE_LIMIT, control.VOLTAGE_FLOOR)
    assert plan.i_ref[0] == pytest.approx(alone.i_ref[0], rel=1e-12)
    right = control.make_plan(pt, pack, (3.0, 3.0), (40.0, -6.0), 0.8, 0.0, 0.0)     # mirrored
    assert right.cause[0] == plan.cause[1] and right.i_ref[0] == pytest.approx(plan.i_ref[1], rel=1e-12)


@pytest.mark.parametrize("soc_offset", [0.0, -1e-9])
def test_an_empty_pack_cuts_even_a_small_drive_and_flags_both_wheels(soc_offset):
    """At the SOC floor (exactly, or below) a drive request of less than 1 A is cut to nothing, and both
    wheels are flagged, also the one with no request."""
    m = model()
    pt, pack = m.pt, m.drive.pack
    soc = pt.battery.soc_min + soc_offset
    plan = control.make_plan(pt, pack, (3.0, 3.0), (0.6, 0.0), soc, 0.0, 0.0)
    free = control.make_plan(pt, pack, (3.0, 3.0), (0.6, 0.0), 0.8, 0.0, 0.0)
    assert 0.0 < free.i_ref[0] < 1.0
    assert plan.i_ref[0] == 0.0 and plan.cause == [control.SOC_FLOOR, control.SOC_FLOOR]


def test_charge_acceptance_is_capped_by_the_voltage_ceiling():
    """Charging near the top of the pack's voltage window: the accepted current is (V_max - EMF) / R0,
    below the charge current limit, and the regeneration is cut to it (cause 4)."""
    m = model(I_charge_max_A=100.0)
    pt, pack = m.pt, m.drive.pack
    soc = 0.5
    emf = pack.V_max - 0.05                           # RC voltages put the EMF 50 mV below the ceiling
    v1 = pack.ocv(soc) - emf
    accept = 0.05 / pack.R0                           # 2.857 A, by hand
    plan = control.make_plan(pt, pack, (6.0, 6.0), (-25.0, -25.0), soc, v1, 0.0)
    assert plan.cause == [control.CHARGE_LIMIT] * 2
    v, i, _ = pack.terminal(emf, *control.bus_draw(pt, plan.i_ref, (6.0, 6.0)))
    assert i == pytest.approx(-accept, rel=1e-9) and v == pytest.approx(pack.V_max, rel=1e-12)


def test_ideal_pack_accepts_up_to_the_charge_limit():
    """An ideal source (R0 = 0) has no voltage ceiling term: only the charge current limit acts."""
    m = model(R0_ohm=0.0, I_charge_max_A=1.0)
    pt, pack = m.pt, m.drive.pack
    plan = control.make_plan(pt, pack, (6.0, 6.0), (-25.0, -25.0), 0.5, 0.0, 0.0)
    assert plan.cause == [control.CHARGE_LIMIT] * 2
    _, i, _ = pack.terminal(pack.ocv(0.5), *control.bus_draw(pt, plan.i_ref, (6.0, 6.0)))
    assert i == pytest.approx(-1.0, rel=1e-9)


def test_a_held_wheel_keeps_its_cause_beside_a_regenerating_one():
    """Into a full pack: the regenerating wheel is cut by the SOC ceiling, the wheel held at standstill
    stays with the speed floor (nothing of it was cut by the pack)."""
    m = model(soc_initial=0.95)
    pt, pack = m.pt, m.drive.pack
    plan = control.make_plan(pt, pack, (0.003, 3.0), (-5.0, -5.0), pt.battery.soc_max, 0.0, 0.0)
    assert plan.cause == [control.SPEED_FLOOR, control.SOC_CEILING]


def test_near_standstill_a_light_request_is_not_regenerative_braking():
    """Below half the standstill speed an unheld braking request is not regeneration (nothing to recover):
    the drive meets it as a torque."""
    m = model()
    pt, pack = m.pt, m.drive.pack
    free = control._make_plan(pt, pack, (0.002, 0.002), (-0.05, -0.05), 0.8, 0.0, 0.0, [False, False])
    assert free.braking == [False, False]


def test_braking_near_the_no_load_speed_is_not_duty_limited():
    """At 7.3 rad/s the duty range leaves a drive current of about 1 A, but that bound is for driving:
    regeneration there (4 A) is limited by its own causes, never by the drive voltage (13)."""
    m = model()
    pt, pack = m.pt, m.drive.pack
    plan = control.make_plan(pt, pack, (7.3, 7.3), (-20.0, -20.0), 0.8, 0.0, 0.0)
    drive_bound = control.duty_current_bound(H.duty * pack.ocv(0.8), H.G * 7.3, 1.0, pt.motor)   # 1.3 A
    assert plan.braking == [True, True] and control.DRIVE_VOLTAGE not in plan.cause
    assert -plan.i_ref[0] > drive_bound + 1.0


def test_a_small_drive_current_is_duty_limited_too():
    """Just below the no-load speed, where the duty range holds less than 1 A, a request of more is cut
    to the bound (13), however small."""
    m = model()
    pt, pack = m.pt, m.drive.pack
    emf = pack.ocv(0.8)
    from scipy.optimize import brentq

    w = brentq(lambda w: control.duty_current_bound(H.duty * emf, H.G * w, 1.0, pt.motor) - 0.5, 5.0, 7.5)
    plan = control.make_plan(pt, pack, (w, w), (1.5, 1.5), 0.8, 0.0, 0.0)
    assert plan.cause == [control.DRIVE_VOLTAGE] * 2
    assert 0.0 < plan.i_ref[0] < 0.5                  # below the bound at the EMF: the loaded bus sags
