"""How the three FMUs exchange values: the connections, initialization, one communication step.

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
control.

The values travel as one flat row (:class:`Wiring`): every output of every
FMU in the results file's column order, read into it by each FMU's one
``fmi2GetReal`` (and ``GetBoolean``/``GetInteger``) per step; each FMU's
inputs are gathered from it by index arrays prepared once. The row is the one
array the FMUs write into, so a step allocates nothing in Python but the copy
of the row at its start.
"""
from __future__ import annotations

import numpy as np

from .components import Component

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
EXTRAPOLATED = {("gnt", "omega_r0"), ("gnt", "omega_l0")}   # to mid-step for the powertrain


class Wiring:
    """The flat row of every FMU's outputs and the index arrays that feed each FMU's inputs from it.

    ``row`` (float64) holds the outputs in ``columns`` order: the components' order, each FMU's Reals,
    Booleans, Integers (:attr:`cosim.components.Component.columns`), as in results.csv after ``time``.
    """

    def __init__(self, components: dict[str, Component]):
        self.components = components
        self.columns = [c for comp in components.values() for c in comp.columns]
        index = {c: k for k, c in enumerate(self.columns)}
        self.row = np.zeros(len(self.columns))
        self.inputs, self.sources, self.extrapolated = {}, {}, {}
        offset = 0
        for name, comp in components.items():
            wired = [(f"{src}.{out}", inp, (src, out) in EXTRAPOLATED) for src, out, dst, inp in CONNECTIONS
                     if dst == name]
            self.inputs[name] = comp.prepare(self.row, offset, [inp for _, inp, _ in wired])
            self.sources[name] = np.array([index[col] for col, _, _ in wired], dtype=np.intp)
            # (input position, source column) pairs: two per step, cheaper as Python scalars than as index arrays
            self.extrapolated[name] = [(k, index[col]) for k, (col, _, e) in enumerate(wired) if e]
            offset += len(comp.columns)

    def values(self, row: np.ndarray | None = None) -> dict:
        """"fmu.output" -> value of ``row`` (default: the current row)."""
        return dict(zip(self.columns, (self.row if row is None else row).tolist()))

    def read(self, name: str, t: float) -> None:
        self.components[name].read_into(t)

    def read_all(self, t: float) -> None:
        for name in self.components:
            self.read(name, t)

    def exchange(self, target: str, t: float, previous: np.ndarray | None = None,
                 end_estimate: np.ndarray | None = None) -> None:
        """Set ``target``'s inputs from the outputs connected to them (one fmi2SetReal).

        The wheel speeds (:data:`EXTRAPOLATED`) are, when iterating, the mean of the
        start and the estimated end of the step (``end_estimate``, a row); else, given the
        row of the step before (``previous``), extrapolated to mid-step; else (initialization) as read."""
        u = self.inputs[target]
        np.take(self.row, self.sources[target], out=u)
        for at, src in self.extrapolated[target]:
            value = float(u[at])
            if end_estimate is not None:           # iterated: the mean over the step
                u[at] = 0.5 * (value + float(end_estimate[src]))
            elif previous is not None:             # explicit: extrapolated to mid-step
                u[at] = value + 0.5 * (value - float(previous[src]))
        self.components[target].set_inputs(t)


def initialize(wiring: Wiring, t_end: float, parameters: dict | None) -> None:
    """Set up, initialize and leave the outputs at t = 0 in ``wiring.row``.

    ``parameters`` (FMU name -> {parameter -> value}) are set in initialization
    mode, before any output is read, so that FMUs built once serve many designs."""
    components = wiring.components
    for comp in components.values():
        comp.call(0.0, "fmi2SetupExperiment", comp.fmu.setupExperiment, startTime=0.0, stopTime=t_end)
        comp.call(0.0, "fmi2EnterInitializationMode", comp.fmu.enterInitializationMode)
    for name, values in (parameters or {}).items():
        if values:
            components[name].call(0.0, "fmi2SetReal (parameters)", components[name].set_reals, values)
    wiring.read_all(0.0)
    for name in ORDER:           # in causal order, so that each FMU starts from its inputs' initial values
        wiring.exchange(name, 0.0)
        wiring.read(name, 0.0)
    for comp in components.values():
        comp.call(0.0, "fmi2ExitInitializationMode", comp.fmu.exitInitializationMode)
    wiring.read_all(0.0)


