"""Powertrain physics: steady points by hand, energy closure, regeneration limits."""
from __future__ import annotations

import copy
import math

import pytest

from gnt_fmu.validation import ConfigError, read_toml
from powertrain import PowertrainModel, load_powertrain, powertrain_from_dict
from powertrain import control
from powertrain.components import regeneration_floor_speed
from powertrain.config import PRESET_DIR


def husky_raw():
    return read_toml(PRESET_DIR / "husky_24V.toml", "powertrain")


def model(raw=None, **battery):
    raw = copy.deepcopy(raw or husky_raw())
    raw["battery"].update(battery)
    return PowertrainModel(powertrain_from_dict(raw))


def settle(m, omega, tau, t=0.05, h=0.01):
    for _ in range(int(round(t / h))):
        m.step(h, omega, tau)
    return m.outputs()


def test_stall_torque_and_current():
    m = model()
    out = settle(m, (0.0, 0.0), (500.0, 500.0))            # far above what the drive can give
    pt = m.pt
    stall = pt.gearbox.ratio * pt.gearbox.eta_forward * pt.motor.kt_Nm_per_A * pt.motor.I_max_A
    assert out["i_r"] == pytest.approx(pt.motor.I_max_A, rel=1e-6)
    assert out["tau_r0"] == pytest.approx(stall, rel=1e-6)             # 20 A x 0.044 x 78.71 x 0.8 = 55.4 N m
    assert stall == pytest.approx(55.41, abs=0.01)
    assert out["cause_r"] == control.DRIVE_MOTOR_CURRENT and out["torque_limited"]


def test_no_load_speed_from_duty_limit():
    """Wheel speed where the duty-limited voltage only just balances back-EMF and drops."""
    m = model()
    pt = m.pt
    mo, g = pt.motor, pt.gearbox
    emf = m.drive.pack.ocv(pt.battery.soc_initial)
    w_nl = (pt.chopper.duty_max * emf - mo.V_brush_V) / (mo.kt_Nm_per_A * g.ratio)   # ~6.3 rad/s at the wheel
    below = settle(model(), (0.9 * w_nl, 0.9 * w_nl), (50.0, 50.0), t=0.1)
    above = settle(model(), (1.02 * w_nl, 1.02 * w_nl), (50.0, 50.0), t=0.1)
    assert below["tau_r0"] > 1.0 and below["cause_r"] == control.DRIVE_VOLTAGE
    w_m = 1.02 * w_nl * g.ratio                                # above no-load speed the bridge is off:
    drag = g.ratio * (mo.T_coulomb_Nm * math.tanh(w_m / mo.w_coulomb_rad_s) + mo.b_viscous_Nm_s * w_m) / g.eta_backward
    assert above["tau_r0"] == pytest.approx(-drag, rel=1e-3)   # only the drive's friction drag is left
    assert above["cause_r"] == control.OVERSPEED
    assert w_nl == pytest.approx(7.39, abs=0.01)              # 1.22 m/s with r = 0.165 m


def test_efficiency_at_a_torque_and_speed():
    """Drive efficiency wheel power / battery terminal power, by hand from the constants."""
    m = model()
    pt = m.pt
    mo, g, c = pt.motor, pt.gearbox, pt.chopper
    omega, tau_w = 3.0, 20.0
    out = settle(m, (omega, omega), (tau_w, tau_w), t=0.1)
    w_m = g.ratio * omega
    tau_m = tau_w / (g.ratio * g.eta_forward)
    i = (tau_m + mo.T_coulomb_Nm * math.tanh(w_m / mo.w_coulomb_rad_s) + mo.b_viscous_Nm_s * w_m) / mo.kt_Nm_per_A
    v_m = mo.Ra_ohm * i + mo.V_brush_V * math.tanh(i / mo.I_brush_A) + mo.kt_Nm_per_A * w_m
    p_in = 2 * (v_m * i + c.R_on_ohm * i * i + out["V_batt"] * i * c.t_sw_s * c.f_sw_Hz + c.P_quiescent_W)
    assert out["i_r"] == pytest.approx(i, rel=1e-6)
    assert out["P_batt"] - pt.P_aux_W == pytest.approx(p_in, rel=1e-6)
    eff = out["P_wheel"] / p_in
    assert eff == pytest.approx(2 * tau_w * omega / p_in, rel=1e-9)
    assert 0.5 < eff < 0.8                                    # gear 0.8 x motor x chopper


