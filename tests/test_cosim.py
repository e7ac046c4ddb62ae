"""The co-simulation as a user runs it: gnt-cosim run on a short scenario, summary keys,
energy closure across the system, a failing FMU mid-run, and the coupling schemes.

Regression values are marked as such: measured on commit 7498880 (``git rev-parse --short HEAD``)
on this machine; the runs are deterministic (bit-identical from run to run), so their tolerances
(rel 1e-6) only leave room for rounding differences of another numpy/scipy build."""
from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from gnt_fmu.integration import Tolerances
from gnt_fmu.results import read_csv

# ------------------------------------------------------------------ energy accounts of a run
# Every loss power is >= 0 at every output sample, and every energy integral never decreases.
LOSS_POWERS = ("powertrain.P_loss_motor", "powertrain.P_loss_chopper", "powertrain.P_loss_gear",
               "powertrain.P_loss_batt", "powertrain.P_aux", "gnt.P_drag", "gnt.P_roll", "gnt.P_brake",
               "gnt.P_input", "gnt.P_regen", "gnt.P_slip", "gnt.P_skid")
ENERGY_INTEGRALS = ("powertrain.E_loss_motor", "powertrain.E_loss_chopper", "powertrain.E_loss_gear",
                    "powertrain.E_loss_batt", "powertrain.E_aux", "powertrain.E_regen_batt", "gnt.E_drag",
                    "gnt.E_roll", "gnt.E_brake", "gnt.E_regen", "gnt.E_slip", "gnt.E_skid",
                    "powertrain.E_lost_speed_floor",
                    "powertrain.E_lost_motor_current", "powertrain.E_lost_chopper_current",
                    "powertrain.E_lost_charge_limit", "powertrain.E_lost_soc_ceiling")
# The two sides of the balance, each closed within its own FMU (one ODE each): the powertrain's
# battery energy goes to the wheels, its losses and its stored energy; the vehicle's wheel work goes
# to kinetic and potential energy and its dissipation. What is left between them is the coupling.
POWERTRAIN_SINKS = ("powertrain.E_wheel", "powertrain.E_loss_motor", "powertrain.E_loss_chopper",
                    "powertrain.E_loss_gear", "powertrain.E_loss_batt", "powertrain.E_aux", "powertrain.E_stored")
VEHICLE_SINKS = ("gnt.E_drag", "gnt.E_roll", "gnt.E_brake", "gnt.E_slip", "gnt.E_bristle", "gnt.E_skid")
SUMMARY_TERMS = {"loss_motor_J": "powertrain.E_loss_motor", "loss_chopper_J": "powertrain.E_loss_chopper",
                 "loss_gear_J": "powertrain.E_loss_gear", "loss_battery_J": "powertrain.E_loss_batt",
                 "loss_aux_J": "powertrain.E_aux", "loss_drag_J": "gnt.E_drag", "loss_rolling_J": "gnt.E_roll",
                 "loss_brake_J": "gnt.E_brake", "E_stored_J": "powertrain.E_stored", "E_batt_J": "powertrain.E_batt",
                 "E_regen_batt_J": "powertrain.E_regen_batt", "distance_m": "driver.distance"}


def energy_accounts(r: dict) -> dict:
    """The balances of a results table, computed here independently of cosim/summary.py.

    ``closure_J``: battery energy minus every sink of both FMUs at the end (the system closure);
    ``vehicle_J`` / ``powertrain_J``: the largest residual of each FMU's own balance over the run
    (a term left out of an FMU's accounts, or a wrong one, shows there at its full size)."""
    ke, pe = r["gnt.KE"] - r["gnt.KE"][0], r["gnt.PE"] - r["gnt.PE"][0]
    vehicle = r["gnt.E_mech"] - ke - pe - sum(r[c] for c in VEHICLE_SINKS if c in r)
    powertrain = r["powertrain.E_batt"] - sum(r[c] for c in POWERTRAIN_SINKS)
    e_batt = r["powertrain.E_batt"][-1]
    accounted = (sum(r[c][-1] for c in POWERTRAIN_SINKS if c != "powertrain.E_wheel")
                 + sum(r[c][-1] for c in VEHICLE_SINKS if c in r) + ke[-1] + pe[-1])
    return {"closure_J": e_batt - accounted, "closure_rel": (e_batt - accounted) / e_batt,
            "vehicle_J": float(np.abs(vehicle).max()), "powertrain_J": float(np.abs(powertrain).max()),
            "coupling_J": r["powertrain.E_wheel"][-1] - r["gnt.E_mech"][-1]}


