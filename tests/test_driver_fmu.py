"""Driver.fmu (the default scenario's driver): its outputs against the Python model cosim.driver.Driver
stepped the same way, and its state saved and restored bit for bit (also serialized into a fresh
instance), closed around a toy vehicle so that the driver goes through its branches: start, cruise,
turns by pure pursuit, stops with braking, the speed loop saturated (a blocked vehicle) and the cycle's
end."""
from __future__ import annotations

import dataclasses
import math

import pytest

from fmu_helpers import LoggedFMU

H = 0.05                                   # communication step [s]
REALS = ("tau_cmd_r", "tau_cmd_l", "v_ref", "distance")
BLOCKED = (40.0, 44.0)                     # the vehicle is held at rest (the cycle asks for 1 m/s)


class ToyVehicle:
    """A unicycle driven by the two torque requests (wheel radius 0.165 m, 130 kg, 30 N rolling)."""

    def __init__(self):
        self.v = self.w = self.x = self.y = self.psi = 0.0

    def measurements(self) -> dict:
        return {"v0": self.v, "w0": self.w, "x0": self.x, "y0": self.y, "psi0": self.psi}

    def step(self, t: float, tau_r: float, tau_l: float) -> None:
        force = (tau_r + tau_l) / 0.165 - (30.0 if self.v > 0.0 else 0.0)
        self.v = 0.0 if BLOCKED[0] <= t < BLOCKED[1] else max(self.v + H * force / 130.0, 0.0)
        self.w += H * 0.25 * (tau_r - tau_l)
        self.psi += H * self.w
        self.x += H * self.v * math.cos(self.psi)
        self.y += H * self.v * math.sin(self.psi)


def outputs(fmu: LoggedFMU) -> dict:
    values = fmu.get(REALS)
    values["cycle_done"] = bool(fmu.fmu.getBoolean([fmu.vr["cycle_done"]])[0])
    return values


def fmu_step(fmu: LoggedFMU, k: int, u: dict) -> dict:
    fmu.set_inputs(**u)
    fmu.fmu.doStep(currentCommunicationPoint=k * H, communicationStepSize=H)
    return outputs(fmu)


def python_step(driver, u: dict) -> dict:
    """What Driver.fmu does in fmi2DoStep (cosim/driver_fmu_slave.py), on the Python model."""
    command = driver.command(u["v0"], u["x0"], u["y0"], u["psi0"], u["w0"])
    driver.advance(H, u["v0"])
    v_ref, _ = driver.reference_speed(driver.state.time, driver.state.distance)
    return {"tau_cmd_r": command[0], "tau_cmd_l": command[1], "v_ref": v_ref, "distance": driver.state.distance,
            "cycle_done": bool(driver.state.finished)}


def closed_loop(fmu: LoggedFMU, k0: int, n: int, vehicle: ToyVehicle, python=None):
    """n steps from step k0 with the toy vehicle in the loop: (inputs, FMU outputs, largest FMU-Python
    difference, with the Python model when given)."""
    inputs, outs, worst = [], [], 0.0
    for k in range(k0, k0 + n):
        u = vehicle.measurements()
        out = fmu_step(fmu, k, u)
        if python is not None:
            ref = python_step(python, u)
            assert out["cycle_done"] == ref["cycle_done"], k * H
            worst = max([worst] + [abs(out[c] - ref[c]) / max(1.0, abs(ref[c])) for c in REALS])
        inputs.append(u)
        outs.append(out)
        vehicle.step(k * H, out["tau_cmd_r"], out["tau_cmd_l"])
    return inputs, outs, worst


@pytest.fixture
def driver_spec():
    from gnt_driver.config import load_driver
    from cosim.scenario import load_scenario

    return load_driver(load_scenario().driver)


