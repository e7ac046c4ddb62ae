"""Powertrain limits one at a time: each regeneration limit (cause 1-5) with its own E_lost_<limit>, the
tightest of two limits, and the drive limits 12-15, each against a hand calculation from the husky_24V
constants (``HUSKY`` of test_powertrain.py, kept equal to the preset file there)."""
from __future__ import annotations

import math

import pytest
from scipy.optimize import brentq

from powertrain import PowertrainModel, control, load_powertrain, powertrain_from_dict
from test_powertrain import (HUSKY, hand_bus_power, hand_floor_current, hand_friction, hand_ocv, hand_regen_torque,
                             husky_raw, model)

H = HUSKY
LIMITS = tuple(control.REGEN_LIMITS.values())     # speed_floor, motor_current, chopper_current, charge_limit, ...
FLOOR = H.Vb / (H.kt * H.G)                       # regeneration floor speed at the wheel, 0.2310 rad/s


def husky(**changes):
    """husky_24V with some constants changed: changes are ``section__key=value`` or top-level ``key=value``."""
    raw = husky_raw()
    for name, value in changes.items():
        section, _, key = name.rpartition("__")
        (raw[section] if section else raw)[key] = value
    return PowertrainModel(powertrain_from_dict(raw))


def run(m, omega, tau, steps, h=0.01):
    """Step with constant speeds and requests: every step's outputs, and the friction-brake work so far
    sum((tau_brake_r0 |omega_r| + tau_brake_l0 |omega_l|) h), from the outputs."""
    rows, work, total = [], [], 0.0
    for _ in range(steps):
        m.step(h, omega, tau)
        out = m.outputs()
        total += (out["tau_brake_r0"] * abs(omega[0]) + out["tau_brake_l0"] * abs(omega[1])) * h
        rows.append(out)
        work.append(total)
    return rows, work


def assert_only_this_limit(rows, work, limit, cause, wheels=("r", "l")):
    """Every step: the cause code on the braking wheels, E_lost_<limit> equal to the friction-brake work so
    far and growing, every other E_lost_* exactly 0."""
    previous = 0.0
    for k, (out, done) in enumerate(zip(rows, work)):
        for side in wheels:
            assert out[f"cause_{side}"] == cause, (k, side, out[f"cause_{side}"])
        assert out["regen_limited"], k
        lost = out[f"E_lost_{limit}"]
        # measured: equal to the last bit (the same torques, summed per step); 1e-12 is still exact
        assert lost == pytest.approx(done, rel=1e-12), k
        assert lost > previous, k
        previous = lost
        for other in LIMITS:
            if other != limit:
                assert out[f"E_lost_{other}"] == 0.0, (k, other)


def hand_charge_current(accept, omega, emf):
    """Generating current [A] of each of two drives at wheel speed omega that puts exactly ``accept`` [A]
    into a pack of EMF ``emf`` [V]: the bus power then is -accept (emf + R0 accept)."""
    v = emf + H.R0 * accept
    return brentq(lambda a: hand_bus_power(-a, omega, v) + v * accept, 0.0, 30.0, xtol=1e-14, rtol=1e-15)


# ------------------------------------------------------------------------------ regeneration limits
def test_speed_floor_alone():
    """Below the floor speed the back-EMF can only push the floor current: the rest goes to the brakes."""
    w = 0.5 * FLOOR
    m = model()
    rows, work = run(m, (w, w), (-20.0, -20.0), 10)
    assert_only_this_limit(rows, work, "speed_floor", control.SPEED_FLOOR)
    a = hand_floor_current(w)                                    # 0.2275 A
    brake = 20.0 - hand_regen_torque(a, w)                       # 18.10 N m of the 20 asked
    assert brake == pytest.approx(18.100, abs=1e-3)
    out = rows[-1]
    assert out["tau_brake_r0"] == pytest.approx(brake, rel=1e-9)
    assert out["tau_brake_l0"] == pytest.approx(brake, rel=1e-9)
    assert out["i_r"] == pytest.approx(-a, rel=1e-9)
    # E_lost by hand: both wheels, 10 steps of 10 ms
    assert out["E_lost_speed_floor"] == pytest.approx(2 * brake * w * 0.1, rel=1e-9)


