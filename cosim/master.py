"""Co-simulation master on FMPy's low-level FMI 2 API: driver, powertrain and vehicle FMUs.

Coupling (fixed communication step ``h``, time ``t_k = t0 + k h``):

* ``gauss-seidel`` (default), in causal order: the driver reads the vehicle's
  pose and speed at ``t_k`` and steps (its torque requests hold over the
  step); the powertrain reads those requests and the wheel speeds, linearly
  extrapolated to the middle of the step (``w_k + (w_k - w_{k-1}) / 2``, so that
  the power it delivers over the step matches the power the vehicle receives
  to second order), and steps (its wheel and brake torques are the values at
  ``t_{k+1}``); the vehicle reads them and steps to ``t_{k+1}``.
* ``jacobi``: every FMU reads the others' outputs at ``t_k``, then all step.

Why the explicit loop is stable: the motor's torque falls with speed (back-EMF
through the current loop), so for the vehicle it acts as a stiff damper on the
wheel; the powertrain's output at ``t_{k+1}`` already contains the response to
the speed at ``t_k``, and the mechanics integrate the torque with error
control. A failing FMU (Discard, Error) stops the run with a message naming
the FMU, the time and its log; the results up to that time stay on disk.
"""
from __future__ import annotations

import csv
import shutil
import sys
import time as _time
from dataclasses import dataclass, field
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
from fmpy import calloc, free

# (from FMU, output, to FMU, input)
CONNECTIONS = (
    ("gnt", "v0", "driver", "v0"), ("gnt", "w0", "driver", "w0"), ("gnt", "x0", "driver", "x0"),
    ("gnt", "y0", "driver", "y0"), ("gnt", "psi0", "driver", "psi0"),
    ("gnt", "omega_r0", "powertrain", "omega_r0"), ("gnt", "omega_l0", "powertrain", "omega_l0"),
    ("driver", "tau_cmd_r", "powertrain", "tau_cmd_r"), ("driver", "tau_cmd_l", "powertrain", "tau_cmd_l"),
    ("powertrain", "tau_r0", "gnt", "tau_r0"), ("powertrain", "tau_l0", "gnt", "tau_l0"),
    ("powertrain", "tau_brake_r0", "gnt", "tau_brake_r0"), ("powertrain", "tau_brake_l0", "gnt", "tau_brake_l0"),
)
ORDER = ("driver", "powertrain", "gnt")
STATUS = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]


class FMUFailure(RuntimeError):
    """An FMU returned Discard, Error or Fatal; the message names the FMU, the time and its log."""


def recording_callbacks(sink: list) -> fmi2CallbackFunctions:
    """FMI 2 callbacks whose logger appends (status, category, message) to ``sink``."""
    def logger(env, instance, status, category, message):
        sink.append((status, (category or b"").decode(errors="replace"), (message or b"").decode(errors="replace")))

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(logger)
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    return callbacks


