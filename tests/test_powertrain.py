"""Powertrain physics: steady points by hand, energy closure, regeneration limits."""
from __future__ import annotations

import copy
import math
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.optimize import brentq

from gnt_kit.config_files import ConfigError, read_toml
from powertrain import PowertrainModel, load_powertrain, powertrain_from_dict
from powertrain import control
from powertrain.components import regeneration_floor_speed
from powertrain.config import PRESET_DIR


# The husky_24V constants written out for the hand calculations below (test_hand_constants_are_the_preset
# keeps them equal to the preset file): the calculations use these numbers, never the model's functions.
HUSKY = SimpleNamespace(
    kt=0.044, Ra=0.25, La=0.0002, Vb=0.8, Ib=0.5, Tc=0.008, bv=1.0e-5, wc=1.0, I_motor=20.0,     # [motor]
    G=78.71, eta_f=0.80, eta_b=0.75,                                                           # [gearbox]
    Ron=0.01, f_sw=20000.0, t_sw=2.0e-7, duty=0.95, I_chopper=25.0, Pq=1.5, tau_i=0.001,       # [chopper]
    ns=7, np=8, R0_cell=0.020, I_dis=40.0, I_ch=20.0, soc_max=0.95, taper=0.85, V_cell_min=3.0,  # [battery]
    V_cell_max=4.2,
    ocv_soc=(0.0, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0),
    ocv_V=(3.00, 3.30, 3.45, 3.55, 3.62, 3.68, 3.73, 3.80, 3.88, 3.97, 4.07, 4.18),
    aux=20.0)
HUSKY.R0 = HUSKY.ns * HUSKY.R0_cell / HUSKY.np          # pack series resistance 0.0175 ohm


def hand_friction(w_m, H=HUSKY):
    """Motor-shaft friction [N m] by hand: Coulomb (smooth sign) + viscous."""
    return H.Tc * math.tanh(w_m / H.wc) + H.bv * w_m


def hand_ocv(soc, H=HUSKY):
    """Pack open-circuit voltage [V] by hand: the cell table times the cells in series."""
    return H.ns * float(np.interp(soc, H.ocv_soc, H.ocv_V))


def hand_regen_torque(a, omega, H=HUSKY):
    """|wheel torque| [N m] of a generating current of magnitude a [A] at wheel speed omega: the wheel
    drives the motor, so the gearbox efficiency divides: G (kt a + friction) / eta_backward."""
    return H.G * (H.kt * a + hand_friction(H.G * abs(omega), H)) / H.eta_b


def hand_floor_current(omega, H=HUSKY):
    """Largest generating current [A] at wheel speed omega: (Ra + R_on) a + V_b tanh(a / I_b) = kt G |omega|."""
    emf = H.kt * H.G * abs(omega)
    return brentq(lambda a: (H.Ra + H.Ron) * a + H.Vb * math.tanh(a / H.Ib) - emf, 0.0, emf / (H.Ra + H.Ron),
                  xtol=1e-15, rtol=1e-15)


def hand_bus_power(i, omega, v_bus, H=HUSKY):
    """Power [W] both drives (same current i [A], same wheel speed) and the accessories draw from the bus:
    motor terminal power (Ra i + V_b tanh(i/I_b) + kt w_m) i, conduction R_on i^2, switching V |i| t_sw f_sw,
    quiescent, accessories."""
    w_m = H.G * omega
    motor = (H.Ra * i + H.Vb * math.tanh(i / H.Ib) + H.kt * w_m) * i
    return H.aux + 2 * H.Pq + 2 * (motor + H.Ron * i * i + v_bus * abs(i) * H.t_sw * H.f_sw)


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


