"""GNTVehicle.fmu as importers use it: validation, FMPy, a hand-written FMU2Slave loop,
step-size independence, state save/restore and reset, bad input, two FMUs in one process."""
from __future__ import annotations

import math
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from fmu_helpers import LoggedFMU, relative_difference, step_torques
from gnt_fmu import load_vehicle
from gnt_fmu.integration import Tolerances
from gnt_fmu.simulation import simulate


@pytest.fixture
def g1t(fmus):
    fmu = LoggedFMU(fmus["G1T"])
    yield fmu
    fmu.close()


def test_fmpy_validation_finds_no_problem(fmus):
    from fmpy.validation import validate_fmu

    for path in fmus.values():
        assert validate_fmu(str(path)) == []


def test_model_description_units_dependencies_and_structure(fmus):
    with zipfile.ZipFile(fmus["G2T"]) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
        names = z.namelist()
    scalars = root.find("ModelVariables").findall("ScalarVariable")
    index = {sv.get("name"): k + 1 for k, sv in enumerate(scalars)}
    units = {u.get("name") for u in root.find("UnitDefinitions")}
    for sv in scalars:
        real = sv.find("Real")
        if real is not None:
            assert real.get("unit") in units, sv.get("name")
            assert sv.get("description"), sv.get("name")
    by_name = {sv.get("name"): sv for sv in scalars}
    assert by_name["tau_r0"].find("Real").get("unit") == "N.m"
    assert by_name["tau_brake_r0"].find("Real").get("min") == "0.0"
    assert by_name["omega_r0"].find("Real").get("unit") == "rad/s"
    assert by_name["segment[2].m"].get("causality") == "parameter"
    assert by_name["segment[2].m"].find("Real").get("start") == "16"
    assert "segment[2].L" not in by_name and "segment[2].Lh" not in by_name     # structural
    for name in ("x2", "y2", "psi2", "beta2", "E_mech", "E_regen", "KE", "PE", "P_drag"):
        assert name in by_name
    deps = {int(u.get("index")): u.get("dependencies") for u in root.find("ModelStructure/Outputs")}
    assert deps[index["omega_r0"]] == "" and deps[index["x0"]] == "" and deps[index["KE"]] == ""
    assert deps[index["P_r0"]] == str(index["tau_r0"])
    assert deps[index["P_brake"]].split() == [str(index["tau_brake_r0"]), str(index["tau_brake_l0"])]
    initial = [int(u.get("index")) for u in root.find("ModelStructure/InitialUnknowns")]
    assert initial == sorted(deps)
    assert root.find("DefaultExperiment").get("stopTime") == "10.0"
    assert root.get("variableNamingConvention") == "flat"          # 0-based key paths, not arrays
    assert not any(sv.get("causality") == "local" for sv in scalars)  # the status channel is private
    cosim = root.find("CoSimulation").attrib
    assert cosim["canGetAndSetFMUstate"] == "true" and cosim["canSerializeFMUstate"] == "true"
    assert "binaries/linux64/GNTVehicle.so" in names and "binaries/linux64/GNTVehicle_pythonfmu.so" in names
    assert "documentation/index.html" in names and "resources/gnt_fmu_python.txt" in names


def test_unique_module_names_per_variant(fmus):
    modules = []
    for path in fmus.values():
        with zipfile.ZipFile(path) as z:
            modules.append(z.read("resources/slavemodule.txt").decode())
            packages = {n.split("/")[1] for n in z.namelist() if n.startswith("resources/gnt_fmu_") and n.count("/") > 1}
        assert len(packages) == 1 and packages.pop().endswith(modules[-1][-12:])
    assert modules[0] != modules[1] and all(m.startswith("gnt_vehicle_") for m in modules)