class Jacobi:
    """Every FMU reads the others' outputs at t_k, then all step (what SSP tools do)."""

    iterations_used = 0

    def __init__(self, wiring: Wiring):
        self.wiring = wiring
        self.at_start = wiring.row.copy()  # the row at the start of the last step (what a failure records)

    def step(self, t: float, h: float) -> None:
        w = self.wiring
        np.copyto(self.at_start, w.row)
        for name in ORDER:
            w.exchange(name, t)
        for name in ORDER:
            w.components[name].do_step(t, h)
        w.read_all(t + h)


class GaussSeidel:
    """Causal order with the wheel speeds extrapolated to mid-step; ``iterations`` > 0 repeats each
    step (state rollback) until the wheel speeds at its end change by less than ``tol`` [rad/s]."""

    def __init__(self, wiring: Wiring, iterations: int = 0, tol: float = 1e-6):
        self.wiring, self.iterations, self.tol = wiring, iterations, tol
        self.previous = wiring.row.copy()  # the row at t_{k-1}; at t_0 that at t_0: no extrapolation
        self.at_start = wiring.row.copy()  # the row at the start of the step (what a failure records)
        self.iterations_used = 0           # repeated passes over the run

    def step(self, t: float, h: float) -> None:
        w = self.wiring
        np.copyto(self.at_start, w.row)
        if self.iterations:
            self.iterations_used += _iterated_step(w, self.at_start, self.previous, t, h, self.iterations, self.tol)
        else:
            _causal_pass(w, self.previous, None, t, h)
        self.previous, self.at_start = self.at_start, self.previous


def _causal_pass(w: Wiring, previous: np.ndarray, end_estimate: np.ndarray | None, t: float, h: float) -> None:
    """Driver, powertrain, vehicle in turn, each fed the outputs of those that stepped before it."""
    for name in ORDER:
        w.exchange(name, t, previous, end_estimate)
        w.components[name].do_step(t, h)
        w.read(name, t + h)


def _iterated_step(w: Wiring, at_start: np.ndarray, previous: np.ndarray, t: float, h: float, iterations: int,
                   tol: float) -> int:
    """Causal passes over one step, restoring every FMU's state (and the row at the start) before each
    repeat; leaves the last pass's outputs in the row and returns the number of repeats."""
    components = w.components
    states = {name: c.call(t, "fmi2GetFMUstate", c.fmu.getFMUstate) for name, c in components.items()}
    ext = [w.columns.index(f"gnt.{out}") for _, out in sorted(EXTRAPOLATED)]
    end_estimate = None
    used = 0
    try:
        for sweep in range(iterations + 1):
            if sweep:
                for name, comp in components.items():
                    comp.call(t, "fmi2SetFMUstate", comp.fmu.setFMUstate, states[name])
                np.copyto(w.row, at_start)
                used += 1
            _causal_pass(w, previous, end_estimate, t, h)
            change = float(np.max(np.abs(w.row[ext] - end_estimate[ext]))) if end_estimate is not None else np.inf
            end_estimate = w.row.copy()
            if change < tol:
                break
    finally:
        for name, state in states.items():
            components[name].fmu.freeFMUstate(state)
    return used


def scheme(coupling: str, wiring: Wiring, iterations: int, tol: float):
    """The coupling scheme named ``coupling`` ("jacobi", else Gauss-Seidel), starting from the row now."""
    return Jacobi(wiring) if coupling == "jacobi" else GaussSeidel(wiring, iterations, tol)
