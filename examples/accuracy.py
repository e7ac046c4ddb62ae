"""Co-simulation accuracy against the monolithic reference (prints numbers; not a test).

Runs the default scenario (or its first ``--t-end`` seconds) as a co-simulation
at 1, 5, 10 and 20 ms communication steps and as one ODE (cosim.monolithic),
and prints the errors in final position, energy drawn and energy recovered,
plus wall times and real-time factors measured in the same run.

Run:  python examples/accuracy.py [--t-end 60] [--steps 0.02 0.01 0.005 0.001]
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
    parser.add_argument("--steps", type=float, nargs="+", default=[0.02, 0.01, 0.005, 0.001])
    args = parser.parse_args(argv)
    sys.stdout.reconfigure(line_buffering=True)      # long run: show each line as it comes
    scenario = load_scenario()
    if args.t_end:
        scenario = replace(scenario, t_end=args.t_end)
    start = time.perf_counter()
    ref = Monolithic(scenario).run()
    ref_wall = time.perf_counter() - start
    print(f"default scenario, {scenario.t_end:g} s; monolithic reference (LSODA rtol 1e-8): {ref_wall:.1f} s wall "
          f"(real-time factor {scenario.t_end / ref_wall:.1f}), {ref['n_rhs']} RHS calls")
    print(f"   x0 = {ref['gnt.x0']:.4f} m, E_batt = {ref['powertrain.E_batt']:.3f} J, "
          f"E_regen_batt = {ref['powertrain.E_regen_batt']:.4f} J")
    print(f"   {'step':>6} {'wall [s]':>8} {'RTF':>5} {'position err [m]':>16} {'E_batt err':>10} "
          f"{'E_regen err':>11}")
    with tempfile.TemporaryDirectory() as tmp:
        fmus = master.build_fmus(scenario, Path(tmp) / "fmus")
        for h in args.steps:
            result = master.run(scenario, fmus, Path(tmp) / f"r{h}.csv", progress=False, step=h)
            f = result.final
            if not result.completed:
                print(f"   {h * 1e3:4g} ms  unstable or failed: {result.message}")
                continue
            pos = ((f["gnt.x0"] - ref["gnt.x0"]) ** 2 + (f["gnt.y0"] - ref["gnt.y0"]) ** 2) ** 0.5
            e_err = (f["powertrain.E_batt"] - ref["powertrain.E_batt"]) / ref["powertrain.E_batt"]
            r_err = ((f["powertrain.E_regen_batt"] - ref["powertrain.E_regen_batt"]) / ref["powertrain.E_regen_batt"]
                     if ref["powertrain.E_regen_batt"] > 0 else float("nan"))
            print(f"   {h * 1e3:4g} ms {result.wall_time_s:8.1f} {scenario.t_end / result.wall_time_s:5.1f} "
                  f"{pos:16.4f} {100 * e_err:9.3f}% {100 * r_err:10.3f}%")


if __name__ == "__main__":
    main()