def test_simulate_fmu_equals_direct_simulation(fmus):
    from fmpy import simulate_fmu

    times = np.array([0.0, 2.0, 2.0, 5.0, 5.0, 10.0])
    tau_r = np.array([0.3, 0.3, 0.35, 0.35, 0.1, 0.1])
    tau_l = np.array([0.3, 0.3, 0.3, 0.3, 0.15, 0.15])
    signals = np.array(list(zip(times, tau_r, tau_l)), dtype=[("time", float), ("tau_r0", float), ("tau_l0", float)])
    res = simulate_fmu(str(fmus["G1T"]), stop_time=10.0, output_interval=0.01, input=signals)
    direct = simulate(load_vehicle("G1T"), lambda t: step_torques(t)[0], lambda t: step_torques(t)[1],
                      t_end=10.0, dt_out=0.5)
    for name in ("x0", "y0", "psi0", "x1", "y1", "omega_r0", "omega_l0", "E_mech", "KE"):
        assert res[name][-1] == pytest.approx(direct[name][-1], rel=1e-6, abs=1e-9), name


def test_step_size_independence(fmus):
    """Piecewise-constant torques: every output at t = 10 s with 1 ms and 50 ms steps agrees to round-off
    (README): while the inputs are held, one DOP853 integration runs on across communication points and
    the points are read from its dense output, so only the interpolation's round-off differs."""
    results = {}
    for h in (0.001, 0.05):
        fmu = LoggedFMU(fmus["G1T"])
        fmu.initialize()
        results[h] = fmu.run(10.0, h, step_torques)
        fmu.close()
    # measured 2.0e-15 (psi1; largest absolute difference 1.4e-14 J in KE) at 7498880; the library
    # Stepper restarted at every 1 ms point instead (no dense output) differs by 3.1e-8
    assert relative_difference(results[0.001], results[0.05], results[0.05]) < 2e-14
    assert results[0.05]["psi0"] != 0.0 and results[0.05]["E_mech"] > 0.1


def test_hand_loop_equals_direct_simulation(g1t):
    g1t.initialize()
    out = g1t.run(10.0, 0.01, step_torques)
    direct = simulate(load_vehicle("G1T"), lambda t: step_torques(t)[0], lambda t: step_torques(t)[1],
                      t_end=10.0, dt_out=1.0)
    for name in g1t.outputs:
        assert out[name] == pytest.approx(direct[name][-1], rel=1e-6, abs=1e-9), name


def test_state_save_restore_gives_identical_outputs(g1t):
    g1t.initialize()
    g1t.run(3.0, 0.01, step_torques)
    state = g1t.fmu.getFMUstate()
    first = g1t.run(6.0, 0.01, step_torques, t0=3.0)
    g1t.fmu.setFMUstate(state)
    again = g1t.run(6.0, 0.01, step_torques, t0=3.0)
    assert first == again
    # serialized into bytes and restored into a fresh instance of the same FMU
    g1t.fmu.setFMUstate(state)
    blob = g1t.fmu.serializeFMUstate(state)
    g1t.fmu.freeFMUstate(state)
    fresh = LoggedFMU(g1t.path, instance_name="fresh")
    fresh.initialize()
    restored = fresh.fmu.deSerializeFMUstate(blob)
    fresh.fmu.setFMUstate(restored)
    assert fresh.run(6.0, 0.01, step_torques, t0=3.0) == first
    fresh.close()


def test_reset_returns_to_start_values(g1t):
    g1t.initialize()
    start = g1t.get(["segment[1].m", "x1", "omega_r0"])
    g1t.fmu.reset()
    g1t.initialize(parameters={"segment[1].m": 30.0})
    g1t.run(2.0, 0.05, step_torques)
    assert g1t.get(["omega_r0"])["omega_r0"] > 1.0
    g1t.fmu.reset()
    assert g1t.get(["segment[1].m"])["segment[1].m"] == 16.0
    g1t.initialize()
    after = g1t.get(["segment[1].m", "x1", "omega_r0"])
    assert after == start == {"segment[1].m": 16.0, "x1": -0.45, "omega_r0": 0.0}


def test_parameter_changes_the_dynamics(g1t):
    g1t.initialize(parameters={"segment[1].m": 48.0, "terrain.mu_rr[0]": 0.0})
    heavy = g1t.run(5.0, 0.05, lambda t: (0.3, 0.3))
    direct = simulate(_heavier(load_vehicle("G1T")), 0.3, 0.3, t_end=5.0, dt_out=1.0)
    assert heavy["v0"] == pytest.approx(direct["v0"][-1], rel=1e-7)


