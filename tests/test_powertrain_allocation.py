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
