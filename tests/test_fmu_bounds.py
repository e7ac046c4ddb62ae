"""Every FMU under hostile input: declared bounds, named errors in bounded time, no internal errors,
outputs without feedthrough keep the last valid state, serialized states that say what they are."""
from __future__ import annotations

import math
import time
import xml.etree.ElementTree as ET
import zipfile

import pytest
from fmpy.fmi1 import FMICallException

from fmu_helpers import LoggedFMU


def status_of(call):
    try:
        call()
    except FMICallException as exc:
        return exc.status
    return 0


def declared(path):
    with zipfile.ZipFile(path) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    return [(v.get("name"), v.get("causality"), v.find("Real")) for v in root.iter("ScalarVariable")]


@pytest.fixture(scope="module")
def all_fmus(fmus, pt_fmus, driver_fmu):
    return {"GNTVehicle": fmus["G2T"], "Powertrain": pt_fmus["husky_24V"], "Powertrain (lumped)":
            pt_fmus["lumped_chain"], "Driver": driver_fmu}


def test_every_real_input_and_parameter_declares_physical_bounds(all_fmus):
    for kind, path in all_fmus.items():
        for name, causality, real in declared(path):
            if causality in ("input", "parameter") and real is not None:
                low, high = real.get("min"), real.get("max")
                assert low is not None and high is not None, f"{kind}: {name} has no min/max"
                assert float(low) < float(high), f"{kind}: {name}"
                start = real.get("start")
                if start is not None:
                    assert float(low) <= float(start) <= float(high), f"{kind}: {name} start {start}"


@pytest.mark.parametrize("kind, name, value, message", [
    ("GNTVehicle", "tau_r0", 1e308, "input tau_r0 = 1e+308 N.m: above its bound max = 100000 N.m"),
    ("GNTVehicle", "slope_y", -50.0, "input slope_y = -50: below its bound min = -10"),
    ("Powertrain", "omega_r0", 1e200, "input omega_r0 = 1e+200 rad/s: above its bound max = 1000 rad/s"),
    ("Powertrain", "omega_l0", 1e308, "input omega_l0 = 1e+308 rad/s: above its bound max = 1000 rad/s"),
    ("Powertrain", "tau_cmd_l", -math.inf, "input tau_cmd_l = -inf: must be finite"),
    ("Driver", "v0", 1e308, "input v0 = 1e+308 m/s: above its bound max = 1000 m/s"),
    ("Driver", "x0", math.nan, "input x0 = nan: must be finite"),
])
def test_input_beyond_its_bound_is_a_named_error_in_bounded_time(all_fmus, kind, name, value, message):
    fmu = LoggedFMU(all_fmus[kind])
    fmu.initialize()
    fmu.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.01)
    before = fmu.get()
    fmu.set_inputs(**{name: value})
    start = time.perf_counter()
    assert status_of(lambda: fmu.fmu.doStep(currentCommunicationPoint=0.01, communicationStepSize=0.01)) == 3
    assert time.perf_counter() - start < 1.0
    assert any(message in m for m in fmu.errors()), fmu.messages
    assert not any("internal error" in m for _, _, m in fmu.messages)
    assert fmu.fmu.getRealStatus(2) == pytest.approx(0.01)          # the step was not taken
    fmu.set_inputs(**{name: 0.0})
    assert fmu.get() == before
    fmu.fmu.doStep(currentCommunicationPoint=0.01, communicationStepSize=0.01)   # and it goes on
    assert all(math.isfinite(v) for v in fmu.get().values())
    fmu.close()


def test_bad_input_keeps_state_outputs_and_fails_feedthrough_outputs(fmus):
    """Outputs without direct feedthrough keep reading the last valid state; an output that depends
    directly on a bad input is an fmi2Error naming that input (never an internal error)."""
    fmu = LoggedFMU(fmus["G2T"])
    fmu.initialize()
    fmu.run(0.5, 0.1, lambda t: (1.0, 1.0))
    state_outputs = fmu.get(["x0", "v0", "E_mech"])
    power = fmu.get(["P_r0"])
    fmu.set_inputs(tau_r0=math.nan)
    assert fmu.get(["x0", "v0", "E_mech"]) == state_outputs
    assert status_of(lambda: fmu.fmu.getReal([fmu.vr["P_r0"]])) == 3
    assert any("output P_r0 depends directly on input tau_r0 = nan: must be finite" in m for m in fmu.errors())
    fmu.set_inputs(tau_r0=1.0)
    assert fmu.get(["P_r0"]) == power
    fmu.set_inputs(tau_r0=1e308)
    assert status_of(lambda: fmu.fmu.getReal([fmu.vr["P_mech"]])) == 3
    assert any("P_mech depends directly on input tau_r0 = 1e+308 N.m: above its bound" in m for m in fmu.errors())
    assert not any("internal error" in m for _, _, m in fmu.messages)
    fmu.close()


