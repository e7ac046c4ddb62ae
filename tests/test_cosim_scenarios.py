"""End-to-end co-simulations of the shipped scenarios (default and chapter 6) with asserted numbers."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from cosim.run import run_scenario
from cosim.scenario import load_scenario
from cosim.variants import write_variant
from gnt_fmu.results import read_csv

CHAPTER6 = Path(__file__).resolve().parents[1] / "examples" / "chapter6"
R = 0.095
MV = 16.0 + 2 * 0.5 + 2 * 0.0023 / R ** 2        # forward inertia of one Table 6.1 segment [kg]
WEIGHT = (16.0 + 2 * 0.5) * 9.81
SLOPE = math.tan(math.radians(1.0))


def run(tmp_path, name, changes=None):
    path = CHAPTER6 / name
    if changes:
        path = write_variant(path, changes, tmp_path / "variant")
    result = run_scenario(load_scenario(path), tmp_path / "out", progress=False, plots=False)
    assert result.result.completed, result.result.message
    return read_csv(result.results_csv), result.summary


def test_straight_line_matches_the_closed_form(tmp_path):
    """6.2: 0.1 N m per wheel for 25 s on G1T; v = F t / sum(Mv), no yaw."""
    r, s = run(tmp_path, "straight_line.toml")
    assert r["gnt.v0"][-1] == pytest.approx((2 * 0.1 / R) * 25.0 / (2 * MV), rel=1e-6)
    assert np.abs(r["gnt.y0"]).max() < 1e-9
    assert s["E_regen_batt_J"] == 0.0                  # 6.2.5: no regenerative events
    assert abs(s["energy_closure_rel_error"]) < 1e-3


def test_differential_torque_turns_right(tmp_path):
    """6.2.4 (b) with pure rolling: more torque on the left wheel turns the G3T clockwise."""
    r, _ = run(tmp_path, "differential_torque.toml")
    assert r["gnt.psi0"][-1] == pytest.approx(math.radians(-87.58), abs=math.radians(0.5))
    assert r["gnt.y0"][-1] == pytest.approx(-6.989, abs=0.02)
    assert all(r[f"gnt.beta{i}"][-1] < 0 for i in (1, 2, 3))


@pytest.mark.parametrize("sign", [1, -1])
def test_slope_displacement_matches_the_closed_form(tmp_path, sign):
    """6.3: G2T, 1 N m per wheel, tan(1 deg) up and down: x = (F -+ W sin) t^2 / (2 sum Mv)."""
    r, _ = run(tmp_path, "slope.toml", {"files.vehicle": "G2T", "vehicle.terrain.slope": [sign * SLOPE, 0.0]})
    accel = (2 * 1.0 / R - sign * 3 * WEIGHT * SLOPE) / (3 * MV)
    assert r["gnt.x0"][-1] == pytest.approx(0.5 * accel * 10.0 ** 2, rel=1e-5)
    assert r["gnt.E_grav"][-1] == pytest.approx(sign * 3 * WEIGHT * SLOPE * r["gnt.x0"][-1], rel=1e-5)


def test_downhill_braking_stops_in_9_5_m_and_recovers_30_percent(tmp_path):
    """6.3.2: G2T downhill, -2 m/s2 from 6.164 m/s: about 9.5 m, eta_regen = 30 %."""
    r, s = run(tmp_path, "downhill_braking.toml")
    stop = int(np.argmax(r["gnt.v0"] < 1e-3))
    assert r["gnt.x0"][stop] == pytest.approx(9.5, abs=0.05)
    assert abs(r["gnt.v0"][-1]) < 0.01 and r["gnt.x0"][-1] == pytest.approx(9.5, abs=0.06)   # holds on the slope
    braking = -s["wheel_work_vehicle_J"]
    assert braking == pytest.approx(0.5 * 3 * MV * 6.1644 ** 2 + 3 * WEIGHT * SLOPE * 9.5, rel=0.01)
    assert s["E_regen_batt_J"] / braking == pytest.approx(0.30, abs=0.003)
    assert abs(s["energy_closure_rel_error"]) < 1e-3


def test_aerodynamic_run_reaches_2_8_N_of_drag(tmp_path):
    """6.4: G2T, rho 1, Cd 1, A 0.5 per body, 1 N m for 5 s: drag about 2.8 N at the end."""
    r, s = run(tmp_path, "aero.toml")
    v = r["gnt.v0"][-1]
    drag = r["gnt.P_drag"][-1] / v
    assert drag == pytest.approx(3 * 0.5 * 1.0 * 1.0 * 0.5 * v ** 2, rel=1e-6)    # drag speed smoothed near 0
    assert drag == pytest.approx(2.8, rel=0.1)
    assert v < (2 * 1.0 / R) * 5.0 / (3 * MV)          # drag slows it against the drag-free closed form
    assert abs(s["energy_closure_rel_error"]) < 1e-3


@pytest.mark.slow
def test_default_scenario_end_to_end(tmp_path):
    """The main job: the default scenario's 200 s, with the numbers the README quotes."""
    result = run_scenario(load_scenario(), tmp_path / "out", progress=False, plots=True)
    assert result.result.completed, result.result.message
    s = result.summary
    assert s["distance_m"] == pytest.approx(185.5, rel=0.01)
    assert s["E_batt_J"] == pytest.approx(14.7e3, rel=0.02)
    assert 150.0 < s["E_regen_batt_J"] < 500.0
    assert s["Wh_per_km"] == pytest.approx(22.0, rel=0.03)
    assert abs(s["energy_closure_rel_error"]) < 1e-3
    assert max(s["E_lost_regen_limits_J"].values()) > 0.0          # a regeneration limit acted
    assert sorted(p.name for p in (tmp_path / "out").glob("*.png")) == [
        "battery.png", "losses.png", "path.png", "power.png", "speed.png", "summary.png", "torques_speeds.png"]


def test_default_field_with_lugre_slip_closes_the_energy_balance(tmp_path):
    """The default scenario's first 15 s with friction_model = "lugre": the GNT FMU with slip in the
    loop; the tyre-slip loss enters the system energy closure."""
    from cosim.scenario import SCENARIO_DIR

    path = write_variant(SCENARIO_DIR / "default.toml",
                         {"vehicle.model.friction_model": "lugre", "simulation.t_end_s": 15.0}, tmp_path / "v")
    result = run_scenario(load_scenario(path), tmp_path / "out", progress=False, plots=False)
    assert result.result.completed, result.result.message
    s = result.summary
    assert s["loss_slip_J"] > 0.0
    assert abs(s["energy_closure_rel_error"]) < 1e-3
    r = read_csv(result.results_csv)
    assert np.abs(r["gnt.slip_r0"][r["gnt.v0"] > 0.5]).max() < 0.05        # ample adhesion on pavement