@pytest.mark.parametrize("parameters, fields", [
    ({}, {}),
    ({"controller.kp_speed_N_s_per_m": 250.0, "controller.tau_max_Nm": 40.0, "controller.lookahead_min_m": 2.5},
     {"kp_speed": 250.0, "tau_max": 40.0, "lookahead_min": 2.5}),
], ids=["file", "parameters"])
def test_outputs_equal_the_python_driver(driver_fmu, driver_spec, parameters, fields):
    """The whole 200 s cycle (and 1 s past its end) at 50 ms: every output equal to the Python model
    to 1e-12 (relative above 1); with controller gains set as FMU parameters as well."""
    from gnt_driver.model import Driver

    python = Driver(dataclasses.replace(driver_spec, **fields))
    fmu = LoggedFMU(driver_fmu, "driver")
    try:
        fmu.initialize(parameters=parameters)
        initial = outputs(fmu)                 # before the first step: the command for the start values (0)
        command = python.command(0.0, 0.0, 0.0, 0.0, 0.0)
        assert initial == {"tau_cmd_r": command[0], "tau_cmd_l": command[1], "v_ref": 0.0, "distance": 0.0,
                           "cycle_done": False}
        vehicle = ToyVehicle()
        n = int(round(201.0 / H))
        _, outs, worst = closed_loop(fmu, 0, n, vehicle, python)
        assert worst <= 1e-12                                  # measured: 0.0 (the same arithmetic)
        assert fmu.errors() == []
    finally:
        fmu.close()
    # the run went through the driver's branches (else the comparison says little)
    tau = [max(abs(o["tau_cmd_r"]), abs(o["tau_cmd_l"])) for o in outs]
    tau_max = fields.get("tau_max", driver_spec.tau_max)
    blocked = [o for k, o in enumerate(outs) if BLOCKED[0] <= k * H < BLOCKED[1]]
    assert max(max(abs(o["tau_cmd_r"]), abs(o["tau_cmd_l"])) for o in blocked) == tau_max   # saturated
    assert max(tau) == tau_max and min(min(o["tau_cmd_r"], o["tau_cmd_l"]) for o in outs) < -1.0   # braking
    assert min(o["tau_cmd_r"] - o["tau_cmd_l"] for o in outs) < -0.5 < 0.5 < max(
        o["tau_cmd_r"] - o["tau_cmd_l"] for o in outs)                                      # turns both ways
    assert outs[-1]["cycle_done"] and not outs[int(199.0 / H)]["cycle_done"]
    assert outs[-1]["distance"] == pytest.approx(python.state.distance, rel=1e-12)
    assert 150.0 < outs[-1]["distance"] < 200.0 and python.state.route_index >= 5     # it followed the route


def test_state_restores_bit_for_bit_also_into_a_fresh_instance(driver_fmu):
    """fmi2GetFMUstate at 50 s (PI integral and route progress under way), 200 steps, fmi2SetFMUstate,
    steps with other inputs (a blocked vehicle far along the route: the integral winds up, the route
    index jumps), fmi2SetFMUstate, the same 200 steps again: identical outputs; the serialized state in
    a fresh instance gives them too."""
    fmu = LoggedFMU(driver_fmu, "driver")
    try:
        fmu.initialize()
        vehicle = ToyVehicle()
        k0 = int(round(50.0 / H))
        closed_loop(fmu, 0, k0, vehicle)
        saved, at_save = fmu.fmu.getFMUstate(), outputs(fmu)
        inputs, first, _ = closed_loop(fmu, k0, 200, vehicle)
        fmu.fmu.setFMUstate(saved)
        assert outputs(fmu) == at_save
        other = [fmu_step(fmu, k0 + j, {"v0": 0.0, "w0": 0.5, "x0": 120.0, "y0": -6.0, "psi0": -0.4})
                 for j in range(200)]
        assert other[-1] != first[-1]
        fmu.fmu.setFMUstate(saved)
        assert outputs(fmu) == at_save
        assert [fmu_step(fmu, k0 + j, u) for j, u in enumerate(inputs)] == first
        blob = fmu.fmu.serializeFMUstate(saved)
        fmu.fmu.freeFMUstate(saved)
        assert fmu.errors() == []
    finally:
        fmu.close()
    fresh = LoggedFMU(driver_fmu, "fresh")
    try:
        fresh.initialize()
        state = fresh.fmu.deSerializeFMUstate(blob)
        fresh.fmu.setFMUstate(state)
        fresh.fmu.freeFMUstate(state)
        assert outputs(fresh) == at_save
        assert [fmu_step(fresh, k0 + j, u) for j, u in enumerate(inputs)] == first
        assert fresh.errors() == []
    finally:
        fresh.close()