def check_energy_accounts(r: dict, summary: dict, closure: float, vehicle_J: float, powertrain_J: float) -> dict:
    """Assert the energy accounts of a run: losses >= 0 at every sample, integrals never decreasing,
    the summary's closure equal to the one computed here (so the summary leaves no term out), each
    FMU's own balance within ``vehicle_J`` / ``powertrain_J`` [J] (so E_brake and E_stored are right
    to that much), and |system closure| < ``closure`` (relative)."""
    for c in LOSS_POWERS:
        if c in r:
            assert r[c].min() >= 0.0, (c, r[c].min(), r["time"][np.argmin(r[c])])
    for c in ENERGY_INTEGRALS:             # never decreasing, to the integrators' relative tolerance of its size:
        if c in r:                         # a dense output (DOP853's of order 7) may dip that much where the rate is ~0
            bound = Tolerances.rtol * max(1.0, float(np.abs(r[c]).max()))
            assert np.diff(r[c]).min() >= -bound, (c, np.diff(r[c]).min(), bound)
    for key, column in SUMMARY_TERMS.items():
        assert summary[key] == r[column][-1], key                  # the summary reports the final values
    if "gnt.E_slip" in r:
        assert summary["loss_slip_J"] == r["gnt.E_slip"][-1]
    if "gnt.E_skid" in r:
        assert summary["loss_skid_J"] == r["gnt.E_skid"][-1]
    accounts = energy_accounts(r)
    assert summary["energy_closure_rel_error"] == pytest.approx(accounts["closure_rel"], rel=1e-9, abs=1e-13)
    assert accounts["vehicle_J"] < vehicle_J, accounts
    assert accounts["powertrain_J"] < powertrain_J, accounts
    assert abs(summary["energy_closure_rel_error"]) < closure, accounts
    return accounts


CONTROLLER_130KG = """
[controller]
wheel_radius_m = 0.165
mass_kg = 130.0
resistance_N = 30.0
kp_speed_N_s_per_m = 400.0
ki_speed_N_per_m = 200.0
kp_yaw_Nm_s = 20.0
tau_max_Nm = 55.0
"""
SHORT_DRIVER = """
[cycle]
basis = "time"
x = [0.0, 3.0, 8.0, 9.0, 12.0]
speed_m_s = [0.0, 1.0, 1.0, 0.0, 0.0]
[route]
points = [[0.0, 0.0], [6.0, 0.0], [12.0, 2.0]]
""" + CONTROLLER_130KG


def scenario(tmp_path, driver=SHORT_DRIVER, t_end=12.0, extra="", vehicle="husky_G2T_diff"):
    """A short scenario next to its driver file; the run directory is tmp_path/out. The vehicle: the two-wheel
    Husky (the co-simulation's machinery; its regression values are that vehicle's), or one named."""
    (tmp_path / "driver.toml").write_text(driver)
    path = tmp_path / "scenario.toml"
    path.write_text(f"""[files]
vehicle = "{vehicle}"
powertrain = "husky_24V"
driver = "driver.toml"
[simulation]
t_end_s = {t_end}
step_s = 0.01
output_interval_s = 0.1
{extra}
""")
    return path


def gnt_cosim(*args):
    return subprocess.run([sys.executable, "-m", "gnt_cli.gnt_cosim", *map(str, args)], capture_output=True, text=True,
                          timeout=900)


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("cosim")
    out = tmp / "out"
    proc = gnt_cosim("run", scenario(tmp), "-o", out, "--quiet")
    assert proc.returncode == 0, proc.stderr
    return out