def _heavier(vehicle):
    from dataclasses import replace

    segments = list(vehicle.segments)
    segments[1] = replace(segments[1], m=48.0)
    return replace(vehicle, segments=tuple(segments))


def test_two_fmus_in_one_process_are_independent(fmus):
    a, b = LoggedFMU(fmus["G1T"], "a"), LoggedFMU(fmus["G2T"], "b")
    a2 = LoggedFMU(fmus["G1T"], "a2")
    for fmu in (a, b, a2):
        fmu.initialize()
    for k in range(200):
        t = 0.02 * k
        for fmu, torque in ((a, (0.3, 0.32)), (b, (0.3, 0.32)), (a2, (0.5, 0.5))):
            fmu.set_inputs(tau_r0=torque[0], tau_l0=torque[1])
            fmu.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=0.02)
    for fmu, preset, torque in ((a, "G1T", (0.3, 0.32)), (b, "G2T", (0.3, 0.32)), (a2, "G1T", (0.5, 0.5))):
        direct = simulate(load_vehicle(preset), *torque, t_end=4.0, dt_out=1.0)
        assert fmu.get(["x0"])["x0"] == pytest.approx(direct["x0"][-1], rel=1e-6)
        assert fmu.get(["y0"])["y0"] == pytest.approx(direct["y0"][-1], rel=1e-6, abs=1e-9)
    assert "x2" in b.outputs and "x2" not in a.outputs
    for fmu in (a, b, a2):
        fmu.close()


# ------------------------------------------------------------------ bad input
def status_of(call):
    with pytest.raises(FMICallException) as info:
        call()
    return info.value.status


GOOD_INPUTS = dict(tau_r0=0.3, tau_l0=0.32, tau_brake_r0=0.0, tau_brake_l0=0.05, slope_x=0.01, slope_y=-0.02)


def step_good(fmu, t0: float, n: int, h: float = 0.1):
    for k in range(n):
        fmu.set_inputs(**GOOD_INPUTS)
        fmu.fmu.doStep(currentCommunicationPoint=t0 + k * h, communicationStepSize=h)


@pytest.mark.parametrize("inputs, message, feedthrough", [
    ({"tau_r0": math.nan}, "input tau_r0 = nan: must be finite", "P_r0"),
    ({"tau_l0": math.inf}, "input tau_l0 = inf: must be finite", "P_l0"),
    ({"tau_brake_r0": -1.0}, "input tau_brake_r0 = -1 N.m: below its bound min = 0 N.m", "P_brake"),
    ({"slope_x": math.nan}, "input slope_x = nan: must be finite", "PE"),
    ({"slope_y": math.nan}, "input slope_y = nan: must be finite", "P_grav"),
])
def test_bad_inputs_return_error_with_message_even_with_logging_off(fmus, g1t, inputs, message, feedthrough):
    """fmi2Error from fmi2DoStep naming the input, the step not taken, an output with direct feedthrough
    of it an fmi2Error naming it; then good inputs continue exactly as in an instance that never saw it."""
    g1t.initialize()
    step_good(g1t, 0.0, 10)
    before = g1t.get(["x0", "y0", "psi0", "psi1", "omega_r0", "omega_l0", "KE", "E_mech"])
    g1t.set_inputs(**inputs)
    assert status_of(lambda: g1t.fmu.doStep(currentCommunicationPoint=1.0, communicationStepSize=0.1)) == 3
    assert any(message in m for m in g1t.errors()), g1t.messages
    assert g1t.get(list(before)) == before                 # the bad step was not taken (states readable)
    assert g1t.fmu.getRealStatus(2) == pytest.approx(1.0)  # fmi2LastSuccessfulTime
    name = next(iter(inputs))
    assert status_of(lambda: g1t.get([feedthrough])) == 3
    assert any(f"output {feedthrough} depends directly on input {name}" in m for m in g1t.errors()), g1t.messages
    step_good(g1t, 1.0, 1)                                 # good input again: it goes on
    assert g1t.fmu.getRealStatus(2) == pytest.approx(1.1)
    clean = LoggedFMU(fmus["G1T"], instance_name="clean")
    try:
        clean.initialize()
        step_good(clean, 0.0, 11)
        expected = clean.get()
    finally:
        clean.close()
    after = g1t.get()
    # the refused step leaves the integrator untouched: equal to an undisturbed instance (measured: identical)
    assert relative_difference(after, expected, expected) < 1e-12
    assert after["PE"] != 0.0 and after["P_grav"] != 0.0 and after["y0"] != 0.0   # slopes and turn acted