def test_hand_constants_are_the_preset():
    """The numbers the hand calculations use are the husky_24V preset's (so they stay independent of the
    model's functions but cannot drift from the file)."""
    pt, H = load_powertrain("husky_24V"), HUSKY
    m, g, c, b = pt.motor, pt.gearbox, pt.chopper, pt.battery
    assert (m.kt_Nm_per_A, m.Ra_ohm, m.La_H, m.V_brush_V, m.I_brush_A, m.T_coulomb_Nm, m.b_viscous_Nm_s,
            m.w_coulomb_rad_s, m.I_max_A) == (H.kt, H.Ra, H.La, H.Vb, H.Ib, H.Tc, H.bv, H.wc, H.I_motor)
    assert (g.ratio, g.eta_forward, g.eta_backward) == (H.G, H.eta_f, H.eta_b)
    assert (c.R_on_ohm, c.f_sw_Hz, c.t_sw_s, c.duty_max, c.I_max_A, c.P_quiescent_W, c.tau_current_s) == (
        H.Ron, H.f_sw, H.t_sw, H.duty, H.I_chopper, H.Pq, H.tau_i)
    assert (b.cells_series, b.cells_parallel, b.R0_ohm, b.I_discharge_max_A, b.I_charge_max_A, b.soc_max,
            b.soc_taper_start, b.V_cell_min_V, b.V_cell_max_V) == (H.ns, H.np, H.R0_cell, H.I_dis, H.I_ch, H.soc_max,
                                                                   H.taper, H.V_cell_min, H.V_cell_max)
    assert tuple(b.ocv_soc) == H.ocv_soc and tuple(b.ocv_V) == H.ocv_V and pt.P_aux_W == H.aux
    assert b.soc_initial == 0.80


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
    """Drive efficiency wheel power / battery terminal power, by hand from the husky_24V constants (HUSKY)."""
    H = HUSKY
    m = model()
    omega, tau_w = 3.0, 20.0
    out = settle(m, (omega, omega), (tau_w, tau_w), t=0.1)
    w_m = H.G * omega                                          # 236.13 rad/s at the motor
    tau_m = tau_w / (H.G * H.eta_f)                            # the motor drives the wheel: eta_f divides
    i = (tau_m + hand_friction(w_m)) / H.kt                    # 7.454 A
    v_m = H.Ra * i + H.Vb * math.tanh(i / H.Ib) + H.kt * w_m   # 13.05 V at the motor terminals
    p_in = 2 * (v_m * i + H.Ron * i * i + out["V_batt"] * i * H.t_sw * H.f_sw + H.Pq)   # both drives
    assert i == pytest.approx(7.4542, abs=1e-4) and p_in == pytest.approx(200.36, abs=0.01)
    # measured: model against hand 1.3e-14 (current) and 6e-15 (power); 1e-9 leaves the integrator room
    # and still sees any term of p_in (the smallest, switching, is 0.4 % of it)
    assert out["i_r"] == pytest.approx(i, rel=1e-9) and out["i_l"] == pytest.approx(i, rel=1e-9)
    assert out["P_batt"] - H.aux == pytest.approx(p_in, rel=1e-9)
    eff = out["P_wheel"] / (out["P_batt"] - H.aux)              # the model's wheel and battery powers
    assert eff == pytest.approx(2 * tau_w * omega / p_in, rel=1e-9)      # ... against the hand calculation
    assert eff == pytest.approx(0.5989, abs=1e-4)             # gear 0.8 x motor 0.771 x chopper 0.971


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


def hand_overspeed(omega, soc, v1, v2, H=HUSKY):
    """Steady uncontrolled current above the no-load speed, by hand: the bridge is off and the freewheeling
    diodes put both motors on the battery terminals, V = Ra i + V_b tanh(i/I_b) + kt G omega, while the
    pack gives V = OCV(SOC) - v1 - v2 - R0 I with V I = P_aux + 2 P_q + 2 (R_on i^2 + V i + V |i| t_sw f_sw)
    (the model keeps charging the switching losses while the bridge is off, so they are in here too).
    Returns (i, V, I) [A, V, A]."""
    emf = hand_ocv(soc) - v1 - v2

    def terminal(i):
        return H.Ra * i + H.Vb * math.tanh(i / H.Ib) + H.kt * H.G * omega

    def balance(i):
        v = terminal(i)
        current = (emf - v) / H.R0
        return v * current - (H.aux + 2 * H.Pq + 2 * (H.Ron * i * i + v * i + v * abs(i) * H.t_sw * H.f_sw))

    # the physical root lies between no current and the current at which the terminals are at the EMF
    # (no pack current); the balance has a second, collapsed root beyond it
    at_emf = brentq(lambda i: terminal(i) - emf, -(H.kt * H.G * omega) / H.Ra, 0.0, xtol=1e-14, rtol=1e-15)
    i = brentq(balance, at_emf, 0.0, xtol=1e-14, rtol=1e-15)
    v = terminal(i)
    return i, v, (emf - v) / H.R0


