"""Energy: conservation without dissipation, work-energy balance with it."""
from __future__ import annotations

import numpy as np
import pytest

from gnt_fmu.integration import Tolerances
from gnt_fmu.simulation import simulate

from conftest import make_vehicle

TIGHT = Tolerances(rtol=1e-11, atol=1e-12)


@pytest.mark.parametrize("n, hitches", [(0, None), (1, [0.2]), (3, [0.2, 0.0, -0.1])])
def test_kinetic_energy_constant_when_coasting_in_a_turn(n, hitches):
    """Zero torque, flat, no losses, turning at speed: KE constant to 1e-8 over 30 s."""
    vehicle = make_vehicle(n, hitch_offsets=hitches, omega=(12.0, 8.0), model={"jackknife_limit": 3.0})
    res = simulate(vehicle, 0.0, 0.0, t_end=30.0, dt_out=0.5, tolerances=TIGHT)
    assert res.completed
    ke = res["KE"]
    assert ke[0] > 1.0
    assert np.abs(ke / ke[0] - 1).max() < 1e-8
    # the vehicle really turns (the trailers swing), so the Coriolis terms are exercised
    assert np.ptp(res["psi0"]) > 0.5
    if n:
        assert np.ptp(res["beta1"]) > 0.01


def work_energy_residual(res):
    """E_mech - (dKE + dPE + dissipated) relative to the largest term."""
    dke = res["KE"][-1] - res["KE"][0]
    dpe = res["PE"][-1] - res["PE"][0]
    lost = res["E_drag"][-1] + res["E_roll"][-1] + res["E_brake"][-1]
    terms = [abs(res["E_mech"][-1]), abs(dke), abs(dpe), lost]
    return (res["E_mech"][-1] - (dke + dpe + lost)) / max(terms), terms


def test_work_energy_balance_with_all_losses():
    """Torques, slope, rolling resistance, drag and brakes: balance to 1e-6 relative."""
    vehicle = make_vehicle(2, hitch_offsets=[0.2, -0.1], mu_rr=0.03, slope=(0.02, 0.01), Cd=1.0, A=0.5,
                           rho_air=1.0)
    res = simulate(vehicle, tau_r="2.1 + 0.3*np.sin(0.7*t)", tau_l=2.0, t_end=20.0, dt_out=0.1,
                   tau_brake_r=lambda t: 0.5 if 12 < t < 15 else 0.0,
                   tau_brake_l=lambda t: 0.5 if 12 < t < 15 else 0.05)
    assert res.completed
    residual, terms = work_energy_residual(res)
    assert abs(residual) < 1e-6
    # every term is really there
    assert min(terms) > 0.5 and res["E_drag"][-1] > 0.5 and res["E_roll"][-1] > 1 and res["E_brake"][-1] > 0.5
    # grav work quadrature = change in PE (fixed height field)
    assert res["E_grav"][-1] == pytest.approx(res["PE"][-1] - res["PE"][0], rel=1e-7)


def test_work_energy_on_heightmap(tmp_path):
    """A gridded height field (bicubic spline): still balanced, and climbing costs PE."""
    xs = np.linspace(-5, 30, 15)
    ys = np.linspace(-20, 20, 12)
    with open(tmp_path / "hills.csv", "w") as f:
        f.write("y\\x," + ",".join(f"{x:g}" for x in xs) + "\n")
        for y in ys:
            f.write(f"{y:g}," + ",".join(f"{0.3 * np.sin(0.3 * x) * np.cos(0.2 * y) + 0.02 * x:.6f}" for x in xs) + "\n")
    from conftest import vehicle_dict
    from gnt_fmu.config import vehicle_from_dict

    raw = vehicle_dict(1, mu_rr=0.02)
    raw["terrain"]["heightmap"] = "hills.csv"
    vehicle = vehicle_from_dict(raw, base_dir=tmp_path)
    res = simulate(vehicle, 1.5, 1.4, t_end=15.0, dt_out=0.1)
    residual, _ = work_energy_residual(res)
    assert abs(residual) < 1e-6
    assert abs(res["PE"][-1] - res["PE"][0]) > 1.0