def test_impossible_parameter_fails_initialization(g1t):
    g1t.fmu.setupExperiment(startTime=0.0)
    g1t.fmu.enterInitializationMode()
    g1t.fmu.setReal([g1t.vr["segment[1].m"]], [-1.0])
    assert status_of(g1t.fmu.exitInitializationMode) == 3
    assert any("segment[1].m = -1: must be > 0" in m for m in g1t.errors()), g1t.messages
    assert status_of(lambda: g1t.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.1)) == 3


def test_fixed_parameter_cannot_change_while_stepping(g1t):
    g1t.initialize()
    assert status_of(lambda: g1t.fmu.setReal([g1t.vr["segment[0].m"]], [20.0])) == 3
    assert any("segment[0].m: a fixed parameter can only be set before" in m for m in g1t.errors())


def test_jackknife_returns_discard_and_reports_time_joint_angle(g1t):
    g1t.initialize(parameters={"initial.psi[1]": 0.05, "initial.omega_r0": -10.0, "initial.omega_l0": -10.0,
                               "model.jackknife_limit": 0.8})
    status = None
    for k in range(1000):
        g1t.set_inputs(tau_r0=-0.2, tau_l0=-0.2)
        try:
            g1t.fmu.doStep(currentCommunicationPoint=0.1 * k, communicationStepSize=0.1)
        except FMICallException as exc:
            status = exc.status
            break
    assert status == 2
    assert any("jackknife at t = " in m and "|beta1| = 0.8 rad" in m for s, _, m in g1t.messages if s == 2)
    assert g1t.fmu.getBooleanStatus(3) == 1              # fmi2Terminated
    t_last = g1t.fmu.getRealStatus(2)                    # fmi2LastSuccessfulTime
    assert 0.1 * k <= t_last < 0.1 * (k + 1)
    assert abs(abs(g1t.get(["beta1"])["beta1"]) - 0.8) < 1e-9



def test_wrong_value_references_are_errors_not_fatal(g1t):
    g1t.initialize()
    assert status_of(lambda: g1t.fmu.getBoolean([0])) == 3
    assert status_of(lambda: g1t.fmu.setInteger([5], [1])) == 3
    assert status_of(lambda: g1t.fmu.getReal([99999])) == 3
    assert status_of(lambda: g1t.fmu.getInteger([5])) == 3
    g1t.run(0.5, 0.1, lambda t: (0.3, 0.3))                # the instance is still usable
    assert g1t.get(["v0"])["v0"] > 0


def test_output_request_with_bad_parameter_in_initialization_mode(g1t):
    g1t.fmu.setupExperiment(startTime=0.0)
    g1t.fmu.enterInitializationMode()
    g1t.fmu.setReal([g1t.vr["segment[1].m"]], [-1.0])
    assert status_of(lambda: g1t.fmu.getReal([g1t.vr["x0"]])) == 3
    g1t.fmu.setReal([g1t.vr["segment[1].m"]], [16.0])       # fixed: the next calls are fine
    assert g1t.fmu.getReal([g1t.vr["x1"]]) == [-0.45]
    g1t.fmu.exitInitializationMode()


def test_impossible_tolerance_parameter_is_rejected_even_with_master_tolerance(g1t):
    g1t.fmu.setupExperiment(tolerance=1e-8, startTime=0.0)
    g1t.fmu.enterInitializationMode()
    g1t.fmu.setReal([g1t.vr["integrator.rtol"]], [5.0])
    assert status_of(g1t.fmu.exitInitializationMode) == 3
    assert any("integrator.rtol = 5.0: must be in (0, 1)" in m for m in g1t.errors()), g1t.messages


