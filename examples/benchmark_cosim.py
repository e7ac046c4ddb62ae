"""Benchmark of the co-simulation (prints numbers; not a test).

The default scenario at a 10 ms communication step through the three FMUs
(master on FMPy) and as the monolithic reference (one ODE, LSODA rtol 1e-8),
both in this run; then the cost per communication step split by FMU (wall
time inside its FMI calls: setReal, doStep, getReal) and the master (the
rest: exchange, extrapolation, results file, progress).

Run:  python examples/benchmark_cosim.py [--t-end 200] [--step 0.01]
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

from cosim import master  # noqa: E402
from cosim.monolithic import Monolithic  # noqa: E402
from cosim.scenario import load_scenario  # noqa: E402


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--t-end", type=float, default=None, help="simulate only this long [s]")
    parser.add_argument("--step", type=float, default=0.01, help="communication step [s]")
    args = parser.parse_args(argv)
    sys.stdout.reconfigure(line_buffering=True)
    scenario = load_scenario()
    if args.t_end:
        scenario = replace(scenario, t_end=args.t_end)
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        fmus = master.build_fmus(scenario, Path(tmp) / "fmus")
        print(f"default scenario, {scenario.t_end:g} s; building the three FMUs: {time.perf_counter() - start:.1f} s")
        result = master.run(scenario, fmus, Path(tmp) / "results.csv", progress=False, step=args.step)
    start = time.perf_counter()
    Monolithic(scenario).run()
    mono = time.perf_counter() - start
    cosim = result.wall_time_s
    print(f"   co-simulation at {args.step * 1e3:g} ms: wall {cosim:6.1f} s, real-time factor {scenario.t_end / cosim:5.2f}")
    print(f"   monolithic reference:     wall {mono:6.1f} s, real-time factor {scenario.t_end / mono:5.2f}")
    print(f"   co-simulation / monolithic wall time: {cosim / mono:.2f}")
    n = result.steps
    parts = dict(result.fmu_time_s)
    parts["master"] = cosim - sum(parts.values())
    print(f"   cost per communication step ({n} steps; master includes instantiation and initialization):")
    for name, seconds in parts.items():
        print(f"     {name:10} {seconds / n * 1e3:7.3f} ms  {100 * seconds / cosim:5.1f} %")
    print(f"     {'total':10} {cosim / n * 1e3:7.3f} ms")


if __name__ == "__main__":
    main()