@pytest.mark.parametrize("kind, name, value, message", [
    ("GNTVehicle", "segment[0].m", 1e308, "parameter segment[0].m = 1e+308 kg: above its bound max = 1e+06 kg"),
    ("GNTVehicle", "initial.omega_r0", -1e5, "initial.omega_r0 = -100000 rad/s: below its bound min = -1000"),
    ("GNTVehicle", "segment[1].m", -1.0, "parameter segment[1].m = -1: must be > 0"),      # the file's message
    ("Powertrain", "motor.Ra_ohm", 1e9, "motor.Ra_ohm = 1000000000: must be <= 1000"),
    ("Driver", "controller.mass_kg", 1e300, "controller.mass_kg = 1e+300: must lie in [0, 10000000]"),
])
def test_parameter_beyond_its_bound_fails_initialization_with_its_name(all_fmus, kind, name, value, message):
    fmu = LoggedFMU(all_fmus[kind])
    fmu.fmu.setupExperiment(startTime=0.0)
    fmu.fmu.enterInitializationMode()
    fmu.fmu.setReal([fmu.vr[name]], [value])
    assert status_of(fmu.fmu.exitInitializationMode) == 3
    assert any(message in m for m in fmu.errors()), fmu.messages
    assert sum(name in m for m in fmu.errors()) == 1               # one message per problem
    assert not any("internal error" in m for _, _, m in fmu.messages)
    fmu.close()


def test_garbage_and_foreign_states_are_named_errors(fmus):
    g2t = LoggedFMU(fmus["G2T"], "g2t")
    g2t.initialize()
    g2t.run(0.2, 0.1, lambda t: (1.0, 1.0))
    assert status_of(lambda: g2t.fmu.deSerializeFMUstate(b"garbage, not a state")) == 3
    assert any("fmi2DeSerializeFMUstate: the 20 bytes are not a state serialized by a GNTVehicle FMU" in m
               for m in g2t.errors()), g2t.messages
    g1t = LoggedFMU(fmus["G1T"], "g1t")
    g1t.initialize()
    blob = g1t.fmu.serializeFMUstate(g1t.fmu.getFMUstate())
    assert bytes(blob[:27]) == b"gnt-fmu state 1 GNTVehicle "
    foreign = g2t.fmu.deSerializeFMUstate(blob)          # a GNTVehicle state, of another build
    assert status_of(lambda: g2t.fmu.setFMUstate(foreign)) == 3
    assert any("are not a state of this GNTVehicle build" in m for m in g2t.errors()), g2t.messages
    damaged = bytearray(g2t.fmu.serializeFMUstate(g2t.fmu.getFMUstate()))
    damaged[-5:] = b"#####"
    assert status_of(lambda: g2t.fmu.setFMUstate(g2t.fmu.deSerializeFMUstate(bytes(damaged)))) == 3
    assert any("the serialized state is damaged" in m for m in g2t.errors())
    assert not any(s == 4 or "atal" in m for s, _, m in g2t.messages)      # never Fatal
    assert g2t.run(0.4, 0.1, lambda t: (1.0, 1.0), t0=0.2)["x0"] > 0   # the instance goes on
    for fmu in (g1t, g2t):
        fmu.close()


def test_non_finite_step_size_is_an_error(fmus):
    fmu = LoggedFMU(fmus["G1T"])
    fmu.initialize()
    for h in (math.nan, math.inf, -0.1, 0.0):
        assert status_of(lambda: fmu.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=h)) == 3
    assert any("communicationStepSize = nan s: must be finite and > 0" in m for m in fmu.errors())
    fmu.close()


def test_feedthrough_outputs_follow_a_valid_input_at_once(fmus, driver_fmu):
    """A valid input is seen by the outputs that depend on it directly before the next step (P_r0 =
    tau_r0 omega_r0), and the driver's command before its first step comes from the inputs as set."""
    fmu = LoggedFMU(fmus["G2T"])
    fmu.initialize({"initial.omega_r0": 2.0})
    fmu.set_inputs(tau_r0=1.0)
    assert fmu.get(["P_r0"])["P_r0"] == 2.0
    fmu.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.01)
    fmu.set_inputs(tau_r0=3.0)
    out = fmu.get(["P_r0", "omega_r0"])
    assert out["P_r0"] == 3.0 * out["omega_r0"]
    fmu.close()
    from gnt_driver.model import Driver
    from gnt_driver.config import load_driver
    from cosim.scenario import load_scenario

    driver = LoggedFMU(driver_fmu)
    driver.initialize()
    measured = {"v0": 0.3, "w0": 0.01, "x0": 0.5, "y0": -0.2, "psi0": 0.1}
    driver.set_inputs(**measured)
    model = Driver(load_driver(load_scenario().driver))
    expected = model.command(0.3, 0.5, -0.2, 0.1, 0.01)
    assert (driver.get(["tau_cmd_r"])["tau_cmd_r"], driver.get(["tau_cmd_l"])["tau_cmd_l"]) == expected
    driver.close()