def test_resource_location_forms(fmus):
    """FMI 2.0: file URIs with and without the authority component; each form's instance simulates the
    preset exactly as the direct simulation does (both at rtol 1e-12, so only round-off separates them)."""
    tight = {"integrator.rtol": 1e-12, "integrator.atol": 1e-13}
    direct = simulate(load_vehicle("G1T"), 0.3, 0.32, t_end=1.0, dt_out=1.0,
                      tolerances=Tolerances(rtol=1e-12, atol=1e-13))
    expected = {name: direct[name][-1] for name in direct.columns}
    results = []
    for form in ("file:{path}", "file://localhost{path}", "file://{path}"):
        fmu = LoggedFMU(fmus["G1T"], instance_name="uri", resource_form=form)
        try:
            fmu.initialize(parameters=tight)
            results.append(fmu.run(1.0, 0.1, lambda t: (0.3, 0.32)))
        finally:
            fmu.close()
        # measured 1.1e-11 (y1 = -1.2e-3 m; largest absolute difference 1.8e-14) at 7498880
        assert relative_difference(results[-1], expected, expected, floor=1e-6) < 1e-9, form
    assert results[0] == results[1] == results[2]
    assert results[0]["v0"] == pytest.approx(0.186279, rel=1e-5) and results[0]["y0"] < -1e-3   # it moved, turning


def test_three_hundred_instantiations_in_one_process(fmus, tmp_path):
    """pythonfmu's class lookup drops a reference to the slave module's namespace at every instantiation
    (README): the generated slave gives it back. 300 instantiations and frees, the first 150 while
    another instance lives (the wrapper stays loaded), the rest alone (it is unloaded and reloaded);
    every third one initializes and steps; the last simulates exactly as the first."""
    from fmpy import extract
    from fmpy.fmi2 import FMU2Slave

    from cosim.master import recording_callbacks

    first = LoggedFMU(fmus["G1T"], instance_name="first")
    first.initialize()
    reference = first.run(1.0, 0.1, step_torques)
    unzipped = extract(str(fmus["G1T"]), unzipdir=str(tmp_path / "unzipped"))  # one copy for the loop:
    log: list = []                                                              # the unzip, not the
    callbacks = recording_callbacks(log)                                        # instantiation, is slow
    vr = first.vr
    x_after_step = set()
    for k in range(1, 299):
        slave = FMU2Slave(guid=first.md.guid, unzipDirectory=unzipped,
                          modelIdentifier=first.md.coSimulation.modelIdentifier, instanceName=f"n{k}")
        slave.instantiate(callbacks=callbacks)
        if k % 3 == 0:
            slave.setupExperiment(startTime=0.0)
            slave.enterInitializationMode()
            slave.exitInitializationMode()
            slave.setReal([vr["tau_r0"], vr["tau_l0"]], [0.3, 0.3])
            slave.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.1)
            x_after_step.add(slave.getReal([vr["x0"]])[0])
        slave.freeInstance()
        if k == 150:
            first.close()
    assert [m for m in log if m[0] >= 1] == []                    # no warning, no error
    assert len(x_after_step) == 1 and x_after_step.pop() > 0     # every stepped instance alike
    last = LoggedFMU(fmus["G1T"], instance_name="last")          # the 300th
    try:
        last.initialize()
        assert last.run(1.0, 0.1, step_torques) == reference
    finally:
        last.close()


def test_restored_jackknife_state_stays_terminated(fmus):
    a = LoggedFMU(fmus["G1T"], "a")
    a.initialize(parameters={"initial.psi[1]": 0.05, "initial.omega_r0": -10.0, "initial.omega_l0": -10.0,
                             "model.jackknife_limit": 0.8})
    with pytest.raises(FMICallException):
        for k in range(1000):
            a.set_inputs(tau_r0=-0.2, tau_l0=-0.2)
            a.fmu.doStep(currentCommunicationPoint=0.1 * k, communicationStepSize=0.1)
    blob = a.fmu.serializeFMUstate(a.fmu.getFMUstate())
    b = LoggedFMU(fmus["G1T"], "b")
    b.initialize()
    b.fmu.setFMUstate(b.fmu.deSerializeFMUstate(blob))
    assert b.fmu.getBooleanStatus(3) == 1
    for fmu in (a, b):
        fmu.close()
