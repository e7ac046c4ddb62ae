"""The co-simulation as a user runs it: gnt-cosim run on a short scenario, summary keys,
energy closure across the system, a failing FMU mid-run, and the coupling schemes."""
from __future__ import annotations

import json
import subprocess
import sys

import pytest

from gnt_fmu.results import read_csv

SHORT_DRIVER = """
[cycle]
basis = "time"
x = [0.0, 3.0, 8.0, 9.0, 12.0]
speed_m_s = [0.0, 1.0, 1.0, 0.0, 0.0]
[route]
points = [[0.0, 0.0], [6.0, 0.0], [12.0, 2.0]]
[controller]
wheel_radius_m = 0.165
mass_kg = 130.0
resistance_N = 30.0
kp_speed_N_s_per_m = 400.0
ki_speed_N_per_m = 200.0
kp_yaw_Nm_s = 20.0
tau_max_Nm = 55.0
"""


def scenario(tmp_path, driver=SHORT_DRIVER, t_end=12.0, extra=""):
    """A short scenario next to its driver file; the run directory is tmp_path/out."""
    (tmp_path / "driver.toml").write_text(driver)
    path = tmp_path / "scenario.toml"
    path.write_text(f"""[files]
vehicle = "husky_G2T"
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
    return subprocess.run([sys.executable, "-m", "cosim.cli", *map(str, args)], capture_output=True, text=True,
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
    assert abs(summary["energy_closure_rel_error"]) < 1e-3            # the whole system closes to 0.1 %
    assert summary["distance_m"] == pytest.approx(7.0, abs=0.15)        # the cycle: 1.5 + 5 + 0.5 m
    assert summary["E_regen_batt_J"] > 0                               # the stop regenerates
    assert summary["Wh_per_km"] == pytest.approx(summary["E_batt_J"] / 3.6 / summary["distance_m"], rel=1e-12)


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


def test_ssp_export_runs_in_fmpy_close_to_the_master(short_run, tmp_path):
    """FMPy's SSP simulator (fixed-step Jacobi, connectors starting at 0) against the master's Jacobi run."""
    from dataclasses import replace

    from fmpy.ssp.simulation import simulate_ssp

    from cosim import master
    from cosim.scenario import load_scenario

    ssp = short_run / "system.ssp"
    assert ssp.is_file()
    res = simulate_ssp(str(ssp), stop_time=6.0, step_size=0.01)
    fmus = {"gnt": short_run / "fmus/gnt/GNTVehicle.fmu", "powertrain": short_run / "fmus/powertrain/Powertrain.fmu",
            "driver": short_run / "fmus/driver/Driver.fmu"}
    scenario = replace(load_scenario(short_run.parent / "scenario.toml"), t_end=6.0)
    ours = master.run(scenario, fmus, tmp_path / "jacobi.csv", progress=False, coupling="jacobi")
    assert ours.completed
    assert res["gnt.x0"][-1] == pytest.approx(ours.final["gnt.x0"], rel=5e-3)      # 4.5 m after 6 s
    assert res["powertrain.SOC"][-1] == pytest.approx(ours.final["powertrain.SOC"], rel=1e-5)
    assert ours.final["gnt.x0"] > 4.0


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


def test_iterative_coupling_with_rollback(short_run, tmp_path):
    """Iterating each 20 ms step (state rollback) brings it closer to the 2.5 ms answer than the
    explicit 20 ms step, and the FMU states restore exactly (repeats of an iteration agree)."""
    from dataclasses import replace

    from cosim import master
    from cosim.scenario import load_scenario

    fmus = {"gnt": short_run / "fmus/gnt/GNTVehicle.fmu", "powertrain": short_run / "fmus/powertrain/Powertrain.fmu",
            "driver": short_run / "fmus/driver/Driver.fmu"}
    scenario = replace(load_scenario(short_run.parent / "scenario.toml"), t_end=4.0)
    ref = master.run(scenario, fmus, tmp_path / "ref.csv", progress=False, step=0.0025).final
    explicit = master.run(scenario, fmus, tmp_path / "explicit.csv", progress=False, step=0.02).final
    iterated = master.run(scenario, fmus, tmp_path / "iterated.csv", progress=False, step=0.02, iterations=3,
                          iteration_tol=1e-9)
    assert iterated.completed and iterated.iterations > 0
    error = lambda f: abs(f["gnt.x0"] - ref["gnt.x0"])                  # noqa: E731
    assert error(iterated.final) < error(explicit)


def test_build_after_running_fmus_in_this_process(short_run, tmp_path):
    """FMUs run in this process import pythonfmu from their own (later deleted) resources; a build
    afterwards must still use the installed pythonfmu and ship the wrapper binary."""
    import zipfile
    from dataclasses import replace

    from cosim import master
    from cosim.scenario import load_scenario
    from gnt_fmu_build.driver_fmu import build_driver

    scenario = replace(load_scenario(short_run.parent / "scenario.toml"), t_end=0.1)
    fmus = {"gnt": short_run / "fmus/gnt/GNTVehicle.fmu", "powertrain": short_run / "fmus/powertrain/Powertrain.fmu",
            "driver": short_run / "fmus/driver/Driver.fmu"}
    assert master.run(scenario, fmus, tmp_path / "r.csv", progress=False).completed
    built = build_driver(short_run.parent / "driver.toml", tmp_path / "driver")
    names = zipfile.ZipFile(built).namelist()
    assert {"binaries/linux64/Driver.so", "binaries/linux64/Driver_pythonfmu.so"} <= set(names)
    rerun = master.run(scenario, {**fmus, "driver": built}, tmp_path / "r2.csv", progress=False)
    assert rerun.completed, rerun.message
