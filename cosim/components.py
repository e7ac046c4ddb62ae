"""The FMU instances of a co-simulation: instantiation, the FMI calls the master makes, closing.

Every FMI call goes through :meth:`Component.call`, so that a failing FMU
(Discard, Error, Fatal) becomes one :class:`FMUFailure` naming the FMU, the
time and the end of its log, and so that the wall time spent inside each FMU
is counted (``busy_s``, reported per FMU by the master).
"""
from __future__ import annotations

import shutil
import time as _time
from contextlib import contextmanager
from pathlib import Path

from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)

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

    def call(self, t: float, what: str, function, *args, **kwargs):
        """``function(*args, **kwargs)``, an FMI call at time ``t``: a failure status raises
        :class:`FMUFailure` (``what`` names the call in its message); the time spent counts in ``busy_s``."""
        start = _time.perf_counter()
        try:
            return function(*args, **kwargs)
        except FMICallException as exc:
            raise FMUFailure(f"{self.name} FMU failed at t = {t:.6g} s: {what} returned "
                             f"{STATUS[getattr(exc, 'status', 3)]}. FMU log: {_log_tail(self.log)}") from None
        finally:
            self.busy_s += _time.perf_counter() - start

    def read(self, t: float) -> dict:
        """Every output at time ``t`` (a guarded fmi2GetReal / GetBoolean / GetInteger)."""
        return self.call(t, "fmi2GetReal", self.outputs)

    def do_step(self, t: float, h: float) -> None:
        self.call(t, "fmi2DoStep", self.fmu.doStep, currentCommunicationPoint=t, communicationStepSize=h)

    def close(self) -> None:
        try:
            self.fmu.terminate()
            self.fmu.freeInstance()
        except Exception:  # noqa: BLE001 - closing after a failure must not hide the failure
            pass
        shutil.rmtree(self.unzipped, ignore_errors=True)


def read_all(components: dict[str, Component], t: float) -> dict[str, dict]:
    """Every FMU's outputs at time ``t``: FMU name -> {output -> value}."""
    return {name: comp.read(t) for name, comp in components.items()}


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