@pytest.mark.parametrize("cmd", [20.0, 0.0])
def test_overspeed_regenerates_uncontrolled_and_is_flagged(cmd):
    """Above the no-load speed the back-EMF beats the battery: the diodes conduct, whatever was asked."""
    H = HUSKY
    m = model()
    out = settle(m, (10.0, 10.0), (cmd, cmd), t=0.1)
    assert out["cause_r"] == out["cause_l"] == control.OVERSPEED and out["regen_limited"]
    assert sum("overspeed" in msg for msg in m.messages) == 1
    i, v, current = hand_overspeed(10.0, m.x[4], m.x[2], m.x[3])   # the pack state the current follows
    # by hand: -21.27 A per motor, 28.51 V at the terminals, -41.25 A into the pack, -99.9 N m at each wheel
    assert (i, v, current) == pytest.approx((-21.273, 28.514, -41.251), abs=2e-3)
    tau = -H.G * (H.kt * -i + hand_friction(H.G * 10.0)) / H.eta_b      # back-driven: eta_b divides
    # measured: model against hand 2.8e-6 (the current lags the RC pairs that charge at 0.02 V/s by the
    # armature time constant); 3e-5 still sees R0 (13 % of the current), the switching losses (5e-4) or
    # the RC voltages (3e-4); a wrong sign of the current or of the back-EMF is far outside
    for name, expected in (("i_r", i), ("i_l", i), ("V_batt", v), ("I_batt", current), ("tau_r0", tau),
                           ("tau_l0", tau)):
        assert out[name] == pytest.approx(expected, rel=3e-5), name
    assert out["tau_brake_r0"] == out["tau_brake_l0"] == 0.0       # not a braking request: no friction brake


def test_regeneration_floor_speed():
    H = HUSKY
    pt = load_powertrain("husky_24V")
    floor = regeneration_floor_speed(pt.motor, pt.gearbox)            # V_b / (ke G) = 0.23 rad/s
    assert floor == pytest.approx(H.Vb / (H.kt * H.G), rel=1e-12) and floor == pytest.approx(0.23100, abs=1e-5)
    idle = settle(model(), (0.0, 0.0), (0.0, 0.0))["P_batt"]
    assert idle == pytest.approx(H.aux + 2 * H.Pq, rel=1e-12)          # nothing but accessories and gate drivers
    # below the floor: the most the back-EMF can push through armature, brushes and bridge, by hand
    w = 0.5 * floor
    a = hand_floor_current(w)                                          # 0.2275 A
    assert a == pytest.approx(0.22753, abs=1e-5)
    slow = settle(model(), (w, w), (-20.0, -20.0))
    assert slow["i_r"] == pytest.approx(-a, rel=1e-9) and slow["i_l"] == pytest.approx(-a, rel=1e-9)
    assert slow["tau_r0"] == pytest.approx(-hand_regen_torque(a, w), rel=1e-9)         # -1.900 N m
    assert slow["tau_brake_r0"] == pytest.approx(20.0 - hand_regen_torque(a, w), rel=1e-9)   # 18.10 N m
    # at that current the motor's terminal power (R_on a^2) only pays the bridge's conduction: the pack
    # gets nothing back and pays the switching losses on top of the idle load
    assert hand_bus_power(-a, w, slow["V_batt"]) == pytest.approx(idle + 2 * slow["V_batt"] * a * H.t_sw * H.f_sw,
                                                                  rel=1e-12)
    assert slow["P_batt"] == pytest.approx(hand_bus_power(-a, w, slow["V_batt"]), rel=1e-9)
    assert slow["P_batt"] - idle == pytest.approx(0.0506, abs=1e-4)   # 2 x 27.8 V x 0.228 A x 4e-3
    assert slow["cause_r"] == control.SPEED_FLOOR and slow["regen_limited"]
    # above it (4 x the floor) the full -20 N m regenerates: the current by hand is well below the floor's
    w = 4 * floor
    i = (-20.0 * H.eta_b / H.G + hand_friction(H.G * w)) / H.kt        # the wheel drives the motor: eta_b multiplies
    assert i == pytest.approx(-4.1329, abs=1e-4) and -i < hand_floor_current(w)   # the floor: 9.2 A
    fast = settle(model(), (w, w), (-20.0, -20.0))
    assert fast["i_r"] == pytest.approx(i, rel=1e-9) and fast["tau_r0"] == pytest.approx(-20.0, rel=1e-9)
    assert fast["tau_brake_r0"] == pytest.approx(0.0, abs=1e-9) and fast["cause_r"] == control.NONE
    assert fast["P_batt"] == pytest.approx(hand_bus_power(i, w, fast["V_batt"]), rel=1e-9)
    assert fast["P_batt"] < idle - 1.0                                # regeneration feeds the pack


