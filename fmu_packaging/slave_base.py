"""What every FMU slave of this project shares (GNTVehicle.fmu, Powertrain.fmu).

Error handling contract with the FMU's C shim (``build/shim/gnt_fmi2_shim.c``):
no Python exception ever leaves an FMI entry point (pythonfmu would turn it into
``fmi2Fatal``). Each problem is logged with the variable, value and rule, and
raises the call's status (0 OK, 1 Warning, 2 Discard, 3 Error), which the shim
reads and clears after every call through private value references that are
not in the model description: ``STATUS_VR`` (Integer), ``TERMINATED_VR``
(Integer, for ``fmi2GetBooleanStatus(fmi2Terminated)``) and ``TIME_VR`` (Real,
the current time for ``fmi2GetRealStatus(fmi2LastSuccessfulTime)``).

A subclass declares its variables in ``__init__`` (``_register_all``, with
:class:`gnt_fmu.variables.Variable` declarations: unit, bounds, direct
feedthrough) and implements ``_build`` (validate parameters, create the
model), ``_advance`` (one communication step), ``_compute_outputs(u)`` and the
state hooks ``_model_state`` / ``_restore_model_state``. Parameters are named
by the key paths of the configuration file, whose raw dict is ``self._raw``.

What the base guarantees for every FMU:

* inputs are checked at ``fmi2DoStep`` (finite, within their declared
  bounds): a bad one is an fmi2Error naming the input, its value and the
  bound, and the step is not taken; parameters are checked the same way at
  ``fmi2ExitInitializationMode``, before the model's own validation;
* outputs are computed from the last *valid* inputs, so outputs without direct
  feedthrough keep reading the last valid state, while reading an output that
  depends directly on a bad input is an fmi2Error naming that input;
* no call returns fmi2OK or fmi2Warning with a non-finite output: a step whose
  outputs are not finite is undone (the state before it is restored) and is
  an fmi2Error naming the outputs;
* serialized states start with a header naming the FMU and its build tag; a
  blob of another FMU or build, or garbage, is an fmi2Error saying so.
"""
from __future__ import annotations

import copy
import functools
import json
import traceback
from pathlib import Path

import numpy as np
from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real
from pythonfmu.enums import Fmi2Initial, Fmi2Status

from gnt_kit.config_files import get_key_path, set_key_path

from .model_description import slave_scalars

OK, WARNING, DISCARD, ERROR = 0, 1, 2, 3
STATUS_VR, TERMINATED_VR, TIME_VR = 0x7FFFFFF0, 0x7FFFFFF1, 0x7FFFFFF2   # private, see module doc
STATE_HEADER = b"gnt-fmu state 1 "      # serialized FMU states start with it (the shim checks it too)
_KINDS = {"real": Real, "integer": Integer, "boolean": Boolean}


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


