"""A bounded fuzz test of every FMU: 2,000 calls in random order (set inputs and parameters, step with
random sizes, get, state save/restore/serialize, reset) with valid, boundary, huge, negative, NaN and
infinite values. No fmi2Fatal, no crash, every call within a time bound, never fmi2OK or fmi2Warning
with a non-finite output, and afterwards the instance simulates exactly as a fresh one."""
from __future__ import annotations

import math
import time

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from fmu_helpers import LoggedFMU

CALLS = 2000
CALL_TIME_BOUND_S = 20.0


def value_pool(var, rng, valid: float, spread: float = 0.2) -> float:
    """A value for ``var``: with probability ``valid`` one near its start value (relative ``spread``),
    else one at a bound, just beyond it, huge, negative, NaN or infinite."""
    low = float(var.min) if var.min is not None else -1e3
    high = float(var.max) if var.max is not None else 1e3
    start = float(var.start) if var.start is not None else 0.0
    if rng.random() < valid:
        return start * (1 + spread * rng.standard_normal()) if start else rng.uniform(max(low, -1.0), min(high, 1.0))
    return [low, high, high * 1.5 + 1.0, 1e308, -1e308, -1.0, math.nan, math.inf][rng.integers(8)]


def step_size(rng) -> float:
    return float(rng.choice([1e-4, 1e-3, 0.01, 0.05, 0.2, 1.0, 0.0, -0.01, math.nan]))


class Fuzzer:
    def __init__(self, path, seed):
        self.fmu = LoggedFMU(path, "fuzz")
        self.rng = np.random.default_rng(seed)
        md = self.fmu.md
        self.inputs = [v for v in md.modelVariables if v.causality == "input"]
        self.params = [v for v in md.modelVariables if v.causality == "parameter" and v.type == "Real"]
        self.real_outputs = [v.valueReference for v in md.modelVariables if v.causality == "output"
                             and v.type == "Real"]
        self.counts = {"calls": 0, "ok": 0, "warning": 0, "discard": 0, "error": 0, "fatal": 0,
                       "steps taken": 0}
        self.slowest = 0.0
        self.t = 0.0
        self.states = []
        self.initialize()

    def call(self, function, *args):
        start = time.perf_counter()
        status, result = 0, None
        try:
            result = function(*args)
        except FMICallException as exc:
            status = exc.status
        self.slowest = max(self.slowest, time.perf_counter() - start)
        self.counts["calls"] += 1
        self.counts[["ok", "warning", "discard", "error", "fatal"][status]] += 1
        assert status != 4, f"fmi2Fatal from {function.__name__}: {self.fmu.messages[-3:]}"
        return status, result

    def initialize(self):
        fmu = self.fmu.fmu
        self.call(fmu.reset)
        self.call(fmu.setupExperiment, None, 0.0)
        self.call(fmu.enterInitializationMode)
        hostile = self.rng.random() < 0.25             # a quarter of the runs start with a hostile parameter
        for k, var in enumerate(self.rng.choice(self.params, size=min(3, len(self.params)), replace=False)):
            self.call(fmu.setReal, [var.valueReference],     # valid ones vary a little: tables stay monotonic
                      [value_pool(var, self.rng, 0.0 if hostile and not k else 1.0, spread=0.002)])
        self.call(fmu.exitInitializationMode)
        self.t = 0.0
        self.states = []

    def action(self):
        fmu, rng = self.fmu.fmu, self.rng
        choice = rng.integers(10)
        if choice < 3:                                 # all inputs at once, as a master sets them
            self.call(fmu.setReal, [v.valueReference for v in self.inputs],
                      [value_pool(v, rng, 0.88) for v in self.inputs])
        elif choice < 6:
            h = step_size(rng)
            status, _ = self.call(fmu.doStep, self.t, h)
            if status <= 1:
                self.t += h
                self.counts["steps taken"] += 1
            elif status == 2:                        # a jackknife: the run is over, start again
                self.initialize()
        elif choice < 8:
            status, values = self.call(fmu.getReal, self.real_outputs)
            if status <= 1:
                bad = [v for v in values if not math.isfinite(v)]
                assert not bad, f"status {status} with non-finite outputs {bad[:5]}"
        elif choice == 8:
            status, state = self.call(fmu.getFMUstate)
            if status <= 1:
                self.states.append((state, self.t))
            if self.states and rng.random() < 0.5:
                state, t = self.states[rng.integers(len(self.states))]
                if self.call(fmu.setFMUstate, state)[0] <= 1:
                    self.t = t
            if self.states and rng.random() < 0.3:
                state, t = self.states[-1]
                status, blob = self.call(fmu.serializeFMUstate, state)
                if status <= 1 and rng.random() < 0.5:
                    blob = bytes(blob[: rng.integers(1, len(blob))])     # a truncated blob
                    self.call(fmu.deSerializeFMUstate, blob)
        else:
            self.initialize()