def test_motor_current_alone():
    """-110 N m at 3 rad/s asks 23.6 A: the motor's 20 A binds (the chopper's 25 A and the floor's 36.9 A
    do not); the left wheel asks nothing and is not braking."""
    m = model()
    rows, work = run(m, (3.0, 3.0), (-110.0, 0.0), 10)
    assert_only_this_limit(rows, work, "motor_current", control.MOTOR_CURRENT, wheels=("r",))
    request = (110.0 * H.eta_b / H.G - hand_friction(H.G * 3.0)) / H.kt
    assert request == pytest.approx(23.586, abs=1e-3) and hand_floor_current(3.0) > H.I_chopper > request
    out = rows[-1]
    assert out["cause_l"] == control.NONE and out["tau_brake_l0"] == 0.0
    assert out["i_r"] == pytest.approx(-H.I_motor, rel=1e-9)
    assert out["tau_r0"] == pytest.approx(-hand_regen_torque(H.I_motor, 3.0), rel=1e-9)        # -93.44 N m
    assert out["tau_brake_r0"] == pytest.approx(110.0 - hand_regen_torque(H.I_motor, 3.0), rel=1e-9)
    assert out["tau_brake_r0"] == pytest.approx(16.560, abs=1e-3)
    # E_lost by hand: one wheel, 10 steps of 10 ms
    assert out["E_lost_motor_current"] == pytest.approx((110.0 - hand_regen_torque(H.I_motor, 3.0)) * 3.0 * 0.1,
                                                        rel=1e-9)


def test_chopper_current_alone():
    """A 15 A chopper (below the motor's 20 A): -75 N m at 3 rad/s asks 16.0 A, only the chopper binds."""
    m = husky(chopper__I_max_A=15.0)
    rows, work = run(m, (3.0, 3.0), (-75.0, 0.0), 10)
    assert_only_this_limit(rows, work, "chopper_current", control.CHOPPER_CURRENT, wheels=("r",))
    request = (75.0 * H.eta_b / H.G - hand_friction(H.G * 3.0)) / H.kt
    assert 15.0 < request < H.I_motor and request == pytest.approx(16.007, abs=1e-3)
    out = rows[-1]
    assert out["i_r"] == pytest.approx(-15.0, rel=1e-9)
    assert out["tau_r0"] == pytest.approx(-hand_regen_torque(15.0, 3.0), rel=1e-9)           # -70.35 N m
    assert out["tau_brake_r0"] == pytest.approx(75.0 - hand_regen_torque(15.0, 3.0), rel=1e-9)
    assert out["tau_brake_r0"] == pytest.approx(4.648, abs=1e-3)
    assert out["E_lost_chopper_current"] == pytest.approx((75.0 - hand_regen_torque(15.0, 3.0)) * 3.0 * 0.1, rel=1e-9)


def test_charge_acceptance_alone():
    """At SOC 0.9 (in the taper) the pack takes 20 A x (0.95 - 0.9) / 0.1 = 10 A: -80 N m at 5 rad/s on
    both wheels (17 A per motor, ~30 A into the pack) is scaled down until the pack current is -10 A."""
    m = model(soc_initial=0.9)
    rows, work = run(m, (5.0, 5.0), (-80.0, -80.0), 10)
    assert_only_this_limit(rows, work, "charge_limit", control.CHARGE_LIMIT)
    accept = H.I_ch * (H.soc_max - 0.9) / (H.soc_max - H.taper)
    assert accept == pytest.approx(10.0, rel=1e-12)
    assert (H.ns * H.V_cell_max - hand_ocv(0.9)) / H.R0 > 5 * accept    # the voltage ceiling (52 A) does not bind
    a = hand_charge_current(accept, 5.0, hand_ocv(0.9))          # the first step starts at rest: EMF = OCV
    assert a == pytest.approx(11.557, abs=1e-3)
    first = rows[0]
    # measured: 1.9e-10 (the current settled within the first 10 ms)
    assert first["i_r"] == pytest.approx(-a, rel=2e-9)
    assert first["tau_r0"] == pytest.approx(-hand_regen_torque(a, 5.0), rel=2e-9)
    assert first["tau_brake_r0"] == pytest.approx(80.0 - hand_regen_torque(a, 5.0), rel=2e-9)       # 25.40 N m
    assert first["I_batt"] == pytest.approx(-accept, rel=2e-5)    # measured 1.9e-6: at the end of the step
    last = rows[-1]                        # the acceptance follows the SOC (decided at the start of the step)
    assert last["I_batt"] == pytest.approx(-H.I_ch * (H.soc_max - last["SOC"]) / (H.soc_max - H.taper), rel=3e-4)