@pytest.mark.parametrize("omega, cmd", [(3.0, 20.0), (-3.0, -20.0), (3.0, -20.0), (-3.0, 20.0)])
def test_four_quadrant_currents_by_hand(omega, cmd):
    """Motoring forward/backward and braking forward/backward: the gearbox efficiency
    divides when the motor drives the wheel and multiplies when the wheel drives the motor."""
    m = model()
    pt = m.pt
    mo, g = pt.motor, pt.gearbox
    out = settle(m, (omega, omega), (cmd, cmd), t=0.1)
    w_m = g.ratio * omega
    motoring = cmd * omega > 0
    tau_m = cmd / (g.ratio * g.eta_forward) if motoring else cmd * g.eta_backward / g.ratio
    friction = mo.T_coulomb_Nm * math.tanh(w_m / mo.w_coulomb_rad_s) + mo.b_viscous_Nm_s * w_m
    i = (tau_m + friction) / mo.kt_Nm_per_A
    assert out["i_r"] == pytest.approx(i, rel=1e-6)          # 7.454 A driving, 4.096 A braking
    assert out["tau_r0"] == pytest.approx(cmd, rel=1e-6)
    assert abs(out["i_r"]) == pytest.approx(7.454 if motoring else 4.096, abs=0.001)
    assert (out["P_batt"] > pt.P_aux_W) == motoring            # braking recharges


def test_overspeed_regenerates_uncontrolled_and_is_flagged():
    """Above the no-load speed the back-EMF beats the battery: the diodes conduct."""
    m = model()
    out = settle(m, (10.0, 10.0), (20.0, 20.0), t=0.1)
    assert out["cause_r"] == control.OVERSPEED and out["regen_limited"]
    assert out["tau_r0"] < -50 and out["I_batt"] < -20          # brakes and charges although +20 was asked
    assert sum("overspeed" in msg for msg in m.messages) == 1


def test_regeneration_floor_speed():
    pt = load_powertrain("husky_24V")
    floor = regeneration_floor_speed(pt.motor, pt.gearbox)            # V_b / (ke G) = 0.23 rad/s
    assert floor == pytest.approx(0.8 / (0.044 * 78.71), rel=1e-12)
    idle = settle(model(), (0.0, 0.0), (0.0, 0.0))["P_batt"]
    slow = settle(model(), (0.5 * floor, 0.5 * floor), (-20.0, -20.0))
    fast = settle(model(), (4 * floor, 4 * floor), (-20.0, -20.0))
    chopper = load_powertrain("husky_24V").chopper
    # below the floor nothing reaches the battery: it only pays the bridge's conduction losses
    bridge = 2 * (chopper.R_on_ohm * slow["i_r"] ** 2 + slow["V_batt"] * abs(slow["i_r"]) * chopper.t_sw_s * chopper.f_sw_Hz)
    assert slow["P_batt"] - idle == pytest.approx(bridge, rel=0.05)   # the bridge losses, nothing recovered
    assert fast["P_batt"] < idle - 1.0                         # above it, regeneration feeds the pack
    assert slow["cause_r"] == control.SPEED_FLOOR and slow["tau_brake_r0"] > 15.0
    assert slow["regen_limited"]


def drive_cycle(m, h=0.01, direction=1.0):
    """Accelerate, cruise with a turn, brake back to rest (speeds imposed, as a vehicle would return).

    Returns the outputs and the friction-brake energy sum(tau_brake |omega| h)."""
    brake_energy = 0.0
    for k in range(900):
        t = k * h
        w = direction * (min(4.0, 2.0 * t) if t < 5 else max(0.0, 4.0 - 2.0 * (t - 5.0)))
        tau = (25.0, 22.0) if t < 2 else ((8.0, 6.0) if t < 5 else (-18.0, -18.0))
        m.step(h, (w, 0.9 * w), (direction * tau[0], direction * tau[1]))
        brake_energy += sum(b * abs(o) for b, o in zip(m.plan.tau_brake, (w, 0.9 * w))) * h
    return m.outputs(), brake_energy


