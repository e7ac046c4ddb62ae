"""Chapter-6 behaviours of the dissertation, as numbers (notes: read its claims as qualitative)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from gnt_fmu.model import GNTModel
from gnt_fmu.simulation import simulate

from conftest import make_vehicle

R = 0.095
MV = 16.0 + 2 * 0.5 + 2 * 0.0023 / R ** 2        # forward inertia of one Table 6.1 segment [kg]
WEIGHT = (16.0 + 2 * 0.5) * 9.81                   # weight of one segment [N]
SLOPE = math.tan(math.radians(1.0))


def test_speed_after_25s_falls_as_trailers_are_added():
    """Section 6.2: 0.1 N m on both wheels for 25 s, G1T..G3T (flat, no losses)."""
    speeds = []
    for n in (1, 2, 3):
        res = simulate(make_vehicle(n), 0.1, 0.1, t_end=25.0, dt_out=0.5)
        v_exact = (2 * 0.1 / R) * 25.0 / ((n + 1) * MV)      # straight line: F t / sum(Mv)
        assert res["v0"][-1] == pytest.approx(v_exact, rel=1e-8)
        assert np.abs(res["y0"]).max() < 1e-12 and np.abs(res["omega_r0"] - res["omega_l0"]).max() < 1e-12
        speeds.append(res["v0"][-1])
    assert speeds[0] > speeds[1] > speeds[2]
    assert speeds[0] / speeds[2] == pytest.approx(4 / 2, rel=1e-8)     # inertia ratio (N+1)


@pytest.mark.parametrize("n", [1, 2, 3])
def test_uphill_and_downhill_gravity_terms_are_opposite(n):
    """Section 6.3: slope tan(1 deg), 1 N m; Gbar has equal magnitude and opposite sign."""
    g_bar = {}
    x_end = {}
    for sign in (+1, -1, 0):
        vehicle = make_vehicle(n, slope=(sign * SLOPE, 0.0))
        model = GNTModel(vehicle)
        g_bar[sign] = model.evaluate(model.initial_state(), np.array([1.0, 1.0, 0, 0, 0, 0])).Gbar
        x_end[sign] = simulate(vehicle, 1.0, 1.0, t_end=5.0, dt_out=1.0)["x0"][-1]
    expected = 0.5 * R * (n + 1) * WEIGHT * SLOPE       # per wheel coordinate, straight chain
    assert g_bar[1] == pytest.approx([expected, expected], rel=1e-12)
    assert g_bar[-1] == pytest.approx(-g_bar[1], rel=1e-12)
    assert np.all(g_bar[0] == 0)
    assert x_end[1] < x_end[0] < x_end[-1]


def test_decelerating_downhill_run_regenerates():
    """Section 6.3.2: G2T downhill, constant deceleration 2 m/s2, about 9.5 m to stop."""
    v_start = math.sqrt(2 * 2.0 * 9.5)              # speed that stops in 9.5 m at 2 m/s2
    omega = v_start / R
    vehicle = make_vehicle(2, slope=(-SLOPE, 0.0), omega=(omega, omega))
    gravity_force = -3 * WEIGHT * SLOPE              # along the motion, downhill (negative: assists)
    torque = 0.5 * R * (3 * MV * -2.0 + gravity_force)   # per wheel, straight line
    t_stop = v_start / 2.0
    res = simulate(vehicle, torque, torque, t_end=t_stop, dt_out=t_stop / 100)
    assert res["x0"][-1] == pytest.approx(9.5, rel=1e-7)
    assert abs(res["v0"][-1]) < 1e-7
    assert (res["P_mech"][1:-1] < 0).all()
    assert res["E_regen"][-1] > 0
    released = (res["KE"][0] - res["KE"][-1]) + (res["PE"][0] - res["PE"][-1])
    # no losses here: everything the stop releases reaches the wheels' motors (eq. 5.8);
    # the 30 % regeneration efficiency of section 6.3.2 belongs to the powertrain
    assert res["E_regen"][-1] == pytest.approx(released, rel=1e-8)


def test_g2t_aerodynamic_drag_case():
    """Section 6.4: G2T, rho 1, Cd 1, A 0.5 per body, 5 s from rest: drag about 2.8 N at the end.

    Straight line, so M dv/dt = F - c v^2 with c = 3 x 1/2 rho Cd A: v = sqrt(F/c) tanh(t sqrt(F c) / M)
    and x = (M/c) ln cosh(t sqrt(F c) / M). The drag power against each body's speed taken from its
    sampled position (cubic spline), P_useful against dKE/dt of the samples."""
    from scipy.interpolate import CubicSpline

    vehicle = make_vehicle(2, Cd=1.0, A=0.5, rho_air=1.0)
    res = simulate(vehicle, 1.0, 1.0, t_end=5.0, dt_out=0.05)
    t = res.time
    force, c, mass = 2 * 1.0 / R, 3 * 0.5 * 1.0 * 1.0 * 0.5, 3 * MV
    rate = math.sqrt(force * c) / mass
    # measured at 7498880: 3.3e-8 m/s and 8.5e-8 m off the closed form (which ignores the 1e-3 m/s
    # regularisation of eq. 4.62); without drag v(5 s) would be 2.00 m/s
    assert np.abs(res["v0"] - math.sqrt(force / c) * np.tanh(rate * t)).max() < 3e-7
    assert np.abs(res["x0"] - (mass / c) * np.log(np.cosh(rate * t))).max() < 1e-6
    p_drag = sum(0.5 * 1.0 * 1.0 * 0.5 * np.hypot(CubicSpline(t, res[f"x{i}"])(t, 1),
                                                   CubicSpline(t, res[f"y{i}"])(t, 1)) ** 3 for i in range(3))
    assert np.abs(p_drag - res["P_drag"]).max() < 2e-6 * res["P_drag"].max()        # measured 1.6e-7
    dke = CubicSpline(t, res["KE"])(t, 1)
    assert np.abs(dke - res["P_useful"]).max() < 2e-6 * res["P_useful"].max()        # measured 2.5e-7
    e_drag = CubicSpline(t, p_drag).antiderivative()(t)
    assert res["E_drag"][-1] == pytest.approx(e_drag[-1], rel=2e-6)                 # 6.877 J; measured 2.7e-7
    v_end = res["v0"][-1]
    drag_end = res["P_drag"][-1] / v_end
    assert drag_end == pytest.approx(c * v_end ** 2, rel=1e-6)                       # 2.746 N
    assert drag_end == pytest.approx(2.8, rel=0.1)                                   # the text's number
    assert (res["P_useful"][1:] < res["P_mech"][1:]).all()
    # the definition P_useful = P_mech - P_drag (flat, no rolling resistance, no brake), beside the above
    assert res["P_mech"][-1] - res["P_useful"][-1] == pytest.approx(res["P_drag"][-1], rel=1e-9)
    assert np.diff(res["P_drag"]).min() >= 0                    # grows with speed


def test_differential_torque_turns_right():
    """Section 6.2.4 (b), pure rolling: G3T with 0.10 N m right and 0.11 N m left for 25 s turns
    clockwise. The default run (DOP853, rtol 1e-8) against LSODA at rtol 1e-12 (another method
    family): the end pose is the reference of tests/test_cosim_scenarios.py (-87.58 deg, -6.989 m)
    and of the README; no side slip at any axle, and without losses KE = E_mech."""
    from scipy.interpolate import CubicSpline

    from gnt_fmu import load_vehicle
    from gnt_fmu.integration import Tolerances

    vehicle = load_vehicle("G3T")
    res = simulate(vehicle, 0.10, 0.11, t_end=25.0, dt_out=0.05)
    ref = simulate(vehicle, 0.10, 0.11, t_end=25.0, dt_out=0.05,
                   tolerances=Tolerances(method="LSODA", rtol=1e-12, atol=1e-13))
    assert res.completed and ref.completed
    for i in range(4):                                 # measured 1.5e-10 m and 1.5e-12 rad at 7498880
        assert np.abs(res[f"x{i}"] - ref[f"x{i}"]).max() < 1e-8
        assert np.abs(res[f"y{i}"] - ref[f"y{i}"]).max() < 1e-8
        assert np.abs(res[f"psi{i}"] - ref[f"psi{i}"]).max() < 1e-9
    # values at t = 25 s, measured at 7498880 (both integrators agree to 1e-10 on them)
    assert math.degrees(ref["psi0"][-1]) == pytest.approx(-87.584999, abs=1e-5)
    assert ref["y0"][-1] == pytest.approx(-6.9892035, abs=1e-6)
    assert ref["x0"][-1] == pytest.approx(5.6812106, abs=1e-6)
    assert [math.degrees(ref[f"beta{i}"][-1]) for i in (1, 2, 3)] == pytest.approx([-2.64372, -2.72059, -2.80179],
                                                                                    abs=1e-5)
    # invariants: no side slip at any axle (velocity from the sampled positions), energy without losses
    t = res.time
    for i in range(4):
        vx, vy = CubicSpline(t, res[f"x{i}"])(t, 1), CubicSpline(t, res[f"y{i}"])(t, 1)
        psi = res[f"psi{i}"]
        lateral = -vx * np.sin(psi) + vy * np.cos(psi)
        assert np.abs(lateral).max() < 5e-7 * np.hypot(vx, vy).max()           # measured 4.4e-8
    assert np.abs(res["KE"] - res["E_mech"]).max() < 1e-12 * res["E_mech"][-1]   # measured 1.2e-15
    yaw_rate = R * (res["omega_r0"] - res["omega_l0"]) / (2 * 0.24)               # w0 = r (wr - wl) / 2b
    assert np.abs(CubicSpline(t, res["psi0"])(t, 1) - yaw_rate).max() < 5e-6 * np.abs(yaw_rate).max()  # 6.2e-7