class Component:
    """One FMU instance with its variables and its log."""

    def __init__(self, name: str, path: Path):
        self.name = name
        self.md = read_model_description(str(path))
        self.unzipped = extract(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        outputs = [v for v in self.md.modelVariables if v.causality == "output"]
        self.real_out = [v.name for v in outputs if v.type == "Real"]
        self.bool_out = [v.name for v in outputs if v.type == "Boolean"]
        self.int_out = [v.name for v in outputs if v.type == "Integer"]
        self._real_vrs = [self.vr[n] for n in self.real_out]
        self._bool_vrs = [self.vr[n] for n in self.bool_out]
        self._int_vrs = [self.vr[n] for n in self.int_out]
        self.log: list[tuple[int, str, str]] = []
        self.busy_s = 0.0                                 # wall time spent inside this FMU's calls
        self._callbacks = recording_callbacks(self.log)   # kept alive with the instance
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.unzipped,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        try:
            self.fmu.instantiate(loggingOn=False, callbacks=self._callbacks)
        except Exception:  # noqa: BLE001 - FMPy raises a bare Exception; name the FMU and give its log
            log = "; ".join(f"[{STATUS[s]}] {m}" for s, _, m in self.log[-8:]) or "(no log messages)"
            raise FMUFailure(f"{name} FMU failed at t = 0 s: fmi2Instantiate returned NULL. FMU log: {log}") from None

    @property
    def columns(self) -> list[str]:
        return [f"{self.name}.{n}" for n in (*self.real_out, *self.bool_out, *self.int_out)]

    def outputs(self) -> dict:
        values = dict(zip(self.real_out, self.fmu.getReal(self._real_vrs)))
        if self._bool_vrs:
            values.update(zip(self.bool_out, (float(b) for b in self.fmu.getBoolean(self._bool_vrs))))
        if self._int_vrs:
            values.update(zip(self.int_out, (float(i) for i in self.fmu.getInteger(self._int_vrs))))
        return values

    def set_reals(self, values: dict) -> None:
        self.fmu.setReal([self.vr[n] for n in values], list(values.values()))

    def close(self) -> None:
        try:
            self.fmu.terminate()
            self.fmu.freeInstance()
        except Exception:  # noqa: BLE001 - closing after a failure must not hide the failure
            pass
        shutil.rmtree(self.unzipped, ignore_errors=True)


@dataclass
class RunResult:
    completed: bool
    message: str
    t_end: float
    final: dict = field(default_factory=dict)      # "fmu.output" -> value at the end
    initial: dict = field(default_factory=dict)
    wall_time_s: float = 0.0
    steps: int = 0
    iterations: int = 0                            # repeated passes used by iterative coupling
    fmu_time_s: dict = field(default_factory=dict)  # FMU name -> wall time inside its FMI calls [s]


def build_fmu(name: str, scenario, target: Path) -> Path:
    """Build the scenario's FMU ``name`` (one of :data:`ORDER`) into ``target``."""
    from gnt_fmu_build.driver_fmu import build_driver
    from gnt_fmu_build.gnt_vehicle import build_gnt_vehicle
    from gnt_fmu_build.powertrain_fmu import build_powertrain

    builders = {"gnt": (build_gnt_vehicle, scenario.vehicle), "powertrain": (build_powertrain, scenario.powertrain),
                "driver": (build_driver, scenario.driver)}
    builder, source = builders[name]
    return builder(source, target)


def build_fmus(scenario, fmu_dir: Path) -> dict[str, Path]:
    """Build the three FMUs of a scenario into ``fmu_dir/<name>``."""
    return {name: build_fmu(name, scenario, fmu_dir / name) for name in ("gnt", "powertrain", "driver")}


class Progress:
    def __init__(self, t_end: float, enabled: bool = True):
        self.t_end, self.enabled = t_end, enabled
        self.start = _time.perf_counter()
        self.last = 0.0

    def __call__(self, t: float, done: bool = False) -> None:
        now = _time.perf_counter() - self.start
        if not self.enabled or (now < 2.0 and not done) or (now - self.last < 0.5 and not done):
            return
        self.last = now
        frac = min(t / self.t_end, 1.0)
        eta = now / frac - now if frac > 0 else float("nan")
        print(f"\r[{'#' * int(30 * frac):<30}] t = {t:8.2f} / {self.t_end:g} s  {100 * frac:5.1f} %  "
              f"elapsed {now:6.1f} s  eta {eta:6.1f} s", end="\n" if done else "", file=sys.stderr, flush=True)


def run(scenario, fmus: dict[str, Path], results_csv: Path, progress: bool = True,
        step: float | None = None, coupling: str | None = None, iterations: int = 0,
        iteration_tol: float = 1e-6, parameters: dict | None = None) -> RunResult:
    """Run the co-simulation; the results file is written as it goes.

    ``parameters``: per FMU name, parameter values to set in initialization
    mode (``{"powertrain": {"battery.capacity_Ah": 5.0}}``), so that FMUs
    built once serve many designs of the same structure.

    ``iterations`` > 0 (Gauss-Seidel only): repeat each step, after restoring
    every FMU's state (``fmi2GetFMUstate`` / ``fmi2SetFMUstate``), with the
    powertrain fed the mean of the wheel speeds at the start and at the end of
    the previous pass, until they change by less than ``iteration_tol`` [rad/s]
    or ``iterations`` repeats are used.
    """
    h = step or scenario.step
    n_iterations = 0
    coupling = coupling or scenario.coupling
    components: dict[str, Component] = {}
    start_wall = _time.perf_counter()
    t = 0.0
    k = 0
    try:
        for name in ORDER:
            components[name] = Component(name, fmus[name])
        for comp in components.values():
            _call(comp, t, "fmi2SetupExperiment", comp.fmu.setupExperiment, startTime=0.0, stopTime=scenario.t_end)
            _call(comp, t, "fmi2EnterInitializationMode", comp.fmu.enterInitializationMode)
        for name, values in (parameters or {}).items():
            if values:
                _call(components[name], t, "fmi2SetReal (parameters)", components[name].set_reals, values)
        outputs = {name: _call(c, t, "fmi2GetReal", c.outputs) for name, c in components.items()}
        for name in ORDER:           # initial exchange in causal order
            _exchange(components, outputs, name)
            outputs[name] = _call(components[name], t, "fmi2GetReal", components[name].outputs)
        for comp in components.values():
            _call(comp, t, "fmi2ExitInitializationMode", comp.fmu.exitInitializationMode)
        outputs = {name: _call(c, t, "fmi2GetReal", c.outputs) for name, c in components.items()}
        initial = _flatten(outputs)
        every = max(1, int(round(scenario.output_interval / h)))
        previous = {key: dict(values) for key, values in outputs.items()}
        n_steps = int(round(scenario.t_end / h))
        show = Progress(scenario.t_end, progress)
        results_csv.parent.mkdir(parents=True, exist_ok=True)
        with results_csv.open("w", newline="") as handle:
            writer = csv.writer(handle)
            columns = ["time"] + [c for comp in components.values() for c in comp.columns]
            writer.writerow(columns)
            writer.writerow(_row(0.0, outputs, columns))
            try:
                for k in range(n_steps):
                    t = k * h
                    if coupling == "jacobi":
                        for name in ORDER:
                            _exchange(components, outputs, name, t=t)
                        for name in ORDER:
                            comp = components[name]
                            _call(comp, t, "fmi2DoStep", comp.fmu.doStep, currentCommunicationPoint=t,
                                  communicationStepSize=h)
                        outputs = {name: _call(c, t + h, "fmi2GetReal", c.outputs) for name, c in components.items()}
                    else:
                        at_start = {key: dict(values) for key, values in outputs.items()}
                        outputs, used = _gauss_seidel_step(components, at_start, previous, t, h, iterations,
                                                           iteration_tol)
                        n_iterations += used
                    if coupling != "jacobi":
                        previous = at_start           # outputs at t_{k-1} for the next extrapolation
                    if (k + 1) % every == 0 or k + 1 == n_steps:
                        writer.writerow(_row((k + 1) * h, outputs, columns))
                        if (k + 1) % (every * 50) == 0:
                            handle.flush()
                    show((k + 1) * h)
            except FMUFailure as exc:
                writer.writerow(_row(t, outputs, columns))
                handle.flush()
                return RunResult(False, str(exc), t, _flatten(outputs), initial,
                                 _time.perf_counter() - start_wall, k)
        show(n_steps * h, done=True)
        result = RunResult(True, "completed", n_steps * h, _flatten(outputs), initial,
                           _time.perf_counter() - start_wall, n_steps)
        result.iterations = n_iterations
        result.fmu_time_s = {name: comp.busy_s for name, comp in components.items()}
        return result
    except FMUFailure as exc:
        return RunResult(False, str(exc), t, {}, {}, _time.perf_counter() - start_wall, k)
    finally:
        for comp in components.values():
            comp.close()


def _call(comp: Component, t: float, what: str, function, *args, **kwargs):
    start = _time.perf_counter()
    try:
        return function(*args, **kwargs)
    except FMICallException as exc:
        log = "; ".join(f"[{STATUS[s]}] {m}" for s, _, m in comp.log[-8:]) or "(no log messages)"
        raise FMUFailure(f"{comp.name} FMU failed at t = {t:.6g} s: {what} returned "
                         f"{STATUS[getattr(exc, 'status', 3)]}. FMU log: {log}") from None
    finally:
        comp.busy_s += _time.perf_counter() - start


EXTRAPOLATED = {("gnt", "omega_r0"), ("gnt", "omega_l0")}   # to mid-step for the powertrain


def _gauss_seidel_step(components, at_start, previous, t, h, iterations, tol):
    """One Gauss-Seidel step in causal order, optionally iterated with state rollback."""
    states = {}
    if iterations:
        states = {name: _call(c, t, "fmi2GetFMUstate", c.fmu.getFMUstate) for name, c in components.items()}
    end_estimate = None
    used = 0
    try:
        for sweep in range(iterations + 1):
            if sweep:
                for name, comp in components.items():
                    _call(comp, t, "fmi2SetFMUstate", comp.fmu.setFMUstate, states[name])
                used += 1
            outputs = {key: dict(values) for key, values in at_start.items()}
            for name in ORDER:
                comp = components[name]
                _exchange(components, outputs, name, previous, end_estimate, t)
                _call(comp, t, "fmi2DoStep", comp.fmu.doStep, currentCommunicationPoint=t, communicationStepSize=h)
                outputs[name] = _call(comp, t + h, "fmi2GetReal", comp.outputs)
            if not iterations:
                break
            change = (max(abs(outputs["gnt"][out] - end_estimate[out]) for _, out in EXTRAPOLATED)
                      if end_estimate is not None else float("inf"))
            end_estimate = outputs["gnt"]
            if change < tol:
                break
    finally:
        for name, state in states.items():
            components[name].fmu.freeFMUstate(state)
    return outputs, used


def _exchange(components, outputs, target: str, previous: dict | None = None,
              end_estimate: dict | None = None, t: float = 0.0) -> None:
    values = {}
    for src, out, dst, inp in CONNECTIONS:
        if dst != target:
            continue
        value = outputs[src][out]
        if (src, out) in EXTRAPOLATED:
            if end_estimate is not None:           # iterated: the mean over the step
                value = 0.5 * (value + end_estimate[out])
            elif previous is not None:             # explicit: extrapolated to mid-step
                value += 0.5 * (value - previous[src][out])
        values[inp] = value
    comp = components[target]
    _call(comp, t, "fmi2SetReal", comp.set_reals, values)


def _flatten(outputs: dict) -> dict:
    return {f"{name}.{key}": value for name, values in outputs.items() for key, value in values.items()}


def _row(t: float, outputs: dict, columns: list[str]) -> list[str]:
    flat = _flatten(outputs)
    return [repr(float(t))] + [repr(float(flat[c])) for c in columns[1:]]