def test_power_columns_are_consistent():
    vehicle = make_vehicle(1, mu_rr=0.02, Cd=1.0, A=0.5)
    res = simulate(vehicle, "np.where(t < 5, 1.0, -0.6)", "np.where(t < 5, 1.0, -0.6)", t_end=8.0, dt_out=0.05)
    assert np.allclose(res["P_r0"], res["tau_r0"] * res["omega_r0"], rtol=1e-12, atol=1e-14)
    assert np.allclose(res["P_mech"], res["P_r0"] + res["P_l0"], rtol=1e-12, atol=1e-14)
    # P_useful is dKE/dt: compare with a central difference of KE
    t, ke = res.time, res["KE"]
    dke = np.gradient(ke, t)
    inner = slice(5, 95)            # away from the torque switch at t = 5 s and the ends
    assert np.allclose(res["P_useful"][inner], dke[inner], atol=2e-3 * np.abs(dke).max())
    assert (res["P_roll"] >= 0).all() and (res["P_drag"] >= 0).all()
    assert res["E_regen"][-1] > 0 and (res["P_regen"][res.time > 5.2] > 0).all()
    eta = res["eta"]
    assert (eta[(res.time > 0.5) & (res.time < 5)] > 0).all() and (eta[(res.time > 0.5) & (res.time < 5)] <= 1).all()
    assert (eta[res.time > 5.2] == 0).all()          # no input power while regenerating: defined as 0


def test_fifty_trailers_simulate_with_balanced_energy():
    """N = 50 (an O(N) right-hand side, no expression growth): runs, articulates, balances."""
    vehicle = make_vehicle(50, mu_rr=0.01, Cd=1.0, A=0.5, slope=(0.002, 0.001))
    res = simulate(vehicle, "6.0 + 2*np.sin(t)", "6.0 - 2*np.sin(t)", t_end=10.0, dt_out=0.5)
    assert res.completed and res["v0"][-1] > 0.2
    assert np.abs(res["beta1"]).max() > 0.3
    residual, _ = work_energy_residual(res)
    assert abs(residual) < 1e-6


def test_terrain_types_per_wheel():
    """A gravel area (mu 0.03) after pavement (mu 0.015): rolling loss per metre doubles; smooth
    border (no integrator chattering); work-energy still balanced."""
    from conftest import vehicle_dict
    from gnt_fmu.config import vehicle_from_dict

    raw = vehicle_dict(1, mu_rr=0.015)
    raw["terrain"]["areas"] = [{"type": "gravel", "mu_rr": 0.03, "x": [10.0, 1000.0], "y": [-50.0, 50.0]}]
    vehicle = vehicle_from_dict(raw)
    res = simulate(vehicle, 0.5, 0.5, t_end=18.0, dt_out=0.05)
    x, p_roll, v = res["x0"], res["P_roll"], res["v0"]
    on_pavement = (x > 1.0) & (x < 7.0)          # every wheel before the border
    on_gravel = x > 13.0                          # every wheel past it (trailer 0.45 m behind + 2 m smoothing)
    assert on_pavement.any() and on_gravel.any()
    per_metre_pavement = np.mean(p_roll[on_pavement] / v[on_pavement])
    per_metre_gravel = np.mean(p_roll[on_gravel] / v[on_gravel])
    assert per_metre_gravel / per_metre_pavement == pytest.approx(2.0, rel=1e-3)
    residual, _ = work_energy_residual(res)
    assert abs(residual) < 1e-6
    assert res.stats["n_rhs"] < 20000                 # no chattering at the border


def test_terrain_area_validation():
    from conftest import vehicle_dict
    from gnt_fmu.config import ConfigError, vehicle_from_dict

    raw = vehicle_dict(0)
    raw["terrain"]["areas"] = [{"type": "sand", "mu_rr": -0.1, "x": [5.0, 1.0], "y": [0.0, 1.0]}]
    with pytest.raises(ConfigError) as info:
        vehicle_from_dict(raw)
    assert "terrain.areas[0].mu_rr = -0.1: must be >= 0" in info.value.problems
    assert "terrain.areas[0].x = [5.0, 1.0]: must be [min, max] with min < max" in info.value.problems
