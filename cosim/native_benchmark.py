"""The compiled master against the FMPy master on the same FMUs: wall time, real-time factor, cost per step.

:func:`compare_masters` prints the table (``examples/benchmark_cosim.py`` can call it); it returns the
numbers as well. Each master clocks the wall time of its communication steps (``stepping_s``) and inside every FMU's
calls while stepping (setReal, doStep, getReal); "master" is the rest of the steps: the exchange, the
extrapolation, the results file. The wall time also holds the set-up (unzipping, instantiation,
initialization; for the compiled master the process start and the run description).
"""
from __future__ import annotations

import tempfile
from dataclasses import replace
from pathlib import Path

from . import master, native_master
from .scenario import load_scenario


def step_costs(result) -> dict:
    """Wall time [s] of a run's communication steps by part: each FMU's calls, then "master" (the rest)."""
    parts = dict(result.fmu_time_s)
    parts["master"] = result.stepping_s - sum(parts.values())
    return parts


def compare_masters(scenario=None, step: float = 0.01, t_end: float | None = None, fmus: dict | None = None,
                    out=print) -> dict:
    """Run ``scenario`` (default: the default scenario; ``t_end`` shortens it) at ``step`` [s] through
    both masters on the same FMUs (``fmus``, else built with :func:`cosim.master.build_fmus`'s default
    backends into a temporary folder) and print wall time, real-time factor and the cost per step of
    each FMU and of the master. Returns {"fmpy": RunResult, "compiled": RunResult}."""
    scenario = scenario or load_scenario()
    if t_end:
        scenario = replace(scenario, t_end=t_end)
    native_master.master_executable()                  # compiled before the clock starts
    results = {}
    with tempfile.TemporaryDirectory(prefix="gnt-compare-masters-") as tmp:
        fmus = fmus or master.build_fmus(scenario, Path(tmp) / "fmus")
        results["fmpy"] = master.run(scenario, fmus, Path(tmp) / "fmpy.csv", progress=False, step=step)
        results["compiled"] = native_master.run(scenario, fmus, Path(tmp) / "compiled.csv", progress=False, step=step)
        identical = (Path(tmp) / "fmpy.csv").read_bytes() == (Path(tmp) / "compiled.csv").read_bytes()
        native = {name: native_master.all_native({name: path}) for name, path in fmus.items()}
    out(f"   {scenario.t_end:g} s at {step * 1e3:g} ms; FMUs: "
        + ", ".join(f"{name} {'native' if n else 'pythonfmu'}" for name, n in native.items())
        + f"; results.csv of the two masters {'identical' if identical else 'DIFFERENT'}")
    for engine, result in results.items():
        if not result.completed:
            out(f"   {engine}: stopped: {result.message}")
            continue
        out(f"   {engine:8} master: wall {result.wall_time_s:7.2f} s, real-time factor "
            f"{scenario.t_end / result.wall_time_s:7.1f}; stepping {result.stepping_s:7.2f} s, real-time factor "
            f"{scenario.t_end / result.stepping_s:7.1f}")
    if all(r.completed for r in results.values()):
        steps = results["fmpy"].steps
        parts = {engine: step_costs(result) for engine, result in results.items()}
        out(f"   cost per communication step [us] ({steps} steps):")
        out(f"     {'':10} {'fmpy':>9} {'compiled':>9}")
        for name in parts["fmpy"]:
            out(f"     {name:10} {parts['fmpy'][name] / steps * 1e6:9.2f} {parts['compiled'][name] / steps * 1e6:9.2f}")
        out(f"     {'total':10} {results['fmpy'].stepping_s / steps * 1e6:9.2f} "
            f"{results['compiled'].stepping_s / steps * 1e6:9.2f}")
        out(f"   compiled / fmpy: wall {results['compiled'].wall_time_s / results['fmpy'].wall_time_s:.3f}, "
            f"stepping {results['compiled'].stepping_s / results['fmpy'].stepping_s:.3f}")
    return results
