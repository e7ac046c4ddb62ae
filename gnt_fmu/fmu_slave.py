"""The FMI 2.0 Co-Simulation slave of the GNT mechanics (runs inside GNTVehicle.fmu).

A build (``build/gnt_vehicle.py``) writes a small script that subclasses
:class:`GNTVehicleSlave` with the vehicle description embedded; pythonfmu's
wrapper instantiates it. The slave only steps :class:`gnt_fmu.model.GNTModel`
with :class:`gnt_fmu.integration.Stepper`; the physics is the library's.

Error handling contract with the FMU's C shim (``build/shim/gnt_fmi2_shim.c``):
no Python exception ever leaves an FMI entry point (pythonfmu would turn it into
``fmi2Fatal``). Each problem is logged with the variable, value and rule, and
raises the call's status (0 OK, 1 Warning, 2 Discard, 3 Error), which the shim
reads and clears after every call through private value references that are
not in the model description: ``STATUS_VR`` (Integer), ``TERMINATED_VR``
(Integer, for ``fmi2GetBooleanStatus(fmi2Terminated)``) and ``TIME_VR`` (Real,
the current time for ``fmi2GetRealStatus(fmi2LastSuccessfulTime)``).
"""
from __future__ import annotations

import copy
import functools
import traceback
from dataclasses import replace
from pathlib import Path

import numpy as np
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real
from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Initial, Fmi2Status

from .config import ConfigError, set_key_path, vehicle_from_dict, vehicle_to_dict
from .integration import Stepper, Tolerances
from .model import INPUT_NAMES, GNTModel, input_problems
from .variables import INPUTS, output_variables, parameter_variables

OK, WARNING, DISCARD, ERROR = 0, 1, 2, 3
STATUS_VR, TERMINATED_VR, TIME_VR = 0x7FFFFFF0, 0x7FFFFFF1, 0x7FFFFFF2   # private, see module doc


def guarded(default):
    """Run an FMI entry point so that no exception escapes: report it as fmi2Error."""
    def wrap(method):
        @functools.wraps(method)
        def run(self, *args):
            try:
                return method(self, *args)
            except Exception as exc:  # a bug must not take the host down
                where = traceback.extract_tb(exc.__traceback__)[-1]
                self._report(ERROR, f"{method.__name__}: internal error {type(exc).__name__}: {exc} "
                                    f"({Path(where.filename).name}:{where.lineno})")
                return default(self, *args) if callable(default) else default
        return run
    return wrap