class ProjectSlave(Fmi2Slave):
    """Phases, variables, status channel, parameters and FMU state of a project FMU."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._status = OK
        self._values: dict[int, object] = {TIME_VR: 0.0}
        self._kind: dict[int, str] = {}
        self._phase = "instantiated"       # -> initialization -> stepping -> terminated
        self._start_time = 0.0
        self._stop_time = np.inf
        self._tolerance = None
        self._outputs_dirty = True
        self._built = False
        self._input_vrs: list[int] = []
        self._output_vrs: list[int] = []
        self._output_names: list[str] = []
        self._parameters: dict[int, str] = {}
        self._declared: dict[int, object] = {}    # vr -> Variable (unit, bounds, feedthrough)
        self._valid_inputs: list[float] = []      # the last input values that passed the checks
        self._build_messages: list[str] | None = None   # what _build reported (while it runs)

    # ------------------------------------------------------------ variables
    def _register(self, name, causality, kind="real", start=None, description=None, declared=None) -> int:
        """Register an input, output or parameter (``declared``: its Variable); returns its value reference."""
        vr = len(self.vars)
        variability = {"input": Fmi2Variability.continuous if kind == "real" else Fmi2Variability.discrete,
                       "output": Fmi2Variability.continuous if kind == "real" else Fmi2Variability.discrete,
                       "parameter": Fmi2Variability.fixed}[causality]
        initial = {"input": None, "output": Fmi2Initial.calculated, "parameter": Fmi2Initial.exact}[causality]
        self.register_variable(_KINDS[kind](name, causality=getattr(Fmi2Causality, causality),
                                            variability=variability, initial=initial, start=start,
                                            description=description, getter=lambda: self._values.get(vr),
                                            setter=lambda value: None), nested=False)
        self._kind[vr] = kind
        if declared is not None:
            self._declared[vr] = declared
        if start is not None:
            self._values[vr] = start
        if causality == "input":
            self._input_vrs.append(vr)
            self._valid_inputs.append(start)
        elif causality == "output":
            self._output_vrs.append(vr)
            self._output_names.append(name)
        else:
            self._parameters[vr] = name
        return vr

    def _register_all(self, inputs=(), outputs=(), booleans=(), integers=(), parameters=()) -> None:
        """Register inputs and Real outputs (Variables), Boolean and Integer outputs ((name, text)),
        and parameters (Variables whose start comes from the configuration's key path), in the order of
        :func:`fmu_packaging.model_description.slave_scalars` (the native builds declare the same)."""
        declared = {v.name: v for v in (*inputs, *parameters)}
        declared.update((v.name, v) for v in outputs if not isinstance(v, str))
        for sc in slave_scalars(inputs, outputs, booleans, integers, parameters, self._parameter_start):
            start = 0.0 if sc.causality == "input" else (
                self._parameter_start(sc.name) if sc.causality == "parameter" else None)
            vr = self._register(sc.name, sc.causality, kind=sc.type.lower(), start=start,
                                description=sc.description or None, declared=declared.get(sc.name))
            assert vr == sc.vr, (sc.name, vr, sc.vr)

    def _bound_problems(self, vrs) -> list[str]:
        """Every value of ``vrs`` that is not finite or lies beyond its declared bounds, as 'name = value: rule'."""
        problems = []
        for vr in vrs:
            var, value = self._declared.get(vr), self._values.get(vr)
            if var is None or not isinstance(value, float):
                continue
            unit = "" if var.unit == "1" else f" {var.unit}"
            if not np.isfinite(value):
                problems.append(f"{var.name} = {value}: must be finite")
            elif var.min is not None and value < var.min:
                problems.append(f"{var.name} = {value:g}{unit}: below its bound min = {var.min:g}{unit}")
            elif var.max is not None and value > var.max:
                problems.append(f"{var.name} = {value:g}{unit}: above its bound max = {var.max:g}{unit}")
        return problems

    def _validated(self, factory, raw):
        """``factory(raw)``, or None after reporting every ConfigError problem as a parameter error."""
        from gnt_kit.config_files import ConfigError

        try:
            return factory(raw)
        except ConfigError as exc:
            for problem in exc.problems:
                self._report(ERROR, f"parameter {problem}")
            return None

    def _validated_with_integrator(self, factory):
        """``(factory(raw), settings)`` from the current parameters, ``settings`` being their
        ``integrator`` table (taken out of ``raw``), or None after reporting (see :meth:`_validated`)."""
        raw = self._current_raw()
        settings = raw.pop("integrator")
        built = self._validated(factory, raw)
        return None if built is None else (built, settings)

    def _tighter_rtol(self, rtol: float) -> float:
        """The relative tolerance to integrate with: the master's (fmi2SetupExperiment) where it is
        given and tighter than ``rtol`` (the parameter ``integrator.rtol``), else ``rtol``."""
        tolerance = self._tolerance
        return tolerance if tolerance is not None and 0 < tolerance < rtol else rtol

    def _parameter_start(self, name: str) -> float:
        return float(get_key_path(self._raw, name))

    def _take_status(self) -> int:
        status, self._status = self._status, OK
        return status

    def _report(self, status: int, message: str) -> None:
        if self._build_messages is not None:
            self._build_messages.append(message)
        self._status = max(self._status, status)
        self.log(message, status=Fmi2Status(status))

    def _unknown(self, call, vrs, result):
        self._report(ERROR, f"{call}: value reference(s) {list(vrs)} are not variables of this type in this FMU")
        return result

    def _get(self, call, kind, vrs, default):
        if self._outputs_dirty and self._phase != "instantiated":
            self._update_outputs()
        self._report_bad_feedthrough(call, vrs)
        values, kinds = self._values, self._kind
        missing = [vr for vr in vrs if kinds.get(vr) == kind and vr not in values]
        if missing:                   # outputs never computed: before initialization, or invalid parameters
            self._report(ERROR, f"{call}: {', '.join(self._declared_name(vr) for vr in missing[:5])}"
                                f"{' ...' if len(missing) > 5 else ''} not available: the model is not built "
                                f"({'before fmi2EnterInitializationMode' if self._phase == 'instantiated' else 'its parameters are invalid, see the earlier messages'})")
            return [values.get(vr, default) for vr in vrs]
        if all(kinds.get(vr) == kind for vr in vrs):
            return [values[vr] for vr in vrs]
        return self._unknown(call, vrs, [values.get(vr, default) if kinds.get(vr) == kind else default
                                         for vr in vrs])

    def _set(self, call, kind, vrs, values):
        for vr, value in zip(vrs, values):
            if self._kind.get(vr) != kind or not (vr in self._parameters or vr in self._input_vrs):
                self._unknown(call, [vr], None)
                continue
            if vr in self._parameters:
                if self._phase in ("stepping", "terminated"):
                    self._report(ERROR, f"{self._parameters[vr]}: a fixed parameter can only be set before "
                                        f"fmi2ExitInitializationMode (value {value} ignored)")
                    continue
                self._built = False             # rebuilt, and validated, from the new values
            self._values[vr] = value
            if vr in self._input_vrs and not self._bound_problems([vr]):   # feedthrough sees it at once
                self._valid_inputs[self._input_vrs.index(vr)] = value
        self._outputs_dirty = True

    def _declared_name(self, vr: int) -> str:
        var = self._declared.get(vr)
        return var.name if var is not None else self._output_names[self._output_vrs.index(vr)] \
            if vr in self._output_vrs else str(vr)

    def _report_bad_feedthrough(self, call, vrs) -> None:
        """An fmi2Error for each requested output that depends directly on an input breaking its rule."""
        bad = {self._declared[vr].name: problem for vr, problem in
               zip(self._input_vrs, (self._bound_problems([vr]) for vr in self._input_vrs)) if problem}
        if not bad:
            return
        for vr in vrs:
            var = self._declared.get(vr)
            for name in getattr(var, "depends_on", ()) if vr in self._output_vrs else ():
                if name in bad:
                    self._report(ERROR, f"{call}: output {var.name} depends directly on input {bad[name][0]}; "
                                        "the value returned is that of the last valid input")

    # ---------------------------------------------------------- get and set
    @guarded(lambda self, vrs: [0.0] * len(vrs))
    def get_real(self, vrs):
        if len(vrs) == 1 and vrs[0] == TIME_VR:
            return [self._values[TIME_VR]]
        return self._get("fmi2GetReal", "real", vrs, 0.0)

    @guarded(None)
    def set_real(self, vrs, values):
        self._set("fmi2SetReal", "real", vrs, [float(v) for v in values])

    @guarded(lambda self, vrs: [0] * len(vrs))
    def get_integer(self, vrs):
        if vrs and all(vr in (STATUS_VR, TERMINATED_VR) for vr in vrs):
            return [self._take_status() if vr == STATUS_VR else int(self._phase == "terminated") for vr in vrs]
        return self._get("fmi2GetInteger", "integer", vrs, 0)

    @guarded(None)
    def set_integer(self, vrs, values):
        self._set("fmi2SetInteger", "integer", vrs, [int(v) for v in values])

    @guarded(lambda self, vrs: [False] * len(vrs))
    def get_boolean(self, vrs):
        return self._get("fmi2GetBoolean", "boolean", vrs, False)

    @guarded(None)
    def set_boolean(self, vrs, values):
        self._set("fmi2SetBoolean", "boolean", vrs, [bool(v) for v in values])

    def get_string(self, vrs):
        return self._unknown("fmi2GetString", vrs, [""] * len(vrs))

    def set_string(self, vrs, values):
        self._unknown("fmi2SetString", vrs, None)

    # --------------------------------------------------------------- phases
    @guarded(None)
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._start_time = float(start_time)
        self._stop_time = float(stop_time) if stop_time is not None else np.inf
        self._tolerance = float(tolerance) if tolerance is not None else None
        self._values[TIME_VR] = self._start_time

    @guarded(None)
    def enter_initialization_mode(self):
        self._phase = "initialization"

    @guarded(None)
    def exit_initialization_mode(self):
        self._phase = "stepping" if (self._built or self._build_checked()) else "terminated"

    @guarded(True)
    def do_step(self, current_time, step_size):
        if self._phase != "stepping":
            self._report(ERROR, f"fmi2DoStep at t = {current_time:.9g} s: the FMU is {self._phase}, not stepping"
                                + (" (after an error, a jackknife or fmi2Terminate)" if self._phase == "terminated"
                                   else ""))
            return True
        t_now = self._values[TIME_VR]
        if abs(current_time - t_now) > 1e-9 * max(1.0, abs(t_now)):
            self._report(ERROR, f"fmi2DoStep: currentCommunicationPoint = {current_time:.12g} s does not match "
                                f"the FMU time {t_now:.12g} s")
            return True
        if not (step_size > 0 and np.isfinite(step_size)):
            self._report(ERROR, f"fmi2DoStep: communicationStepSize = {step_size:g} s: must be finite and > 0")
            return True
        problems = self._bound_problems(self._input_vrs)
        if problems:
            for problem in problems:
                self._report(ERROR, f"fmi2DoStep at t = {current_time:.9g} s: input {problem}; the step is not taken")
            return True
        self._valid_inputs = [self._values[vr] for vr in self._input_vrs]
        before = self._model_state()
        self._advance(current_time, step_size, list(self._valid_inputs))
        self._outputs_dirty = True
        bad = self._non_finite_outputs()
        if bad:
            self._report(ERROR, f"fmi2DoStep at t = {current_time:.9g} s: the step gave non-finite outputs "
                                f"({', '.join(bad[:6])}); the step is undone and not taken")
            self._restore_model_state(before)
            self._values[TIME_VR] = current_time
            self._outputs_dirty = True
        return True

    @guarded(None)
    def terminate(self):
        self._phase = "terminated"

    # ------------------------------------------------------------ model
    def _current_raw(self, skip_prefixes=()) -> dict:
        raw = copy.deepcopy(self._raw)
        for vr, name in self._parameters.items():
            if not name.startswith(skip_prefixes):
                set_key_path(raw, name, self._values[vr])
        return raw

    def _build_checked(self) -> bool:
        """Validate the parameters (the model's own rules, with its messages, then the declared
        bounds for what those rules let through) and build the model; False after reporting."""
        bounds = self._bound_problems(list(self._parameters))
        self._build_messages = []
        try:
            with np.errstate(all="ignore"):
                built = self._build()
        except (ArithmeticError, ValueError):
            if not bounds:                    # a bug, not a parameter beyond its bounds
                raise
            built = False
        said, self._build_messages = self._build_messages, None
        bounds = [p for p in bounds if not any(f"{p.split(' = ')[0]} =" in m for m in said)]
        for problem in bounds:
            self._report(ERROR, f"parameter {problem}")
        self._built = bool(built) and not bounds
        self._outputs_dirty = True
        return self._built

    def _update_outputs(self) -> None:
        """Outputs from the model's state and the last valid inputs (see the module doc)."""
        if not self._built and not self._build_checked():
            return
        outputs = self._compute_outputs(list(self._valid_inputs))
        for vr, name in zip(self._output_vrs, self._output_names):
            self._values[vr] = outputs[name]
        self._outputs_dirty = False

    def _non_finite_outputs(self) -> list[str]:
        """Outputs (after an update) that are not finite, as 'name = value'."""
        if self._outputs_dirty:
            self._update_outputs()
        return [f"{name} = {self._values[vr]}" for vr, name in zip(self._output_vrs, self._output_names)
                if isinstance(self._values.get(vr), float) and not np.isfinite(self._values[vr])]

    # ---------------------------------------------------------- FMU state
    @guarded(dict)
    def _get_fmu_state(self):
        return {"values": {str(vr): v for vr, v in self._values.items()}, "phase": self._phase,
                "start_time": self._start_time, "stop_time": None if np.isinf(self._stop_time) else self._stop_time,
                "tolerance": self._tolerance, "valid_inputs": list(self._valid_inputs),
                "model": self._model_state() if self._built else None}

    @guarded(None)
    def _set_fmu_state(self, state):
        if "invalid" in state:                # from _fmu_state_from_bytes: not a state of this FMU
            self._report(ERROR, f"fmi2SetFMUstate: {state['invalid']}; the state is unchanged")
            return
        self._values = {int(vr): v for vr, v in state["values"].items()}
        self._start_time = state["start_time"]
        self._stop_time = np.inf if state["stop_time"] is None else state["stop_time"]
        self._tolerance = state["tolerance"]
        self._phase = state["phase"]
        self._valid_inputs = list(state["valid_inputs"])
        self._built = False
        if state["model"] is not None and self._build_checked():
            self._restore_model_state(state["model"])
        self._outputs_dirty = True

    # A serialized state is STATE_HEADER, the model identifier and the build tag on one line, then the
    # state as JSON. pythonfmu calls these two on the class; an exception there would be fmi2Fatal and
    # would destroy the instance, so decoding never raises: a blob that is not a state of this build
    # decodes to {"invalid": reason}, which fmi2SetFMUstate reports as an fmi2Error. The shim checks
    # the header itself at fmi2DeSerializeFMUstate (garbage is an fmi2Error there already).
    @classmethod
    def _state_header(cls) -> bytes:
        tag = cls.__module__.rsplit("_", 1)[-1]        # generated modules are named <script>_<tag>
        return STATE_HEADER + f"{cls.__name__} {tag}\n".encode()

    @classmethod
    def _fmu_state_to_bytes(cls, state) -> bytes:
        return cls._state_header() + json.dumps(state).encode()

    @classmethod
    def _fmu_state_from_bytes(cls, data: bytes):
        header = cls._state_header()
        if not data.startswith(header):
            first = data.split(b"\n", 1)[0][:80].decode(errors="replace")
            return {"invalid": f"the {len(data)} bytes are not a state of this {cls.__name__} build "
                               f"(expected a header {header.decode().strip()!r}, found {first!r})"}
        try:
            state = json.loads(data[len(header):].decode())
            if not isinstance(state, dict) or not {"values", "phase", "model"} <= set(state):
                raise ValueError("keys missing")
            return state
        except (ValueError, UnicodeDecodeError) as exc:
            return {"invalid": f"the serialized state is damaged ({type(exc).__name__}: {exc})"}

    # ------------------------------------------------------------ hooks
    def _build(self) -> bool:                          # pragma: no cover - abstract
        raise NotImplementedError

    def _advance(self, current_time: float, step_size: float, inputs: list) -> None:   # pragma: no cover
        raise NotImplementedError

    def _compute_outputs(self, u: list) -> dict:          # pragma: no cover
        """Every output by name, from the model's state and the inputs ``u`` (valid, in input order)."""
        raise NotImplementedError

    def _model_state(self) -> dict:                    # pragma: no cover
        """A snapshot of the model (JSON-ready, sharing nothing that later steps change)."""
        raise NotImplementedError

    def _restore_model_state(self, state: dict) -> None:   # pragma: no cover
        raise NotImplementedError