def test_summary_contract_and_closure(short_run):
    summary = json.loads((short_run / "summary.json").read_text())
    for key in ("E_batt_J", "E_regen_batt_J", "distance_m", "Wh_per_km", "energy_closure_rel_error"):
        assert key in summary
    losses = [k for k in summary if k.startswith("loss_") and k.endswith("_J")]
    assert {"loss_motor_J", "loss_chopper_J", "loss_gear_J", "loss_battery_J", "loss_aux_J", "loss_drag_J",
            "loss_rolling_J", "loss_brake_J"} <= set(losses)
    # measured 6.94e-5 (this short run, 7498880); without the master's mid-step extrapolation of the wheel
    # speeds (cosim/coupling.py, EXTRAPOLATED emptied) it is -1.06e-3: the bound catches that by 2x
    assert abs(summary["energy_closure_rel_error"]) < 5e-4
    assert summary["distance_m"] == pytest.approx(7.0, abs=0.15)        # the cycle: 1.5 + 5 + 0.5 m
    assert summary["Wh_per_km"] == pytest.approx(summary["E_batt_J"] / 3.6 / summary["distance_m"], rel=1e-12)
    # regression values (deterministic: bit-identical from run to run), measured since the powertrain's currents
    # have their own tolerance (integrator.atol_current_A 1e-4 A, Rodas5P); on 7498880 E_batt was 703.66494 J
    # (-2.6e-6 since), E_regen_batt 8.366698 J (-1.7e-5), the distance 6.9706174 m (-0.7 um)
    regression = {"E_batt_J": 703.6630815539065, "E_regen_batt_J": 8.366554436581906,
                  "distance_m": 6.970616717555573, "loss_brake_J": 0.057870639400881205,
                  "E_stored_J": 0.10022087300841065, "loss_rolling_J": 223.64242330671007}
    for key, value in regression.items():
        assert summary[key] == pytest.approx(value, rel=1e-6), key
    limits = summary["E_lost_regen_limits_J"]
    # regression value (0.05736757 on 7498880, before the standstill hold's brake work was counted; 0.05757501
    # before the currents' own tolerance)
    assert limits["speed_floor"] == pytest.approx(0.057577786057736696, rel=1e-6)
    assert {k: v for k, v in limits.items() if k != "speed_floor"} == dict.fromkeys(
        ("motor_current", "chopper_current", "charge_limit", "soc_ceiling"), 0.0)
    # what the speed floor keeps from regenerating is done by the friction brakes: the lost braking
    # power integrated per step (the powertrain's tau_brake |omega| at the step's wheel speed) equals the
    # vehicle's brake heat (its smooth sign tau_b tanh(omega / omega_eps) omega, integrated within the
    # step) to 0.5 % (measured 0.99494; before the standstill hold was counted, 0.991)
    assert limits["speed_floor"] == pytest.approx(summary["loss_brake_J"], rel=0.01)


def test_energy_accounts_of_the_short_run(short_run):
    """Every loss >= 0 at every sample, integrals never decrease, each FMU's own balance closes, and
    the summary's closure is the one computed from the results (no term left out): the brake heat
    (0.058 J) and the stored energy (0.100 J) are each far larger than what the checks let through."""
    summary = json.loads((short_run / "summary.json").read_text())
    r = read_csv(short_run / "results.csv")
    # measured (7498880): closure 6.94e-5 (0.0488 J), vehicle balance 1.8e-9 J, powertrain balance 1.8e-7 J
    accounts = check_energy_accounts(r, summary, closure=5e-4, vehicle_J=2e-8, powertrain_J=2e-6)
    assert summary["loss_brake_J"] > 1e5 * 2e-8 and summary["E_stored_J"] > 1e4 * 2e-6
    # the system closure is the coupling error: wheel work delivered by the powertrain minus wheel work
    # received by the vehicle (measured 0.0488 J both)
    assert accounts["closure_J"] == pytest.approx(accounts["coupling_J"], abs=2e-8 + 2e-6)
    assert summary["wheel_work_powertrain_J"] - summary["wheel_work_vehicle_J"] == pytest.approx(
        accounts["coupling_J"], rel=1e-9)
    # the stop regenerates: charge flowed back into the pack while the motors braked
    assert (r["powertrain.P_batt"] < 0).any() and np.diff(r["powertrain.E_regen_batt"]).max() > 0


