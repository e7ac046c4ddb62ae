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

``outputs`` everywhere is FMU name -> {output -> value}, the last values read.
"""
from __future__ import annotations

from .components import Component, read_all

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


def _copy(outputs: dict) -> dict:
    return {key: dict(values) for key, values in outputs.items()}


def exchange(components: dict[str, Component], outputs: dict, target: str, previous: dict | None = None,
             end_estimate: dict | None = None, t: float = 0.0) -> None:
    """Set ``target``'s inputs from the outputs connected to them.

    The wheel speeds (:data:`EXTRAPOLATED`) are, when iterating, the mean of the
    start and the estimated end of the step; else, given the outputs of the step
    before (``previous``), extrapolated to mid-step; else (initialization) as read."""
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
    comp.call(t, "fmi2SetReal", comp.set_reals, values)


def initialize(components: dict[str, Component], t_end: float, parameters: dict | None) -> dict:
    """Set up, initialize and return the outputs at t = 0.

    ``parameters`` (FMU name -> {parameter -> value}) are set in initialization
    mode, before any output is read, so that FMUs built once serve many designs."""
    for comp in components.values():
        comp.call(0.0, "fmi2SetupExperiment", comp.fmu.setupExperiment, startTime=0.0, stopTime=t_end)
        comp.call(0.0, "fmi2EnterInitializationMode", comp.fmu.enterInitializationMode)
    for name, values in (parameters or {}).items():
        if values:
            components[name].call(0.0, "fmi2SetReal (parameters)", components[name].set_reals, values)
    outputs = read_all(components, 0.0)
    for name in ORDER:           # in causal order, so that each FMU starts from its inputs' initial values
        exchange(components, outputs, name)
        outputs[name] = components[name].read(0.0)
    for comp in components.values():
        comp.call(0.0, "fmi2ExitInitializationMode", comp.fmu.exitInitializationMode)
    return read_all(components, 0.0)


class Jacobi:
    """Every FMU reads the others' outputs at t_k, then all step (what SSP tools do)."""

    iterations_used = 0

    def step(self, components: dict[str, Component], outputs: dict, t: float, h: float) -> dict:
        for name in ORDER:
            exchange(components, outputs, name, t=t)
        for name in ORDER:
            components[name].do_step(t, h)
        return read_all(components, t + h)


class GaussSeidel:
    """Causal order with the wheel speeds extrapolated to mid-step; ``iterations`` > 0 repeats each
    step (state rollback) until the wheel speeds at its end change by less than ``tol`` [rad/s]."""

    def __init__(self, outputs: dict, iterations: int = 0, tol: float = 1e-6):
        self.iterations, self.tol = iterations, tol
        self.previous = _copy(outputs)   # outputs at t_{k-1}; at t_0 those at t_0: no extrapolation
        self.iterations_used = 0         # repeated passes over the run

    def step(self, components: dict[str, Component], outputs: dict, t: float, h: float) -> dict:
        at_start = _copy(outputs)
        if self.iterations:
            outputs, used = _iterated_step(components, at_start, self.previous, t, h, self.iterations, self.tol)
            self.iterations_used += used
        else:
            outputs = _causal_pass(components, at_start, self.previous, None, t, h)
        self.previous = at_start
        return outputs


def _causal_pass(components, at_start: dict, previous: dict, end_estimate: dict | None, t: float, h: float) -> dict:
    """Driver, powertrain, vehicle in turn, each fed the outputs of those that stepped before it."""
    outputs = _copy(at_start)
    for name in ORDER:
        exchange(components, outputs, name, previous, end_estimate, t)
        components[name].do_step(t, h)
        outputs[name] = components[name].read(t + h)
    return outputs


def _iterated_step(components, at_start, previous, t, h, iterations, tol) -> tuple[dict, int]:
    """Causal passes over one step, restoring every FMU's state before each repeat; returns the
    last pass's outputs and the number of repeats."""
    states = {name: c.call(t, "fmi2GetFMUstate", c.fmu.getFMUstate) for name, c in components.items()}
    end_estimate = None
    used = 0
    try:
        for sweep in range(iterations + 1):
            if sweep:
                for name, comp in components.items():
                    comp.call(t, "fmi2SetFMUstate", comp.fmu.setFMUstate, states[name])
                used += 1
            outputs = _causal_pass(components, at_start, previous, end_estimate, t, h)
            change = (max(abs(outputs["gnt"][out] - end_estimate[out]) for _, out in EXTRAPOLATED)
                      if end_estimate is not None else float("inf"))
            end_estimate = outputs["gnt"]
            if change < tol:
                break
    finally:
        for name, state in states.items():
            components[name].fmu.freeFMUstate(state)
    return outputs, used


def scheme(coupling: str, outputs: dict, iterations: int, tol: float):
    """The coupling scheme named ``coupling`` ("jacobi", else Gauss-Seidel), starting from ``outputs``."""
    return Jacobi() if coupling == "jacobi" else GaussSeidel(outputs, iterations, tol)