def valid_run(fmu: LoggedFMU, valid_inputs: dict, steps: int = 50, h: float = 0.01) -> list[float]:
    values = []
    for k in range(steps):
        fmu.set_inputs(**valid_inputs)
        fmu.fmu.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        values += list(fmu.get().values())
    return values


@pytest.mark.parametrize("kind, valid_inputs", [
    ("GNTVehicle", {"tau_r0": 1.0, "tau_l0": 0.9, "tau_brake_r0": 0.0, "tau_brake_l0": 0.0}),
    ("GNTVehicle (LuGre)", {"tau_r0": 1.0, "tau_l0": 0.9, "tau_brake_r0": 0.0, "tau_brake_l0": 0.0}),
    ("GNTVehicle (native)", {"tau_r0": 1.0, "tau_l0": 0.9, "tau_brake_r0": 0.0, "tau_brake_l0": 0.0}),
    ("Powertrain", {"omega_r0": 3.0, "omega_l0": 3.1, "tau_cmd_r": 10.0, "tau_cmd_l": -5.0}),
    ("Powertrain (native)", {"omega_r0": 3.0, "omega_l0": 3.1, "tau_cmd_r": 10.0, "tau_cmd_l": -5.0}),
    ("Driver", {"v0": 0.5, "w0": 0.0, "x0": 1.0, "y0": 0.0, "psi0": 0.0}),
    ("Driver (native)", {"v0": 0.5, "w0": 0.0, "x0": 1.0, "y0": 0.0, "psi0": 0.0}),
])
def test_fuzz(kind, valid_inputs, request, capsys):
    fixtures = {"GNTVehicle": ("fmus", "G2T"), "GNTVehicle (LuGre)": ("lugre_fmu", None),
                "GNTVehicle (native)": ("native_fmu", "G2T"), "Powertrain": ("pt_fmus", "husky_24V"),
                "Powertrain (native)": ("native_pt_fmu", None), "Driver": ("driver_fmu", None),
                "Driver (native)": ("native_driver_fmu", None)}
    fixture, key = fixtures[kind]            # only the FMU this case fuzzes is built
    path = request.getfixturevalue(fixture)
    path = path(key) if callable(path) else (path[key] if key else path)
    fuzz = Fuzzer(path, seed=2026)
    while fuzz.counts["calls"] < CALLS:
        fuzz.action()
    fuzz.fmu.messages.clear()
    fuzz.fmu.fmu.reset()                   # valid inputs return: it simulates as a fresh instance does
    fuzz.fmu.initialize()
    after = valid_run(fuzz.fmu, valid_inputs)
    fresh = LoggedFMU(path, "fresh")
    fresh.initialize()
    assert after == valid_run(fresh, valid_inputs)
    assert all(math.isfinite(v) for v in after)
    for fmu in (fuzz.fmu, fresh):
        fmu.close()
    with capsys.disabled():
        print(f"\nfuzz {kind}: {fuzz.counts}, slowest call {fuzz.slowest:.3f} s")
    assert fuzz.slowest < CALL_TIME_BOUND_S
    assert fuzz.counts["error"] > 100 and fuzz.counts["steps taken"] > 100     # both paths were exercised