def test_soc_ceiling_alone():
    """At the SOC ceiling nothing is regenerated: the brakes take the request less the drive's own drag.
    No accessories or gate drivers here, so that the pack stays exactly at the ceiling (with them it drains
    below it and the charge taper, cause 4, takes over: test_limit_is_logged_as_a_warning_once)."""
    m = husky(battery__soc_initial=0.95, P_aux_W=0.0, chopper__P_quiescent_W=0.0)
    rows, work = run(m, (3.0, 3.0), (-15.0, -15.0), 10)
    assert_only_this_limit(rows, work, "soc_ceiling", control.SOC_CEILING)
    drag = H.G * hand_friction(H.G * 3.0) / H.eta_b              # back-driven friction, 1.087 N m
    assert drag == pytest.approx(1.0874, abs=1e-4)
    out = rows[-1]
    assert out["SOC"] == 0.95 and out["I_batt"] == 0.0 and out["i_r"] == 0.0
    assert out["tau_r0"] == pytest.approx(-drag, rel=1e-12)
    assert out["tau_brake_r0"] == pytest.approx(15.0 - drag, rel=1e-12)
    assert out["E_lost_soc_ceiling"] == pytest.approx(2 * (15.0 - drag) * 3.0 * 0.1, rel=1e-12)


# ---------------------------------------------------------------------------- the tightest limit wins
@pytest.mark.parametrize("case", ["motor_under_chopper", "chopper_under_motor", "floor_under_motor",
                                  "charge_under_motor"])
def test_tightest_limit_wins(case):
    """Two limits bind at once: the current bounds are applied in order (floor, motor, chopper) and each
    cut sets the code, so the last cut, the smallest bound, is the code; the battery's scaling comes after
    and is tighter whenever it cuts. The reduction is attributed limit by limit (the request down to the
    first bound to the first limit, on to the next bound to the next) and the brake torque is the tighter
    limit's."""
    h = 0.01
    if case == "motor_under_chopper":       # 28.1 A asked: beyond the motor's 20 A and the chopper's 25 A
        m, w, cmd, cause = model(), 3.0, -130.0, control.MOTOR_CURRENT
        current, bounds = H.I_motor, (H.I_motor, H.I_chopper)
        lost = {"motor_current": 130.0 - hand_regen_torque(current, w)}
    elif case == "chopper_under_motor":     # 23.6 A asked: beyond a 15 A chopper and the motor's 20 A
        m, w, cmd, cause = husky(chopper__I_max_A=15.0), 3.0, -110.0, control.CHOPPER_CURRENT
        current, bounds = 15.0, (H.I_motor, 15.0)
        lost = {"motor_current": 110.0 - hand_regen_torque(H.I_motor, w),
                "chopper_current": hand_regen_torque(H.I_motor, w) - hand_regen_torque(current, w)}
    elif case == "floor_under_motor":       # 1 rad/s: the floor (10.2 A) is tighter than the motor's 20 A
        m, w, cmd, cause = model(), 1.0, -110.0, control.SPEED_FLOOR
        current = hand_floor_current(w)
        bounds = (current, H.I_motor)
        assert current == pytest.approx(10.243, abs=1e-3)
        lost = {"speed_floor": 110.0 - hand_regen_torque(current, w)}
    else:                                   # SOC 0.9: 10 A into the pack is less than two motors at 20 A
        m, w, cmd, cause = model(soc_initial=0.9), 5.0, -130.0, control.CHARGE_LIMIT
        current = hand_charge_current(10.0, w, hand_ocv(0.9))
        bounds = (H.I_motor,)
        assert current == pytest.approx(11.557, abs=1e-3)
        lost = {"motor_current": 130.0 - hand_regen_torque(H.I_motor, w),
                "charge_limit": hand_regen_torque(H.I_motor, w) - hand_regen_torque(current, w)}
    both = case == "charge_under_motor"
    rows, work = run(m, (w, w), (cmd, cmd if both else 0.0), 1)
    out, wheels = rows[0], (2 if both else 1)
    request = (-cmd * H.eta_b / H.G - hand_friction(H.G * w)) / H.kt
    assert request > max(bounds) and current <= min(bounds)     # both limits bind, the code's is the tighter
    assert out["cause_r"] == cause and out["regen_limited"]
    assert out["i_r"] == pytest.approx(-current, rel=3e-9)       # measured <= 2.6e-10 after one step from rest
    assert out["tau_r0"] == pytest.approx(-hand_regen_torque(current, w), rel=3e-9)
    assert out["tau_brake_r0"] == pytest.approx(-cmd - hand_regen_torque(current, w), rel=3e-9)
    for limit in LIMITS:                                         # each limit's share by hand (measured 6e-15)
        expected = wheels * lost.get(limit, 0.0) * w * h
        assert out[f"E_lost_{limit}"] == pytest.approx(expected, rel=1e-11, abs=1e-15), limit
    assert sum(out[f"E_lost_{limit}"] for limit in LIMITS) == pytest.approx(work[0], rel=1e-12)


