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
    """Section 6.4: G2T, rho 1, Cd 1, A 0.5 per body, 5 s from rest: drag about 2.8 N at the end."""
    vehicle = make_vehicle(2, Cd=1.0, A=0.5, rho_air=1.0)
    res = simulate(vehicle, 1.0, 1.0, t_end=5.0, dt_out=0.05)
    v_end = res["v0"][-1]
    drag_end = res["P_drag"][-1] / v_end
    assert drag_end == pytest.approx(3 * 0.5 * 1.0 * 1.0 * 0.5 * v_end ** 2, rel=1e-6)   # 1/2 rho Cd A v^2 x 3
    assert drag_end == pytest.approx(2.8, rel=0.1)
    assert (res["P_useful"][1:] < res["P_mech"][1:]).all()
    assert res["P_mech"][-1] - res["P_useful"][-1] == pytest.approx(res["P_drag"][-1], rel=1e-9)
    assert np.diff(res["P_drag"]).min() >= 0                    # grows with speed
