"""The FMU instances of a co-simulation: instantiation, the FMI calls the master makes, closing.

Every FMI call is guarded, so that a failing FMU (Discard, Error, Fatal)
becomes one :class:`FMUFailure` naming the FMU, the time and the end of its
log, and the wall time spent inside each FMU is counted (``busy_s``, reported
per FMU by the master). Set-up calls go through :meth:`Component.call` (FMPy's
wrappers); the calls of every communication step (:meth:`Component.set_inputs`,
:meth:`Component.do_step`, :meth:`Component.read_into`) call the FMU's
functions directly with value-reference and value buffers prepared once, one
call per FMU, step and type, because FMPy's wrappers build new ctypes arrays
and lists on every call (about 10 us of Python a call, more than a native
FMU's whole step).
"""
from __future__ import annotations

import ctypes
import shutil
import time as _time
from contextlib import contextmanager
from pathlib import Path

import numpy as np
from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, fmi2Boolean, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2Component, fmi2Integer, fmi2Real,
                       fmi2ValueReference)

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


def _log_tail(log: list) -> str:
    """The last messages of an FMU's log, for a failure message (the cause is usually the last one)."""
    return "; ".join(f"[{STATUS[s]}] {m}" for s, _, m in log[-8:]) or "(no log messages)"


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
            raise FMUFailure(f"{name} FMU failed at t = 0 s: fmi2Instantiate returned NULL. "
                             f"FMU log: {_log_tail(self.log)}") from None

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

    # ------------------------------------------------ the calls of a communication step
    def prepare(self, row: np.ndarray, offset: int, inputs: list[str]) -> np.ndarray:
        """Bind the step calls: outputs are read into ``row[offset:offset + len(columns)]`` (Booleans and
        Integers as floats, after the Reals), ``inputs`` (names) are set from the returned array (fill it,
        then :meth:`set_inputs`). ``row`` must stay the same array (its buffer is bound)."""
        dll = self.fmu.dll
        functions = {"fmi2SetReal": fmi2Real, "fmi2GetReal": fmi2Real, "fmi2GetBoolean": fmi2Boolean,
                     "fmi2GetInteger": fmi2Integer}
        self._raw = {}
        for fname, ctype in functions.items():
            f = getattr(dll, fname)
            f.argtypes = [fmi2Component, ctypes.POINTER(fmi2ValueReference), ctypes.c_size_t, ctypes.POINTER(ctype)]
            f.restype = ctypes.c_int
            self._raw[fname] = f
        step = dll.fmi2DoStep
        step.argtypes, step.restype = [fmi2Component, fmi2Real, fmi2Real, fmi2Boolean], ctypes.c_int
        self._raw["fmi2DoStep"] = step
        self._c = self.fmu.component
        n_real, n_bool, n_int = len(self.real_out), len(self.bool_out), len(self.int_out)
        self._out_real = (offset, n_real, (fmi2ValueReference * n_real)(*self._real_vrs),
                          ctypes.cast(row.ctypes.data + 8 * offset, ctypes.POINTER(fmi2Real)))
        self._out_bool = self._discrete(row, offset + n_real, self._bool_vrs, fmi2Boolean)
        self._out_int = self._discrete(row, offset + n_real + n_bool, self._int_vrs, fmi2Integer)
        self._in_vrs = (fmi2ValueReference * len(inputs))(*(self.vr[n] for n in inputs))
        self._in_values = (fmi2Real * len(inputs))()
        self._n_in = len(inputs)
        assert n_real + n_bool + n_int == len(self.columns)
        return np.frombuffer(self._in_values, dtype=np.float64) if inputs else np.zeros(0)

    @staticmethod
    def _discrete(row, offset, vrs, ctype):
        """(row slice, vr array, value buffer, its numpy view) of the Boolean or Integer outputs, or None."""
        if not vrs:
            return None
        buffer = (ctype * len(vrs))()
        return row[offset:offset + len(vrs)], (fmi2ValueReference * len(vrs))(*vrs), buffer, np.frombuffer(
            buffer, dtype=np.int32)

    def _failure(self, status: int, t: float, what: str) -> FMUFailure:
        """The failure of call ``what`` at ``t`` that returned ``status``, naming the FMU and its log's end."""
        return FMUFailure(f"{self.name} FMU failed at t = {t:.6g} s: {what} returned "
                          f"{STATUS[status] if 0 <= status < len(STATUS) else status}. FMU log: {_log_tail(self.log)}")

    def _check(self, status: int, t: float, what: str) -> None:
        if status > 1:
            raise self._failure(status, t, what)

    def set_inputs(self, t: float) -> None:
        """fmi2SetReal of every input from the array :meth:`prepare` returned."""
        if self._n_in:
            start = _time.perf_counter()
            status = self._raw["fmi2SetReal"](self._c, self._in_vrs, self._n_in, self._in_values)
            self.busy_s += _time.perf_counter() - start
            self._check(status, t, "fmi2SetReal")

    def do_step(self, t: float, h: float) -> None:
        start = _time.perf_counter()
        status = self._raw["fmi2DoStep"](self._c, t, h, 1)
        self.busy_s += _time.perf_counter() - start
        self._check(status, t, "fmi2DoStep")

    def read_into(self, t: float) -> None:
        """Every output at time ``t`` into the row bound by :meth:`prepare`."""
        start = _time.perf_counter()
        _, n, vrs, target = self._out_real
        status = self._raw["fmi2GetReal"](self._c, vrs, n, target)
        self.busy_s += _time.perf_counter() - start
        self._check(status, t, "fmi2GetReal")
        for what, kind in (("fmi2GetBoolean", self._out_bool), ("fmi2GetInteger", self._out_int)):
            if kind is not None:
                view, kvrs, buffer, values = kind
                start = _time.perf_counter()
                status = self._raw[what](self._c, kvrs, len(values), buffer)
                self.busy_s += _time.perf_counter() - start
                self._check(status, t, what)
                view[:] = values

    def call(self, t: float, what: str, function, *args, **kwargs):
        """``function(*args, **kwargs)``, an FMI call at time ``t``: a failure status raises
        :class:`FMUFailure` (``what`` names the call in its message); the time spent counts in ``busy_s``."""
        start = _time.perf_counter()
        try:
            return function(*args, **kwargs)
        except FMICallException as exc:
            raise self._failure(getattr(exc, "status", 3), t, what) from None
        finally:
            self.busy_s += _time.perf_counter() - start

    def close(self) -> None:
        try:
            self.fmu.terminate()
            self.fmu.freeInstance()
        except Exception:  # noqa: BLE001 - closing after a failure must not hide the failure
            pass
        shutil.rmtree(self.unzipped, ignore_errors=True)


@contextmanager
def instantiated(fmus: dict[str, Path], order):
    """The FMUs instantiated in ``order`` (name -> :class:`Component`), all closed on leaving.

    Filled one at a time so that when the second FMU fails to instantiate the
    first is still closed (and its unzipped folder removed)."""
    components: dict[str, Component] = {}
    try:
        for name in order:
            components[name] = Component(name, fmus[name])
        yield components
    finally:
        for comp in components.values():
            comp.close()