# ------------------------------------------------------------------------------------- drive limits
def test_drive_chopper_current_code_12():
    """A 15 A chopper under the motor's 20 A: a 500 N m request at 2 rad/s is cut to 15 A (code 12)."""
    m = husky(chopper__I_max_A=15.0)
    out = run(m, (2.0, 2.0), (500.0, 500.0), 1)[0][0]
    assert out["torque_limited"] and out["cause_r"] == out["cause_l"] == control.DRIVE_CHOPPER_CURRENT
    tau = H.G * H.eta_f * (H.kt * 15.0 - hand_friction(H.G * 2.0))   # the motor drives: eta_f multiplies
    assert tau == pytest.approx(40.956, abs=1e-3)
    assert out["i_r"] == pytest.approx(15.0, rel=1e-9)          # measured 2e-10 after one step from rest
    assert out["tau_r0"] == pytest.approx(tau, rel=1e-9) and out["tau_l0"] == pytest.approx(tau, rel=1e-9)
    assert out["tau_brake_r0"] == 0.0


def test_drive_voltage_code_13_delivers_the_duty_limit():
    """Near the no-load speed (6.5 rad/s) 40 N m is beyond the duty range: the motor gets duty_max x the
    loaded bus voltage, i = (0.95 V - V_b tanh(i/I_b) - kt G w) / Ra, with the pack V = EMF - R0 I and
    V I = P_aux + 2 P_q + 2 (R_on i^2 + 0.95 V i + V i t_sw f_sw) (code 13)."""
    m = model()
    rows, _ = run(m, (6.5, 6.5), (40.0, 40.0), 5)
    out = rows[-1]
    assert out["torque_limited"] and out["cause_r"] == control.DRIVE_VOLTAGE
    emf = hand_ocv(m.x[4]) - m.x[2] - m.x[3]
    w_m = H.G * 6.5

    def current(v):
        return brentq(lambda i: H.Ra * i + H.Vb * math.tanh(i / H.Ib) + H.kt * w_m - H.duty * v, 0.0, 100.0,
                      xtol=1e-14, rtol=1e-15)

    def balance(v):
        i = current(v)
        drawn = H.aux + 2 * H.Pq + 2 * (H.Ron * i * i + H.duty * v * i + v * i * H.t_sw * H.f_sw)
        return v * (emf - v) / H.R0 - drawn

    v = brentq(balance, 0.9 * emf, emf - 1e-9, xtol=1e-13, rtol=1e-15)
    i = current(v)
    tau = H.G * H.eta_f * (H.kt * i - hand_friction(w_m))
    assert (i, v, tau) == pytest.approx((10.910, 27.409, 29.400), abs=1e-3)
    # measured: 2.7e-6 (the current lags the RC pairs that charge at 0.01 V/s by the armature time
    # constant); a bus at the EMF instead of the loaded voltage moves the current by 2 %
    assert out["i_r"] == pytest.approx(i, rel=3e-5) and out["V_batt"] == pytest.approx(v, rel=3e-5)
    assert out["tau_r0"] == pytest.approx(tau, rel=3e-5)


def test_drive_discharge_limit_code_14():
    """A 5 A discharge limit: 20 N m on both wheels at 3 rad/s needs ~8 A from the pack; the drive currents
    are scaled until the pack gives 5 A at V = EMF - R0 x 5 A (code 14)."""
    m = model(I_discharge_max_A=5.0)
    out = run(m, (3.0, 3.0), (20.0, 20.0), 1)[0][0]
    assert out["torque_limited"] and out["cause_r"] == out["cause_l"] == control.DISCHARGE_LIMIT
    emf = hand_ocv(0.8)                                          # the step starts at rest: 7 x 3.97 V
    v = emf - H.R0 * 5.0
    i = brentq(lambda i: hand_bus_power(i, 3.0, v) - v * 5.0, 0.0, 20.0, xtol=1e-14, rtol=1e-15)
    tau = H.G * H.eta_f * (H.kt * i - hand_friction(H.G * 3.0))
    assert (i, tau) == pytest.approx((4.6199, 12.147), abs=1e-3)
    assert hand_bus_power((20.0 / (H.G * H.eta_f) + hand_friction(H.G * 3.0)) / H.kt, 3.0, v) / v > 7.9   # 7.95 A asked
    # measured: 1.7e-10 (the current settled within the step from rest)
    assert out["i_r"] == pytest.approx(i, rel=2e-9) and out["tau_r0"] == pytest.approx(tau, rel=2e-9)
    assert out["I_batt"] == pytest.approx(5.0, rel=1e-5)          # measured 1e-6: at the end of the step