def drive_cycle(m, h=0.01, direction=1.0, trace=None):
    """Accelerate, cruise with a turn, brake back to rest (speeds imposed, as a vehicle would return).

    Returns the outputs and the friction-brake energy sum((tau_brake_r0 |omega_r| + tau_brake_l0 |omega_l|) h)
    from the outputs of every step; ``trace`` (a list) receives every step's outputs with its speeds."""
    brake_energy = 0.0
    for k in range(900):
        t = k * h
        w = direction * (min(4.0, 2.0 * t) if t < 5 else max(0.0, 4.0 - 2.0 * (t - 5.0)))
        tau = (25.0, 22.0) if t < 2 else ((8.0, 6.0) if t < 5 else (-18.0, -18.0))
        omega = (w, 0.9 * w)
        m.step(h, omega, (direction * tau[0], direction * tau[1]))
        out = m.outputs()
        brake_energy += (out["tau_brake_r0"] * abs(omega[0]) + out["tau_brake_l0"] * abs(omega[1])) * h
        if trace is not None:
            trace.append(dict(out, omega=omega))
    return m.outputs(), brake_energy


LOSSES = ("P_loss_motor", "P_loss_chopper", "P_loss_gear", "P_loss_batt", "P_aux")
LOSS_INTEGRALS = ("E_loss_motor", "E_loss_chopper", "E_loss_gear", "E_loss_batt", "E_aux")
# measured |E_batt - sum of the parts| / E_batt of the drive cycle, per case (LSODA at rtol 1e-8, atol 1e-9)
CLOSURE_MEASURED = {("husky_24V", 1.0): 1.6e-10, ("husky_24V", -1.0): 2.3e-10,
                    ("husky_24V_map", 1.0): 1.0e-10, ("husky_24V_map", -1.0): 1.0e-10,
                    ("hauler_48V_LFP", 1.0): 3.9e-11, ("hauler_48V_LFP", -1.0): 5.6e-11,
                    ("lumped_chain", 1.0): 2.9e-15, ("lumped_chain", -1.0): 2.9e-15}   # no integration error
# gearbox efficiencies (forward, backward) and the lumped chain's, written out from the preset files
GEAR_ETA = {"husky_24V": (0.80, 0.75), "husky_24V_map": (0.80, 0.75), "hauler_48V_LFP": (0.95, 0.93)}
LUMPED_ETA = dict(battery=0.94, inverter=0.96, motor=0.88, transmission=0.90, regen=0.30)


def hand_gear_loss(tau_w, omega, eta_f, eta_b):
    """Gearbox loss [W] by hand from the wheel torque and speed: motoring, (1 - eta_f) of the motor shaft
    power P_wheel / eta_f; regenerating (the wheel drives the motor), (1 - eta_b) of the wheel power."""
    p_wheel = tau_w * omega
    if p_wheel >= 0.0:
        return (1.0 - eta_f) * p_wheel / eta_f
    return (1.0 - eta_b) * -p_wheel


@pytest.mark.parametrize("direction", [1.0, -1.0])
@pytest.mark.parametrize("preset", ["husky_24V", "husky_24V_map", "hauler_48V_LFP", "lumped_chain"])
def test_energy_closure(preset, direction):
    m = PowertrainModel(load_powertrain(preset))
    trace = []
    out, brake_energy = drive_cycle(m, direction=direction, trace=trace)
    # what regeneration lost to its limits is exactly what went to the friction brakes (from the outputs)
    lost = sum(v for k, v in out.items() if k.startswith("E_lost_"))
    assert lost == pytest.approx(brake_energy, rel=1e-9, abs=1e-9)
    parts = (out["E_wheel"], out["E_loss_motor"], out["E_loss_chopper"], out["E_loss_gear"], out["E_loss_batt"],
             out["E_aux"], out["E_stored"])
    closure = abs(out["E_batt"] - sum(parts)) / abs(out["E_batt"])
    assert closure <= 10 * CLOSURE_MEASURED[preset, direction], closure     # ~10x what was measured
    assert out["E_regen_batt"] > 0 and out["E_wheel"] > 0 and out["E_loss_motor"] > 0
    # every loss is >= 0 at every step and no loss integral ever decreases (measured smallest increment: 0 J,
    # while held at rest with no current)
    for name in LOSSES:
        assert min(step[name] for step in trace) >= 0.0, name
    for name in LOSS_INTEGRALS:
        assert min(b[name] - a[name] for a, b in zip(trace, trace[1:])) >= -1e-12, name
    # the losses by hand at every step, from the delivered wheel torques and speeds (not the model's law)
    if preset == "lumped_chain":
        check_lumped_losses(trace)
        return
    eta_f, eta_b = GEAR_ETA[preset]
    pt = m.pt
    assert (pt.gearbox.eta_forward, pt.gearbox.eta_backward) == (eta_f, eta_b)
    flows = {"motoring": 0, "regenerating": 0}
    for step in trace:
        hand = 0.0
        for tau_w, w in zip((step["tau_r0"], step["tau_l0"]), step["omega"]):
            hand += hand_gear_loss(tau_w, w, eta_f, eta_b)
            if abs(tau_w * w) > 1.0:
                flows["motoring" if tau_w * w > 0 else "regenerating"] += 1
        # measured: within 5e-15 of the gear loss at every step
        assert step["P_loss_gear"] == pytest.approx(hand, rel=1e-9, abs=1e-9)
    assert min(flows.values()) > 100, flows                   # both flow directions were checked