def test_results_columns_and_tracking(short_run):
    r = read_csv(short_run / "results.csv")
    for column in ("time", "gnt.v0", "gnt.x0", "powertrain.SOC", "powertrain.V_batt", "driver.tau_cmd_r",
                   "powertrain.regen_limited"):
        assert column in r
    cruise = (r["time"] > 5) & (r["time"] < 8)
    assert abs(r["gnt.v0"][cruise] - 1.0).max() < 0.05                # the driver holds the cycle
    assert r["gnt.v0"][-1] < 0.02 and r["gnt.y0"][-1] > 0.2            # stopped, after the turn
    for png in ("path", "speed", "torques_speeds", "power", "battery", "losses", "summary"):
        assert (short_run / f"{png}.png").stat().st_size > 10_000


def test_failing_fmu_stops_with_message_and_keeps_results(tmp_path):
    """Spinning the tractor on the spot makes the trailers jackknife: the GNT FMU returns Discard mid-run."""
    driver = SHORT_DRIVER.replace("[route]\npoints = [[0.0, 0.0], [6.0, 0.0], [12.0, 2.0]]\n",
                                  "[yaw]\ntime_s = [0.0, 3.0, 3.5]\nrate_rad_s = [0.0, 0.0, 3.0]\n")
    out = tmp_path / "out"
    proc = gnt_cosim("run", scenario(tmp_path, driver=driver), "-o", out, "--quiet", "--no-plots")
    assert proc.returncode == 3
    assert "gnt FMU failed at t = " in proc.stderr and "jackknife" in proc.stderr
    r = read_csv(out / "results.csv")
    assert 0 < r["time"][-1] < 12.0 and len(r["time"]) > 5


def test_bad_scenario_is_reported(tmp_path):
    path = scenario(tmp_path, extra='coupling = "magic"')
    proc = gnt_cosim("run", path, "-o", tmp_path / "o")
    assert proc.returncode == 2
    assert "simulation.coupling = 'magic': must be one of gauss-seidel, jacobi" in proc.stderr


