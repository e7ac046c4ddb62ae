"""Co-simulation master on FMPy's low-level FMI 2 API: driver, powertrain and vehicle FMUs.

The run, in the files that do each part: :mod:`cosim.components` instantiates
the FMUs and guards every FMI call, :mod:`cosim.coupling` holds the
connections, the initialization and the coupling schemes (Gauss-Seidel with
mid-step extrapolation, optionally iterated with state rollback; Jacobi),
:mod:`cosim.recorder` writes results.csv as it goes and :mod:`cosim.progress`
shows how far it got. A failing FMU (Discard, Error) stops the run with a
message naming the FMU, the time and its log; the results up to that time stay
on disk.
"""
from __future__ import annotations

import time as _time
from dataclasses import dataclass, field
from pathlib import Path

from .components import STATUS, Component, FMUFailure, instantiated, recording_callbacks
from .coupling import CONNECTIONS, EXTRAPOLATED, ORDER, Wiring, initialize, scheme
from .progress import Progress
from .recorder import ResultsRecorder

# the master's own names, and those that tests, examples and cosim.ssp import from here
__all__ = ["run", "build_fmu", "build_fmus", "RunResult", "FMUFailure", "Component", "recording_callbacks",
           "STATUS", "CONNECTIONS", "ORDER", "EXTRAPOLATED"]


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
    fmu_time_s: dict = field(default_factory=dict)  # FMU name -> wall time inside its FMI calls while stepping [s]
    stepping_s: float = 0.0                        # wall time of the communication steps (no set-up) [s]


# the backend each FMU of a co-simulation is built with by default (fmu_packaging.recipes.BACKENDS)
BACKEND = {"gnt": "native", "powertrain": "native", "driver": "native"}


def build_fmu(name: str, scenario, target: Path, backend: str | None = None, targets: tuple | None = None) -> Path:
    """Build the scenario's FMU ``name`` (one of :data:`ORDER`) into ``target`` with ``backend`` ("native" or
    "python"; None: :data:`BACKEND`); ``targets``: a native FMU's platforms (None: linux64 and win64)."""
    from fmu_packaging.recipes import build_driver, build_gnt_vehicle, build_powertrain

    builders = {"gnt": (build_gnt_vehicle, scenario.vehicle), "powertrain": (build_powertrain, scenario.powertrain),
                "driver": (build_driver, scenario.driver)}
    builder, source = builders[name]
    backend = backend or BACKEND[name]
    if backend == "native" and targets:
        return builder(source, target, backend=backend, targets=tuple(targets))
    return builder(source, target, backend=backend)


def build_fmus(scenario, fmu_dir: Path, backends: dict | None = None) -> dict[str, Path]:
    """Build the three FMUs of a scenario into ``fmu_dir/<name>`` (``backends``: name -> backend, see
    :data:`BACKEND`)."""
    return {name: build_fmu(name, scenario, fmu_dir / name, (backends or {}).get(name))
            for name in ("gnt", "powertrain", "driver")}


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
    start_wall = _time.perf_counter()
    try:
        with instantiated(fmus, ORDER) as components:
            wiring = Wiring(components)
            initialize(wiring, scenario.t_end, parameters)
            coupled = scheme(coupling or scenario.coupling, wiring, iterations, iteration_tol)
            return _steps(scenario, wiring, coupled, h, results_csv, progress, start_wall)
    except FMUFailure as exc:        # instantiation or initialization: nothing recorded yet
        return RunResult(False, str(exc), 0.0, {}, {}, _time.perf_counter() - start_wall, 0)


PROGRESS_EVERY_STEPS = 64            # the progress bar looks at the clock this often


def _steps(scenario, wiring: Wiring, coupled, h, results_csv, progress, start_wall) -> RunResult:
    """The communication steps from the initialized FMUs, each recorded; stops at an FMU's failure."""
    initial = wiring.values()
    n_steps = int(round(scenario.t_end / h))
    show = Progress(scenario.t_end, progress)
    step, row = coupled.step, wiring.row
    for comp in wiring.components.values():      # from here on: the cost per step (set-up is in wall_time_s)
        comp.busy_s = 0.0
    start_steps = _time.perf_counter()
    with ResultsRecorder(results_csv, wiring.columns, scenario.output_interval, h, n_steps) as recorder:
        recorder.write(0.0, row)
        for k in range(n_steps):
            t = k * h
            try:
                step(t, h)
            except FMUFailure as exc:    # the outputs are still those at t: record them, then stop
                recorder.stopped(t, coupled.at_start)
                return RunResult(False, str(exc), t, wiring.values(coupled.at_start), initial,
                                 _time.perf_counter() - start_wall, k)
            recorder.sample(k + 1, row)
            if k % PROGRESS_EVERY_STEPS == 0:
                show((k + 1) * h)
    stepping = _time.perf_counter() - start_steps
    show(n_steps * h, done=True)
    return RunResult(True, "completed", n_steps * h, wiring.values(), initial, _time.perf_counter() - start_wall,
                     n_steps, coupled.iterations_used,
                     {name: comp.busy_s for name, comp in wiring.components.items()}, stepping)