@pytest.mark.parametrize("direction", [1.0, -1.0])
@pytest.mark.parametrize("preset", ["husky_24V", "husky_24V_map", "hauler_48V_LFP", "lumped_chain"])
def test_energy_closure(preset, direction):
    m = PowertrainModel(load_powertrain(preset))
    out, brake_energy = drive_cycle(m, direction=direction)
    # what regeneration lost to its limits is exactly what went to the friction brakes
    lost = sum(v for k, v in out.items() if k.startswith("E_lost_"))
    assert lost == pytest.approx(brake_energy, rel=1e-9, abs=1e-9)
    parts = (out["E_wheel"], out["E_loss_motor"], out["E_loss_chopper"], out["E_loss_gear"], out["E_loss_batt"],
             out["E_aux"], out["E_stored"])
    assert out["E_batt"] == pytest.approx(sum(parts), rel=1e-4)
    assert out["E_regen_batt"] > 0 and out["E_wheel"] > 0 and min(parts[1:6]) >= 0
    assert out["E_loss_motor"] > 0


def test_soc_ceiling_sends_braking_to_friction_brakes():
    m = model(soc_initial=0.95)
    out = settle(m, (3.0, 3.0), (-15.0, -15.0), t=0.01)
    assert out["cause_r"] == control.SOC_CEILING and out["regen_limited"]
    assert out["tau_brake_r0"] == pytest.approx(15.0 - abs(out["tau_r0"]), abs=1e-9)
    assert abs(out["tau_r0"]) < 1.2                            # only the drive's own friction drag (~1.1 N m)
    assert out["I_batt"] > 0                                   # nothing flows into the pack
    assert m.e_lost["soc_ceiling"] > 0


def test_nearly_empty_pack_cuts_torque_and_flags_once():
    m = model(soc_initial=0.1)
    out = settle(m, (2.0, 2.0), (20.0, 20.0), t=0.2)
    assert out["torque_limited"] and out["cause_r"] == control.SOC_FLOOR
    assert abs(out["i_r"]) < 1e-3                              # no drive current: only friction drag is left
    mo, g = m.pt.motor, m.pt.gearbox
    w_m = g.ratio * 2.0
    drag = g.ratio * (mo.T_coulomb_Nm * math.tanh(w_m / mo.w_coulomb_rad_s) + mo.b_viscous_Nm_s * w_m) / g.eta_backward
    assert out["tau_r0"] == pytest.approx(-drag, rel=1e-3)     # back-driven: 1.087 N m
    assert sum("SOC floor" in msg for msg in m.messages) == 1   # logged once per episode


def test_charge_limit_caps_regenerated_current():
    m = model(soc_initial=0.9)                                 # in the taper: limit 20 A x (0.95-0.9)/0.1 = 10 A
    out = settle(m, (5.0, 5.0), (-80.0, -80.0), t=0.1)        # ~17 A per motor, ~30 A into the pack
    expected = 20.0 * (0.95 - out["SOC"]) / (0.95 - 0.85)
    assert out["I_batt"] == pytest.approx(-expected, rel=2e-3)
    assert out["cause_r"] == control.CHARGE_LIMIT
    assert m.e_lost["charge_limit"] > 0 and out["tau_brake_r0"] > 0


def test_validation_messages():
    raw = husky_raw()
    raw["motor"]["Ra_ohm"] = -0.1
    raw["gearbox"]["eta_forward"] = 1.2
    raw["battery"]["soc_initial"] = 0.99
    raw["mode"] = "turbo"
    with pytest.raises(ConfigError) as info:
        powertrain_from_dict(raw)
    problems = info.value.problems
    assert "motor.Ra_ohm = -0.1: must be > 0" in problems
    assert "gearbox.eta_forward = 1.2: must be <= 1" in problems
    assert "battery.soc_initial = 0.99: must lie in [soc_min, soc_max] = [0.1, 0.95]" in problems
    assert "mode = 'turbo': must be one of physical, map, lumped" in problems