def test_drive_voltage_floor_code_15():
    """A pack of 0.3 ohm cells (0.2625 ohm) and a 100 A fuse: 54 N m on both wheels at 3 rad/s would pull
    the terminals below 7 x 3.0 V; the currents are scaled until V = 21 V, I = (EMF - 21 V) / R0 (code 15)."""
    m = model(R0_ohm=0.3, I_discharge_max_A=100.0)
    out = run(m, (3.0, 3.0), (54.0, 54.0), 1)[0][0]
    assert out["torque_limited"] and out["cause_r"] == out["cause_l"] == control.VOLTAGE_FLOOR
    r0 = H.ns * 0.3 / H.np
    v = H.ns * H.V_cell_min
    current = (hand_ocv(0.8) - v) / r0
    i = brentq(lambda i: hand_bus_power(i, 3.0, v) - v * current, 0.0, 20.0, xtol=1e-14, rtol=1e-15)
    tau = H.G * H.eta_f * (H.kt * i - hand_friction(H.G * 3.0))
    assert (current, i, tau) == pytest.approx((25.867, 16.666, 45.522), abs=1e-3)
    # measured: 1.8e-10; at the end of the step (the RC pairs moved) V 2e-4 V low, I 1e-5 high
    assert out["i_r"] == pytest.approx(i, rel=2e-9) and out["tau_r0"] == pytest.approx(tau, rel=2e-9)
    assert out["V_batt"] == pytest.approx(v, abs=2e-3) and out["I_batt"] == pytest.approx(current, rel=1e-4)


# ------------------------------------------------------- found by these tests and fixed
@pytest.mark.parametrize("preset, w", [("husky_24V", 0.003), ("husky_24V", 0.007), ("husky_24V_map", 0.005)])
def test_held_wheel_brake_work_is_attributed(preset, w):
    m = PowertrainModel(load_powertrain(preset))
    rows, work = run(m, (w, w), (-20.0, -20.0), 10)
    out = rows[-1]
    assert out["cause_r"] == control.SPEED_FLOOR and out["tau_brake_r0"] > 19.0
    assert work[-1] == pytest.approx(2 * out["tau_brake_r0"] * w * 0.1, rel=1e-9)   # 0.0119 J at 0.003 rad/s
    assert sum(out[f"E_lost_{limit}"] for limit in LIMITS) == pytest.approx(work[-1], rel=1e-9)


def test_voltage_floor_tighter_than_discharge_limit_is_the_code():
    m = model(R0_ohm=0.3, I_discharge_max_A=30.0)
    out = run(m, (3.0, 3.0), (54.0, 54.0), 1)[0][0]
    assert out["torque_limited"]
    assert out["V_batt"] == pytest.approx(H.ns * H.V_cell_min, abs=1e-3)     # the voltage floor binds
    assert out["I_batt"] == pytest.approx(25.867, abs=1e-2) and out["I_batt"] < 30.0 - 4.0
    assert out["cause_r"] == control.VOLTAGE_FLOOR


def test_map_mode_voltage_floor_code_15():
    from gnt_kit.config_files import read_toml
    from powertrain.config import PRESET_DIR

    raw = read_toml(PRESET_DIR / "husky_24V_map.toml", "powertrain")
    raw["battery"].update(R0_ohm=0.3, I_discharge_max_A=100.0)
    m = PowertrainModel(powertrain_from_dict(raw))
    out = run(m, (3.0, 3.0), (54.0, 54.0), 1)[0][0]
    assert out["torque_limited"] and out["tau_r0"] < 50.0
    assert out["V_batt"] == pytest.approx(H.ns * H.V_cell_min, abs=1e-3) and out["I_batt"] < 30.0
    assert out["cause_r"] == control.VOLTAGE_FLOOR


def test_drive_short_of_the_request_is_flagged():
    m = model()
    rows, _ = run(m, (6.5, 6.5), (32.0, 32.0), 5)
    out = rows[-1]
    assert out["tau_r0"] == pytest.approx(29.400, abs=1e-3)    # the duty limit on the loaded bus (code 13 test)
    assert out["torque_limited"] and out["cause_r"] == control.DRIVE_VOLTAGE