class GNTVehicleSlave(Fmi2Slave):
    """GNT mechanics as an FMI 2.0 Co-Simulation slave: torques in, wheel speeds out."""

    VEHICLE: dict = {}               # raw vehicle description (set by the generated script)
    HEIGHTMAP_FILE: str | None = None  # height map CSV inside resources/, if any
    author = "gnt-fmu"
    description = ("Generalized N-trailer mechanics: exact nonholonomic dynamics of a differential-drive "
                   "tractor pulling passive trailers, with terrain, rolling resistance, drag, brakes and power "
                   "accounting. Inputs: wheel torques [N.m]; outputs: wheel speeds, pose, powers, energies.")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=0.01, tolerance=1e-8)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._status = OK
        self._values: dict[int, float] = {}
        raw = copy.deepcopy(self.VEHICLE)
        if self.HEIGHTMAP_FILE:
            raw["terrain"]["heightmap"] = str(Path(self.resources or ".") / self.HEIGHTMAP_FILE)
        self._raw = vehicle_to_dict(vehicle_from_dict(raw))
        n_segments = len(self._raw["segment"])
        self._phase = "instantiated"       # -> initialization -> stepping -> terminated
        self._start_time = 0.0
        self._stop_time = np.inf
        self._tolerance = None
        self._model = None
        self._stepper = None
        self._outputs_dirty = True

        self._time_vr = TIME_VR
        self._input_vrs = [self._register_real(v.name, Fmi2Causality.input, Fmi2Variability.continuous, None,
                                               0.0, v.description) for v in INPUTS]
        self._outputs = list(output_variables(n_segments))
        self._output_vrs = [self._register_real(name, Fmi2Causality.output, Fmi2Variability.continuous,
                                                Fmi2Initial.calculated, None, None) for name in self._outputs]
        self._parameters = {}
        for var in parameter_variables(n_segments):
            vr = self._register_real(var.name, Fmi2Causality.parameter, Fmi2Variability.fixed, Fmi2Initial.exact,
                                     self._parameter_start(var.name), var.description)
            self._parameters[vr] = var.name
        self._values[self._time_vr] = 0.0

    # ------------------------------------------------------------ variables
    def _register_real(self, name, causality, variability, initial, start, description) -> int:
        vr = len(self.vars)
        self.register_variable(Real(name, causality=causality, variability=variability, initial=initial,
                                    start=start, description=description,
                                    getter=lambda: self.get_real([vr])[0], setter=lambda value: None),
                               nested=False)
        if start is not None:
            self._values[vr] = float(start)
        return vr

    def _parameter_start(self, name: str) -> float:
        if name == "integrator.rtol":
            return Tolerances.rtol
        if name == "integrator.atol":
            return Tolerances.atol
        node = self._raw
        for part in name.split("."):
            key, _, index = part.partition("[")
            node = node[key][int(index[:-1])] if index else node[key]
        return float(node)

    def _take_status(self) -> int:
        status, self._status = self._status, OK
        return status

    def _report(self, status: int, message: str) -> None:
        self._status = max(self._status, status)
        self.log(message, status=Fmi2Status(status))

    # ---------------------------------------------------------- get and set
    @guarded(lambda self, vrs: [0.0] * len(vrs))
    def get_real(self, vrs):
        if self._outputs_dirty and self._phase != "instantiated":
            self._update_outputs()
        values = self._values
        try:
            return [values[vr] for vr in vrs]
        except KeyError:
            return self._unknown("fmi2GetReal", vrs, [values.get(vr, 0.0) for vr in vrs])

    @guarded(None)
    def set_real(self, vrs, values):
        for vr, value in zip(vrs, values):
            if vr in self._parameters:
                if self._phase in ("stepping", "terminated"):
                    self._report(ERROR, f"{self._parameters[vr]}: a fixed parameter can only be set before "
                                        f"fmi2ExitInitializationMode (value {value:g} ignored)")
                    continue
                self._model = None             # rebuilt, and validated, from the new values
            elif vr not in self._input_vrs:
                self._report(ERROR, f"value reference {vr}: not an input or parameter, cannot be set")
                continue
            self._values[vr] = float(value)
        self._outputs_dirty = True

    def get_integer(self, vrs):
        out = []
        for vr in vrs:
            if vr == STATUS_VR:
                out.append(self._take_status())
            elif vr == TERMINATED_VR:
                out.append(int(self._phase == "terminated"))
            else:
                return self._unknown("fmi2GetInteger", vrs, [0] * len(vrs))
        return out

    # there are no Integer, Boolean or String variables: say so instead of failing fatally
    def set_integer(self, vrs, values):
        self._unknown("fmi2SetInteger", vrs, None)

    def get_boolean(self, vrs):
        return self._unknown("fmi2GetBoolean", vrs, [False] * len(vrs))

    def set_boolean(self, vrs, values):
        self._unknown("fmi2SetBoolean", vrs, None)

    def get_string(self, vrs):
        return self._unknown("fmi2GetString", vrs, [""] * len(vrs))

    def set_string(self, vrs, values):
        self._unknown("fmi2SetString", vrs, None)

    def _unknown(self, call, vrs, result):
        self._report(ERROR, f"{call}: value reference(s) {list(vrs)} are not variables of this type in this FMU")
        return result

    # --------------------------------------------------------------- phases
    @guarded(None)
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._start_time = float(start_time)
        self._stop_time = float(stop_time) if stop_time is not None else np.inf
        self._tolerance = float(tolerance) if tolerance is not None else None
        self._values[self._time_vr] = self._start_time

    @guarded(None)
    def enter_initialization_mode(self):
        self._phase = "initialization"

    @guarded(None)
    def exit_initialization_mode(self):
        if self._build_model():
            self._phase = "stepping"
        else:
            self._phase = "terminated"

    @guarded(True)
    def do_step(self, current_time, step_size):
        if self._phase != "stepping":
            self._report(ERROR, f"fmi2DoStep at t = {current_time:.9g} s: the FMU is {self._phase}, not stepping"
                                + (" (after an error, a jackknife or fmi2Terminate)" if self._phase == "terminated"
                                   else ""))
            return True
        t_now = self._stepper.t
        if abs(current_time - t_now) > 1e-9 * max(1.0, abs(t_now)):
            self._report(ERROR, f"fmi2DoStep: currentCommunicationPoint = {current_time:.12g} s does not match "
                                f"the FMU time {t_now:.12g} s")
            return True
        if not step_size > 0:
            self._report(ERROR, f"fmi2DoStep: communicationStepSize = {step_size:g} s: must be > 0")
            return True
        u = [self._values[vr] for vr in self._input_vrs]
        problems = input_problems(u)
        if problems:
            for problem in problems:
                self._report(ERROR, f"fmi2DoStep at t = {current_time:.9g} s: input {problem}; "
                                    "the step is not taken")
            return True
        try:
            jackknife = self._stepper.advance(current_time + step_size, u)
        except RuntimeError as exc:
            self._report(ERROR, f"fmi2DoStep at t = {current_time:.9g} s: {exc}")
            self._phase = "terminated"
            return True
        self._outputs_dirty = True
        self._values[self._time_vr] = self._stepper.t
        if jackknife:
            self._report(DISCARD, jackknife.message + "; the simulation cannot continue")
            self._phase = "terminated"
        return True

    @guarded(None)
    def terminate(self):
        self._phase = "terminated"

    # --------------------------------------------------------------- model
    def _current_raw(self) -> dict:
        raw = copy.deepcopy(self._raw)
        for vr, name in self._parameters.items():
            if not name.startswith("integrator."):
                set_key_path(raw, name, self._values[vr])
        return raw

    def _build_model(self) -> bool:
        """Validate the parameters and (re)build model and integrator; False on a problem."""
        try:
            vehicle = vehicle_from_dict(self._current_raw())
        except ConfigError as exc:
            for problem in exc.problems:
                self._report(ERROR, f"parameter {problem}")
            return False
        by_name = {name: self._values[vr] for vr, name in self._parameters.items()}
        try:   # validate the parameter even when the master's tolerance is the tighter one
            tolerances = Tolerances(rtol=by_name["integrator.rtol"], atol=by_name["integrator.atol"],
                                    method="DOP853")
        except ValueError as exc:
            self._report(ERROR, "parameter " + str(exc).replace("rtol", "integrator.rtol")
                         .replace("atol", "integrator.atol").replace("invalid integrator settings: ", ""))
            return False
        if self._tolerance is not None and 0 < self._tolerance < tolerances.rtol:
            tolerances = replace(tolerances, rtol=self._tolerance)   # the tighter of master's and parameter
        self._model = GNTModel(vehicle)
        # no t_bound at the stop time: a master may step past it, and the first step after a
        # restart must not be clipped by it
        self._stepper = Stepper(self._model, self._model.initial_state(), self._start_time, tolerances)
        self._outputs_dirty = True
        return True

    def _update_outputs(self) -> None:
        if self._model is None and not self._build_model():
            return
        u = [self._values[vr] for vr in self._input_vrs]
        if input_problems(u):                   # reported by the next doStep; keep the last outputs
            return
        outputs = self._model.outputs(self._stepper.x, u)
        for vr, name in zip(self._output_vrs, self._outputs):
            self._values[vr] = outputs[name]
        self._outputs_dirty = False

    # ---------------------------------------------------------- FMU state
    def _get_fmu_state(self):
        return {"values": {str(vr): v for vr, v in self._values.items()}, "phase": self._phase,
                "start_time": self._start_time, "stop_time": None if np.isinf(self._stop_time) else self._stop_time,
                "tolerance": self._tolerance,
                "stepper": self._stepper.get_state() if self._stepper is not None else None}

    @guarded(None)
    def _set_fmu_state(self, state):
        self._values = {int(vr): float(v) for vr, v in state["values"].items()}
        self._start_time = state["start_time"]
        self._stop_time = np.inf if state["stop_time"] is None else state["stop_time"]
        self._tolerance = state["tolerance"]
        self._phase = state["phase"]
        self._model, self._stepper = None, None
        if state["stepper"] is not None and self._build_model():
            self._stepper.set_state(state["stepper"])
        self._outputs_dirty = True


INPUT_COUNT = len(INPUT_NAMES)
