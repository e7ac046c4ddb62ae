"""Helpers for the FMU tests: build once, run with FMPy's low-level API, capture the log."""
from __future__ import annotations

import os
import shutil
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from cosim.master import recording_callbacks

INPUTS = ("tau_r0", "tau_l0", "tau_brake_r0", "tau_brake_l0", "slope_x", "slope_y")


class LoggedFMU:
    """An instantiated FMU2Slave with a logger that records (status, category, message)."""

    def __init__(self, path: Path, instance_name: str = "gnt", logging_on: bool = False,
                 resource_form: str | None = None):
        self.path = path
        self.md = read_model_description(str(path))
        self.unzipped = extract(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.outputs = [v.name for v in self.md.modelVariables if v.causality == "output" and v.type == "Real"]
        self.messages: list[tuple[int, str, str]] = []
        self._callbacks = recording_callbacks(self.messages)
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.unzipped,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=instance_name)
        if resource_form is None:
            self.fmu.instantiate(loggingOn=logging_on, callbacks=self._callbacks)
        else:                                     # an explicit resourceLocation form (FMI 2.0 URIs)
            import pathlib
            from ctypes import byref

            location = resource_form.format(path=pathlib.Path(self.unzipped, "resources").as_posix())
            self.fmu.callbacks = self._callbacks
            self.fmu.component = self.fmu.fmi2Instantiate(instance_name.encode(), 1, self.md.guid.encode(),
                                                          location.encode(), byref(self._callbacks), 0,
                                                          logging_on)
            assert self.fmu.component, f"instantiation with {location!r} failed: {self.messages}"

    def initialize(self, parameters: dict | None = None, start_time: float = 0.0, tolerance: float | None = None):
        fmu = self.fmu
        if tolerance is None:
            fmu.setupExperiment(startTime=start_time)
        else:
            fmu.setupExperiment(tolerance=tolerance, startTime=start_time)
        fmu.enterInitializationMode()
        for name, value in (parameters or {}).items():
            fmu.setReal([self.vr[name]], [value])
        fmu.exitInitializationMode()

    def set_inputs(self, **values):
        self.fmu.setReal([self.vr[n] for n in values], list(values.values()))

    def get(self, names=None) -> dict[str, float]:
        names = list(names or self.outputs)
        return dict(zip(names, self.fmu.getReal([self.vr[n] for n in names])))

    def run(self, t_end: float, h: float, torques, t0: float = 0.0) -> dict[str, float]:
        """Step with piecewise-constant torques(t) -> (tau_r0, tau_l0) from t0 to t_end."""
        n = int(round((t_end - t0) / h))
        for k in range(n):
            t = t0 + k * h                  # time as t0 + k h, never accumulated
            tau_r, tau_l = torques(t)
            self.set_inputs(tau_r0=tau_r, tau_l0=tau_l)
            self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        return self.get()

    def close(self):
        from fmpy.fmi1 import FMICallException

        try:
            self.fmu.terminate()
        except FMICallException:
            # an instance in the error state may only be reset or freed (FMI 2.0.4, 2.1.5): a native FMU refuses
            # fmi2Terminate there
            assert any(s >= 3 for s, _, _ in self.messages), "fmi2Terminate failed without an earlier error"
        finally:
            self.fmu.freeInstance()
            shutil.rmtree(self.unzipped, ignore_errors=True)

    def errors(self) -> list[str]:
        return [m for s, _, m in self.messages if s >= 3]


def step_torques(t: float) -> tuple[float, float]:
    """Piecewise-constant test input, switching at t = 2 s and t = 5 s (multiples of 1 ms and 50 ms)."""
    if t < 2.0 - 1e-9:
        return 0.3, 0.3
    if t < 5.0 - 1e-9:
        return 0.35, 0.3
    return 0.1, 0.15


def fmi_sim_executable() -> str | None:
    """The Rust fmi-sim host installed by scripts/setup-hosts.sh (or on PATH)."""
    for candidate in (os.environ.get("FMI_SIM"), shutil.which("fmi-sim"),
                      str(Path.home() / ".cargo" / "bin" / "fmi-sim")):
        if candidate and Path(candidate).is_file():
            return candidate
    return None


def relative_difference(a: dict, b: dict, names, floor: float = 1e-9) -> float:
    """max |a - b| / max(|a|, |b|, floor) over ``names`` (the floor for values that are ~0)."""
    return max(abs(a[n] - b[n]) / max(abs(a[n]), abs(b[n]), floor) for n in names)


def as_array(values) -> np.ndarray:
    return np.asarray(values, dtype=float)


def build_with_cli(tmp_path_factory, module: str, presets, fmu_name: str, extra=()) -> dict:
    """Build one FMU per preset with the contract command ``python -m <module> build PRESET -o DIR [extra]``."""
    import subprocess
    import sys

    built = {}
    for preset in presets:
        out = tmp_path_factory.mktemp(preset)
        proc = subprocess.run([sys.executable, "-m", module, "build", preset, "-o", str(out), *extra],
                              capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stderr
        built[preset] = out / fmu_name
        assert built[preset].is_file()
    return built