def check_lumped_losses(trace):
    """Eq. 2.8 / 3.1 by hand: motoring, the drive loses P_wheel (1 / (eta_inv eta_mot eta_tr) - 1) and the
    battery 1 / eta_bat - 1 of what it gives (the accessories' share too); braking, the drive loses
    (1 - eta_regen) of the wheel power and the battery nothing."""
    e = LUMPED_ETA
    pt = load_powertrain("lumped_chain")
    lp = pt.lumped
    assert (lp.eta_battery, lp.eta_inverter, lp.eta_motor, lp.eta_transmission, lp.eta_regen) == (
        e["battery"], e["inverter"], e["motor"], e["transmission"], e["regen"])
    chain = e["inverter"] * e["motor"] * e["transmission"]
    for step in trace:
        drive = bus = 0.0
        for tau_w, w in zip((step["tau_r0"], step["tau_l0"]), step["omega"]):
            p = tau_w * w
            if p >= 0.0:
                drive += p / chain - p
                bus += p / chain
            else:
                drive += (1.0 - e["regen"]) * -p
        battery = (bus + pt.P_aux_W) * (1.0 / e["battery"] - 1.0)
        assert step["P_loss_gear"] == 0.0 and step["P_loss_chopper"] == 0.0
        assert step["P_loss_motor"] == pytest.approx(drive, rel=1e-12, abs=1e-12)
        assert step["P_loss_batt"] == pytest.approx(battery, rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("preset", ["husky_24V", "husky_24V_map", "hauler_48V_LFP"])
def test_gear_loss_by_hand_in_both_flow_directions(preset):
    """Steady points from the requests alone: motoring 20 N m at 3 rad/s per wheel, the gearbox loses
    (1 - eta_forward) of the motor shaft power 20 x 3 / eta_forward; regenerating -16 N m at 3 rad/s, the
    wheel drives the motor and it loses (1 - eta_backward) of the wheel power 16 x 3."""
    eta_f, eta_b = GEAR_ETA[preset]
    motoring = settle(PowertrainModel(load_powertrain(preset)), (3.0, 3.0), (20.0, 20.0), t=0.1)
    regenerating = settle(PowertrainModel(load_powertrain(preset)), (3.0, 3.0), (-16.0, -16.0), t=0.1)
    assert motoring["tau_r0"] == pytest.approx(20.0, rel=2e-9)
    assert regenerating["tau_r0"] == pytest.approx(-16.0, rel=2e-9)
    expected = {"husky_24V": (30.0, 24.0), "husky_24V_map": (30.0, 24.0), "hauler_48V_LFP": (6.3158, 6.72)}[preset]
    assert 2 * (1 - eta_f) * 20.0 * 3.0 / eta_f == pytest.approx(expected[0], abs=1e-4)
    assert 2 * (1 - eta_b) * 16.0 * 3.0 == pytest.approx(expected[1], abs=1e-4)
    # measured: within 2.2e-10 (the wheel torque settled on the request to LSODA's tolerance); a swapped
    # efficiency, the loss taken of the wheel power when motoring or of the shaft power when regenerating
    # is off by >= 4 %
    assert motoring["P_loss_gear"] == pytest.approx(expected[0], rel=1e-5)
    assert regenerating["P_loss_gear"] == pytest.approx(expected[1], rel=1e-5)
    assert motoring["P_loss_gear"] == pytest.approx(2 * (1 - eta_f) * 20.0 * 3.0 / eta_f, rel=2e-9)
    assert regenerating["P_loss_gear"] == pytest.approx(2 * (1 - eta_b) * 16.0 * 3.0, rel=2e-9)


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