def libcosim_position(ssp, t_end: float, step: float) -> tuple[float, float]:
    """(x0, y0) [m] of the tractor at ``t_end`` when OSP libcosim (libcosimpy) runs the SSP file."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    execution = CosimExecution.from_ssp_file(str(ssp), step_size=int(round(step * 1e9)))   # ns
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    gnt = execution.slave_index_from_instance_name("gnt")
    vrs = {v.name.decode(): v.reference for v in execution.slave_variables(gnt)}
    assert execution.simulate_until(int(round(t_end * 1e9)))
    return tuple(observer.last_real_values(gnt, [vrs["x0"], vrs["y0"]]))


TURNING_DRIVER = SHORT_DRIVER.replace("x = [0.0, 3.0, 8.0, 9.0, 12.0]\nspeed_m_s = [0.0, 1.0, 1.0, 0.0, 0.0]",
                                     "x = [0.0, 3.0, 25.0]\nspeed_m_s = [0.0, 1.0, 1.0]").replace(
    "[12.0, 2.0]", "[30.0, 6.0]")


def test_ssp_export_runs_in_fmpy_and_libcosim_as_the_master(short_run, tmp_path):
    """The exported system in FMPy's SSP simulator and in OSP libcosim (both fixed-step Jacobi) against the
    master: the tractor's position at 20 s within 1 mm of the master's Jacobi and Gauss-Seidel runs, on a
    drive that turns (x and y both move) and does not stop before 20 s (the short run's driver with a longer
    cycle and route; the short run's vehicle and powertrain FMUs), and the SOC to 1e-7."""
    from dataclasses import replace

    from fmpy.ssp.simulation import simulate_ssp

    from cosim import master
    from cosim.scenario import load_scenario
    from cosim.ssp import export_ssp

    assert (short_run / "system.ssp").is_file()
    (tmp_path / "driver.toml").write_text(TURNING_DRIVER)
    scenario = replace(load_scenario(short_run.parent / "scenario.toml"), t_end=20.0, driver=tmp_path / "driver.toml")
    fmus = {"gnt": short_run / "fmus/gnt/GNTVehicle.fmu", "powertrain": short_run / "fmus/powertrain/Powertrain.fmu",
            "driver": master.build_fmu("driver", scenario, tmp_path / "driver")}
    ssp = export_ssp(fmus, tmp_path / "system.ssp")
    res = simulate_ssp(str(ssp), stop_time=20.0, step_size=0.01)
    jacobi = master.run(scenario, fmus, tmp_path / "jacobi.csv", progress=False, coupling="jacobi")
    gauss_seidel = master.run(scenario, fmus, tmp_path / "gs.csv", progress=False)
    assert jacobi.completed and gauss_seidel.completed
    ours = [(r.final["gnt.x0"], r.final["gnt.y0"]) for r in (jacobi, gauss_seidel)]
    theirs = [(res["gnt.x0"][-1], res["gnt.y0"][-1]), libcosim_position(ssp, 20.0, 0.01)]
    print("tractor at 20 s [m]: master Jacobi, Gauss-Seidel", ours, "FMPy SSP, libcosim", theirs)
    for x, y in theirs:
        for x_ref, y_ref in ours:
            assert math.hypot(x - x_ref, y - y_ref) < 1e-3
    assert ours[0][0] > 15.0 and ours[0][1] > 1.0                  # it went along the route's turn
    assert res["powertrain.SOC"][-1] == pytest.approx(jacobi.final["powertrain.SOC"], rel=1e-7)


def test_native_and_python_backends_agree(short_run, tmp_path):
    """The short run (native FMUs, the default) against the same scenario with the pythonfmu FMUs: energy drawn
    and recovered within 0.1 %, the final position within 1 cm, both energy closures within 1e-4."""
    from cosim import master
    from cosim.scenario import load_scenario
    from cosim.summary import summarize

    scenario = load_scenario(short_run.parent / "scenario.toml")
    python = master.build_fmus(scenario, tmp_path / "fmus", dict.fromkeys(master.ORDER, "python"))
    theirs = master.run(scenario, python, tmp_path / "python.csv", progress=False)
    assert theirs.completed, theirs.message
    ours = json.loads((short_run / "summary.json").read_text())
    summary = summarize(theirs.final, theirs.initial)
    print("native / python: E_batt", ours["E_batt_J"], summary["E_batt_J"], "E_regen_batt", ours["E_regen_batt_J"],
          summary["E_regen_batt_J"], "closure", ours["energy_closure_rel_error"], summary["energy_closure_rel_error"])
    assert ours["E_batt_J"] == pytest.approx(summary["E_batt_J"], rel=1e-3)
    assert ours["E_regen_batt_J"] == pytest.approx(summary["E_regen_batt_J"], rel=1e-3) and summary["E_regen_batt_J"] > 1.0
    final = read_csv(short_run / "results.csv")
    assert math.hypot(final["gnt.x0"][-1] - theirs.final["gnt.x0"], final["gnt.y0"][-1] - theirs.final["gnt.y0"]) < 0.01
    assert abs(ours["energy_closure_rel_error"]) < 1e-4 and abs(summary["energy_closure_rel_error"]) < 1e-4


def test_skid_steer_backends_agree_and_close_the_energy(tmp_path):
    """The short run with the skid-steer husky_G2T (LuGre, lateral sliding in the turn) through the native and
    the pythonfmu FMUs: energy drawn within 0.1 %, the final position within 1 cm, both closures within 1e-4
    with the lateral sliding counted (loss_skid_J > 0)."""
    from cosim import master
    from cosim.scenario import load_scenario
    from cosim.summary import summarize

    loaded = load_scenario(scenario(tmp_path, vehicle="husky_G2T"))
    runs = {}
    for backend in ("native", "python"):
        fmus = master.build_fmus(loaded, tmp_path / backend, dict.fromkeys(master.ORDER, backend))
        runs[backend] = master.run(loaded, fmus, tmp_path / f"{backend}.csv", progress=False)
        assert runs[backend].completed, runs[backend].message
    native, python = (summarize(runs[b].final, runs[b].initial) for b in ("native", "python"))
    print("native / python: E_batt", native["E_batt_J"], python["E_batt_J"], "loss_skid", native["loss_skid_J"],
          python["loss_skid_J"], "closure", native["energy_closure_rel_error"], python["energy_closure_rel_error"])
    assert native["E_batt_J"] == pytest.approx(python["E_batt_J"], rel=1e-3)
    assert native["loss_skid_J"] == pytest.approx(python["loss_skid_J"], rel=1e-2) and native["loss_skid_J"] > 0.1
    a, b = runs["native"].final, runs["python"].final
    assert math.hypot(a["gnt.x0"] - b["gnt.x0"], a["gnt.y0"] - b["gnt.y0"]) < 0.01
    assert abs(native["energy_closure_rel_error"]) < 1e-4 and abs(python["energy_closure_rel_error"]) < 1e-4


def test_coupling_converges_as_the_step_shrinks(short_run, tmp_path):
    """Gauss-Seidel at 20, 10 and 5 ms against 2.5 ms: the error falls with the step."""
    from dataclasses import replace

    from cosim import master
    from cosim.scenario import load_scenario

    fmus = {"gnt": short_run / "fmus/gnt/GNTVehicle.fmu", "powertrain": short_run / "fmus/powertrain/Powertrain.fmu",
            "driver": short_run / "fmus/driver/Driver.fmu"}
    scenario = replace(load_scenario(short_run.parent / "scenario.toml"), t_end=4.0, output_interval=0.1)
    finals = {h: master.run(scenario, fmus, tmp_path / f"r{h}.csv", progress=False, step=h).final
              for h in (0.02, 0.01, 0.005, 0.0025)}
    ref = finals[0.0025]
    errors = [abs(finals[h]["powertrain.E_batt"] - ref["powertrain.E_batt"]) / ref["powertrain.E_batt"]
              for h in (0.02, 0.01, 0.005)]
    assert errors[0] > errors[1] > errors[2]
    assert errors[1] < 5e-3                                               # 10 ms: energy within 0.5 %


def short_fmus(short_run) -> dict:
    return {"gnt": short_run / "fmus/gnt/GNTVehicle.fmu", "powertrain": short_run / "fmus/powertrain/Powertrain.fmu",
            "driver": short_run / "fmus/driver/Driver.fmu"}


def test_iterative_coupling_with_rollback(short_run, tmp_path):
    """Iterating each 20 ms step (state rollback) brings it closer to the 2.5 ms answer than the
    explicit 20 ms step, and the FMU states restore exactly: a second identical iterated run gives
    the same results bit for bit (an inexact restore leaves a trace of every discarded pass)."""
    from dataclasses import replace

    from cosim import master
    from cosim.scenario import load_scenario
    from cosim.summary import summarize

    fmus = short_fmus(short_run)
    scenario = replace(load_scenario(short_run.parent / "scenario.toml"), t_end=4.0)
    ref = master.run(scenario, fmus, tmp_path / "ref.csv", progress=False, step=0.0025).final
    explicit = master.run(scenario, fmus, tmp_path / "explicit.csv", progress=False, step=0.02).final
    runs = [master.run(scenario, fmus, tmp_path / f"iterated{k}.csv", progress=False, step=0.02, iterations=3,
                       iteration_tol=1e-9) for k in (1, 2)]
    iterated = runs[0]
    assert all(run.completed for run in runs)
    # regression values, measured since the powertrain's currents have their own tolerance (1e-4 A): each of
    # the 200 steps is repeated once, four of them twice (the torque of the current-controlled drive hardly
    # depends on its wheel-speed input, so the second pass's end wheel speeds agree with the first's to
    # 1e-9 rad/s but where the currents' tolerance moves them more; on 7498880, at the currents' 1e-9 A,
    # never); energy drawn: 2.5 ms 319.05223, explicit 20 ms 319.02046 (error 0.0318 J), iterated 20 ms
    # 319.03191 (error 0.0203 J, 0.64 of it)
    assert iterated.iterations == 204
    assert iterated.final["powertrain.E_batt"] == pytest.approx(319.03190985490124, rel=1e-6)
    assert explicit["powertrain.E_batt"] == pytest.approx(319.0204586726519, rel=1e-6)
    assert ref["powertrain.E_batt"] == pytest.approx(319.05223318863926, rel=1e-6)
    error = lambda f: abs(f["powertrain.E_batt"] - ref["powertrain.E_batt"])     # noqa: E731
    assert error(iterated.final) < 0.75 * error(explicit)
    # a restore that missed part of a state would count the discarded pass too: the energy accounts
    # of the iterated run close as well as the explicit one's (measured 4.6e-5; explicit 20 ms 4.3e-5)
    assert abs(summarize(iterated.final, iterated.initial)["energy_closure_rel_error"]) < 5e-4
    assert runs[1].iterations == iterated.iterations and runs[1].final == iterated.final
    assert (tmp_path / "iterated2.csv").read_bytes() == (tmp_path / "iterated1.csv").read_bytes()
    assert iterated.final != explicit                                   # the repeated passes did change the step


# Inputs of each FMU at step k: the nominal ones, and others that a discarded pass might have used.
ROLLBACK_INPUTS = {
    "driver": (lambda k: {"v0": 0.5 + 0.01 * k, "w0": 0.02, "x0": 1.0 + 0.005 * k, "y0": 0.1, "psi0": 0.05},
               lambda k: {"v0": 1.5, "w0": -0.3, "x0": 3.0, "y0": -0.5, "psi0": -0.3}),
    "powertrain": (lambda k: {"omega_r0": 5.0 + 0.02 * k, "omega_l0": 4.8 + 0.02 * k,
                              "tau_cmd_r": 2.0 + math.sin(0.2 * k), "tau_cmd_l": 1.0},
                   lambda k: {"omega_r0": 6.0, "omega_l0": 6.0, "tau_cmd_r": -4.0, "tau_cmd_l": -4.0}),
    "gnt": (lambda k: {"tau_r0": 3.0 + 0.5 * math.sin(0.3 * k), "tau_l0": 2.5, "tau_brake_r0": 0.0,
                       "tau_brake_l0": 0.2 if k % 7 == 0 else 0.0},
            lambda k: {"tau_r0": -2.0, "tau_l0": 4.0, "tau_brake_r0": 3.0, "tau_brake_l0": 0.0}),
}


@pytest.mark.parametrize("name", list(ROLLBACK_INPUTS))
def test_fmu_state_rollback_is_bit_exact(short_run, name):
    """What iterative coupling relies on, for each of the three FMUs: fmi2GetFMUstate, steps with
    other inputs, fmi2SetFMUstate, the nominal steps again: the same outputs bit for bit as the
    nominal steps taken first; also after serializing the state into a fresh instance."""
    from cosim.components import Component

    nominal, perturbed = ROLLBACK_INPUTS[name]
    h = 0.01

    def start():
        comp = Component(name, short_fmus(short_run)[name])
        comp.fmu.setupExperiment(startTime=0.0)
        comp.fmu.enterInitializationMode()
        comp.fmu.exitInitializationMode()
        return comp

    def steps(comp, inputs, k0, n):
        out = []
        for k in range(k0, k0 + n):
            comp.set_reals(inputs(k))
            comp.fmu.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
            out.append(comp.outputs())
        return out

    comp = start()
    try:
        steps(comp, nominal, 0, 50)
        saved, at_save = comp.fmu.getFMUstate(), comp.outputs()
        first = steps(comp, nominal, 50, 30)
        comp.fmu.setFMUstate(saved)
        assert comp.outputs() == at_save
        other = steps(comp, perturbed, 50, 30)
        assert other[-1] != first[-1]                     # the discarded pass went elsewhere
        comp.fmu.setFMUstate(saved)
        assert comp.outputs() == at_save
        assert steps(comp, nominal, 50, 30) == first
        blob = comp.fmu.serializeFMUstate(saved)
        comp.fmu.freeFMUstate(saved)
        assert [m for status, _, m in comp.log if status >= 2] == []
    finally:
        comp.close()
    fresh = start()
    try:
        state = fresh.fmu.deSerializeFMUstate(blob)
        fresh.fmu.setFMUstate(state)
        fresh.fmu.freeFMUstate(state)
        assert fresh.outputs() == at_save
        assert steps(fresh, nominal, 50, 30) == first
        assert [m for status, _, m in fresh.log if status >= 2] == []
    finally:
        fresh.close()


def test_build_after_running_fmus_in_this_process(short_run, tmp_path):
    """FMUs run in this process import pythonfmu from their own (later deleted) resources; a build
    afterwards must still use the installed pythonfmu and ship the wrapper binary."""
    import zipfile
    from dataclasses import replace

    from cosim import master
    from cosim.scenario import load_scenario
    from fmu_packaging.recipes import build_driver

    scenario = replace(load_scenario(short_run.parent / "scenario.toml"), t_end=0.1)
    fmus = {"gnt": short_run / "fmus/gnt/GNTVehicle.fmu", "powertrain": short_run / "fmus/powertrain/Powertrain.fmu",
            "driver": build_driver(short_run.parent / "driver.toml", tmp_path / "first", backend="python")}
    assert master.run(scenario, fmus, tmp_path / "r.csv", progress=False).completed
    built = build_driver(short_run.parent / "driver.toml", tmp_path / "driver", backend="python")
    names = zipfile.ZipFile(built).namelist()
    assert {"binaries/linux64/Driver.so", "binaries/linux64/Driver_pythonfmu.so"} <= set(names)
    rerun = master.run(scenario, {**fmus, "driver": built}, tmp_path / "r2.csv", progress=False)
    assert rerun.completed, rerun.message


TOP_SPEED_DRIVER = """
[cycle]
basis = "time"
x = [0.0, 3.0, 10.0]
speed_m_s = [0.0, 1.2, 1.2]
[route]
points = [[0.0, 0.0], [20.0, 0.0]]
""" + CONTROLLER_130KG


def test_a_drive_at_its_voltage_limit_warns_of_the_closure_and_iterated_steps_close_it(tmp_path):
    """The known case the closure warning is for (cosim/summary.py, CLOSURE_WARNING): the skid-steer husky
    geared 100:1 by a hand-made powertrain file (its drive inertia left at the 78.71:1 value, 0.37 kg m2; a
    study's variant would scale it, tests/test_variants.py) asked for 1.2 m/s, above its top speed (about
    1.0 m/s), holds its drives at the chopper's voltage limit, where torque falls with wheel speed at about
    eta G^2 kt^2 / Ra (62 N m s/rad); against the 0.46 kg m2 of the drive and wheels that is stable for steps
    below 7 ms, and at 10 ms the Gauss-Seidel coupling turns it into a torque alternating step by step: the
    run's energy closure is percents.
    gnt-cosim prints the warning and writes it to summary.json; three iterations a step close the run to the
    5 ms one (E_batt within 0.2 %, closure within 1e-4)."""
    from cosim import master
    from cosim.scenario import load_scenario
    from cosim.summary import summarize
    from powertrain.config import PRESET_DIR

    (tmp_path / "driver.toml").write_text(TOP_SPEED_DRIVER)
    geared = (PRESET_DIR / "husky_24V.toml").read_text().replace("ratio = 78.71", "ratio = 100.0", 1)
    assert "ratio = 100.0" in geared
    (tmp_path / "powertrain.toml").write_text(geared)
    path = tmp_path / "scenario.toml"
    path.write_text('[files]\nvehicle = "husky_G2T"\npowertrain = "powertrain.toml"\ndriver = "driver.toml"\n'
                    '[simulation]\nt_end_s = 10.0\nstep_s = 0.01\noutput_interval_s = 0.1\n')
    proc = gnt_cosim("run", path, "-o", tmp_path / "out", "--quiet", "--no-plots")
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((tmp_path / "out/summary.json").read_text())
    print("closure at 10 ms", summary["energy_closure_rel_error"], "E_batt", summary["E_batt_J"])
    assert summary["energy_closure_rel_error"] < -1e-2
    assert len(summary["warnings"]) == 1 and "simulation.iterations" in summary["warnings"][0]
    assert "gnt-cosim: warning: energy closure" in proc.stderr
    fmus = {name: next((tmp_path / "out/fmus" / name).glob("*.fmu")) for name in master.ORDER}
    scenario = load_scenario(path)
    fine, iterated = (summarize(run.final, run.initial) for run in (
        master.run(scenario, fmus, tmp_path / "fine.csv", progress=False, step=0.005),
        master.run(scenario, fmus, tmp_path / "iterated.csv", progress=False, iterations=3)))
    print("E_batt 5 ms", fine["E_batt_J"], "iterated 10 ms", iterated["E_batt_J"], "closures",
          fine["energy_closure_rel_error"], iterated["energy_closure_rel_error"])
    assert abs(fine["energy_closure_rel_error"]) < 1e-4 and abs(iterated["energy_closure_rel_error"]) < 1e-4
    assert iterated["E_batt_J"] == pytest.approx(fine["E_batt_J"], rel=2e-3)
    assert summary["E_batt_J"] > 1.01 * fine["E_batt_J"]            # the alternating torque's cost: percents
    assert fine["warnings"] == [] and iterated["warnings"] == []
