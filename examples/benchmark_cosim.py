"""Benchmark of the co-simulation (prints numbers; not a test).

The default scenario at a 10 ms communication step, all in this run:

* the FMPy master (:mod:`cosim.master`) with the native FMUs (C binaries, the default) and with the
  python-backend FMUs (pythonfmu), each with its cost per communication step split by FMU (wall time
  inside its FMI calls: setReal, doStep, getReal) and the master (the rest: exchange, extrapolation,
  results file, progress; instantiation and initialization are counted apart);
* the compiled path (:mod:`cosim.native_master`: the project's master in C stepping the native FMUs);
* the monolithic reference (one ODE, LSODA rtol 1e-8);
* one 1369 s run of the default vehicle and powertrain (examples/long_cycle/) on the compiled path.

Run:  python examples/benchmark_cosim.py [--t-end 200] [--step 0.01] [--skip-python]
Machines here are shared and noisy: compare the ratios of one run.
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from cosim import master, native_master  # noqa: E402
from cosim.monolithic import Monolithic  # noqa: E402
from cosim.scenario import load_scenario  # noqa: E402

LONG_CYCLE = Path(__file__).resolve().parent / "long_cycle" / "scenario.toml"


def build(scenario, folder: Path, backend: str) -> dict:
    start = time.perf_counter()
    fmus = master.build_fmus(scenario, folder, dict.fromkeys(master.ORDER, backend))
    print(f"   {backend} FMUs built in {time.perf_counter() - start:.1f} s")
    return fmus


def report(label: str, scenario, result) -> float:
    """Print a run's wall time, real-time factor and cost per step by part; returns the stepping wall time."""
    assert result.completed, result.message
    n, stepping = result.steps, result.stepping_s
    parts = dict(result.fmu_time_s)
    parts["master"] = stepping - sum(parts.values())
    print(f"{label}: wall {result.wall_time_s:7.2f} s, real-time factor {scenario.t_end / result.wall_time_s:7.1f}; "
          f"stepping {stepping:.2f} s, real-time factor {scenario.t_end / stepping:.1f} (the rest: instantiation "
          "and initialization)")
    print("   cost per communication step: " + ", ".join(f"{name} {seconds / n * 1e6:.1f} us"
                                                        for name, seconds in parts.items())
          + f"; total {stepping / n * 1e6:.1f} us")
    return stepping


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--t-end", type=float, default=None, help="simulate only this long [s]")
    parser.add_argument("--step", type=float, default=0.01, help="communication step [s]")
    parser.add_argument("--skip-python", action="store_true", help="leave out the python-backend FMUs (slow)")
    args = parser.parse_args(argv)
    sys.stdout.reconfigure(line_buffering=True)
    scenario = load_scenario()
    if args.t_end:
        scenario = replace(scenario, t_end=args.t_end)
    print(f"default scenario, {scenario.t_end:g} s at {args.step * 1e3:g} ms")
    walls = {}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for backend in ("native",) + (() if args.skip_python else ("python",)):
            fmus = build(scenario, tmp / backend, backend)
            result = master.run(scenario, fmus, tmp / f"{backend}.csv", progress=False, step=args.step)
            walls[backend] = report(f"FMPy master, {backend} FMUs", scenario, result)
            if backend == "native":
                compiled = native_master.run(scenario, fmus, tmp / "compiled.csv", progress=False, step=args.step)
                walls["compiled"] = report("compiled path (C master), native FMUs", scenario, compiled)
        start = time.perf_counter()
        Monolithic(scenario).run()
        walls["monolithic"] = time.perf_counter() - start
        print(f"monolithic reference (one ODE, LSODA): wall {walls['monolithic']:7.2f} s, real-time factor "
              f"{scenario.t_end / walls['monolithic']:7.1f}")
        print("wall-time ratios of this run: " + ", ".join(
            f"{a} / {b} {walls[a] / walls[b]:.3g}" for a, b in (("python", "native"), ("native", "compiled"),
                                                                 ("monolithic", "native"),
                                                                 ("monolithic", "compiled")) if a in walls))
        cycle = load_scenario(LONG_CYCLE)
        fmus = master.build_fmus(cycle, tmp / "cycle")
        start = time.perf_counter()
        long_run = native_master.run(cycle, fmus, tmp / "cycle.csv", progress=False)
        wall = time.perf_counter() - start
        assert long_run.completed, long_run.message
        print(f"one {cycle.t_end:g} s cycle ({LONG_CYCLE.parent.name}/), default vehicle and powertrain, compiled "
              f"path: {wall * 1e3:.0f} ms wall including process start and results file ({long_run.steps} steps, "
              f"real-time factor {cycle.t_end / wall:.0f}); a 1-D quasi-static tool (FASTSim): about 40 ms")


if __name__ == "__main__":
    main()
