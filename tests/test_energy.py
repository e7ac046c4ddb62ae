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
    """Every power column against the same quantity computed in the test from the sampled trajectory
    alone (positions and headings, differentiated with cubic splines; the hitch statics by hand):
    wheel speeds, drag 1/2 rho Cd A |V|^3 of each body's CoM, rolling resistance mu N |v| of each
    wheel, brake loss, KE and PE from their definitions, P_useful = dKE/dt, P_grav = dPE/dt, and the
    energies as integrals of the powers. G1T turning on a slope, driving, then regenerating with a brake."""
    from scipy.interpolate import CubicSpline

    from conftest import TABLE_6_1

    slope, mu, rho, cd, area, g = (0.02, -0.01), 0.02, 1.2, 1.0, 0.5, 9.81
    vehicle = make_vehicle(1, mu_rr=mu, Cd=cd, A=area, slope=slope, rho_air=rho, omega=(8.0, 8.0))
    switch = 5.005                       # between two samples: each piece of the trajectory is smooth
    tau_r, tau_l, brake_l = (f"np.where(t < {switch}, {a}, {b})" for a, b in ((1.0, -0.3), (1.2, -0.3), (0.0, 0.1)))
    res = simulate(vehicle, tau_r, tau_l, t_end=8.0, dt_out=0.01, tau_brake_l=brake_l)
    assert res.completed
    t = res.time
    pieces = [np.flatnonzero(t < switch), np.flatnonzero(t > switch)]

    def rate(y):
        out = np.empty_like(y)
        for k in pieces:
            out[k] = CubicSpline(t[k], y[k])(t[k], 1)
        return out

    def close(estimate, column, tol):
        """max |estimate - column| relative to the column's largest magnitude."""
        scale = np.abs(res[column]).max()
        assert scale > 0.5, column
        error = np.abs(estimate - res[column]).max() / scale
        assert error < tol, (column, error)

    seg = TABLE_6_1
    a, b, r, m, m_w, i_w, inertia = (seg[k] for k in ("a", "b", "r", "m", "m_w", "I_w", "I"))
    hitch = m * g * a / seg["L"]                                  # trailer's CoM ahead of its axle
    axle_loads = ((m + 2 * m_w) * g + hitch, (m + 2 * m_w) * g - hitch)
    cos_slope = 1.0 / np.hypot(1.0, np.hypot(*slope))
    p_drag, p_roll, ke, pe, spin = (np.zeros_like(t) for _ in range(5))
    omega = {}
    for i in range(2):
        x, y, psi = res[f"x{i}"], res[f"y{i}"], res[f"psi{i}"]
        c, s = np.cos(psi), np.sin(psi)
        com = (x + a * c, y + a * s)
        v_com = np.hypot(rate(com[0]), rate(com[1]))
        p_drag += 0.5 * rho * cd * area * np.sqrt(v_com ** 2 + 1e-3 ** 2) * v_com ** 2   # eq. 4.59-4.62
        ke += 0.5 * m * v_com ** 2 + 0.5 * inertia * rate(psi) ** 2
        pe += m * g * (slope[0] * com[0] + slope[1] * com[1])
        for side, wheel in (("r", (x + b * s, y - b * c)), ("l", (x - b * s, y + b * c))):
            vx, vy = rate(wheel[0]), rate(wheel[1])
            forward = vx * c + vy * s
            p_roll += mu * 0.5 * axle_loads[i] * cos_slope * np.tanh(forward / 0.01) * forward
            ke += 0.5 * m_w * (vx ** 2 + vy ** 2) + 0.5 * i_w * (forward / r) ** 2
            pe += m_w * g * (slope[0] * wheel[0] + slope[1] * wheel[1])
            if i == 0:
                omega[side] = forward / r
    after = t > switch
    torque_r, torque_l = np.where(after, -0.3, 1.0), np.where(after, -0.3, 1.2)
    p_brake = np.where(after, 0.1 * np.tanh(omega["l"] / 0.01) * omega["l"], 0.0)
    # measured at 7498880 (largest relative error): omega 3.8e-7, P_r0 7e-8, P_drag 4.8e-7, P_roll 1.6e-7,
    # P_brake 3.8e-7, KE 3.3e-7, PE 3e-16, P_useful 5.4e-8, P_grav 2.4e-7 (the spline derivative's error)
    close(omega["r"], "omega_r0", 3e-6)
    close(omega["l"], "omega_l0", 3e-6)
    close(torque_r * omega["r"], "P_r0", 1e-6)
    close(torque_r * omega["r"] + torque_l * omega["l"], "P_mech", 1e-6)
    close(p_drag, "P_drag", 5e-6)            # the CoM's lateral speed a w alone is 7e-4 of it here
    close(p_roll, "P_roll", 2e-6)
    close(p_brake, "P_brake", 3e-6)
    close(ke, "KE", 3e-6)                     # wheel spin alone is 3 % of it
    close(pe, "PE", 1e-12)
    close(rate(res["KE"]), "P_useful", 1e-6)
    close(rate(res["PE"]), "P_grav", 3e-6)
    # the definitions, beside the independent checks above
    assert np.allclose(res["P_r0"], res["tau_r0"] * res["omega_r0"], rtol=1e-12, atol=1e-14)
    assert np.allclose(res["P_useful"], res["P_mech"] - res["P_drag"] - res["P_roll"] - res["P_grav"]
                       - res["P_brake"], rtol=1e-12, atol=1e-12)
    # energies are the integrals of the powers (quadrature states against a spline integral of the
    # samples on each smooth piece; measured at most 1.6e-11 of the energy's range, E_grav)
    for power, energy in (("P_mech", "E_mech"), ("P_regen", "E_regen"), ("P_drag", "E_drag"),
                          ("P_roll", "E_roll"), ("P_brake", "E_brake"), ("P_grav", "E_grav")):
        assert np.abs(res[energy]).max() > 1.0, energy
        for k in pieces:
            integral = CubicSpline(t[k], res[power][k]).antiderivative()(t[k])
            error = np.abs(res[energy][k] - res[energy][k[0]] - integral).max() / np.abs(res[energy]).max()
            assert error < 1e-9, (energy, error)
    assert (res["P_roll"] >= 0).all() and (res["P_drag"] >= 0).all()
    assert np.ptp(res["psi0"]) > 0.5 and np.abs(res["beta1"]).max() > 0.1     # it really turns
    assert res["E_regen"][-1] > 10 and (res["P_regen"][after] > 0).all() and (res["P_regen"][~after] == 0).all()
    eta = res["eta"]
    driving = t < switch
    assert np.allclose(eta[driving], res["P_useful"][driving] / res["P_mech"][driving], rtol=1e-12)
    assert (eta[driving] > 0.3).all() and (eta[driving] < 0.8).all()    # measured 0.367 to 0.779
    assert (eta[after] == 0).all()          # no input power while regenerating: defined as 0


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
