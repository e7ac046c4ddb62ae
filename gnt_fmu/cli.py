"""``gnt-sim``: direct simulation of a GNT vehicle file.

Usage (this form is a contract)::

    gnt-sim VEHICLE.toml --tau-r EXPR --tau-l EXPR --t-end T --dt-out D -o OUT.csv

EXPR is a number [N m], an expression in ``t`` [s] with numpy as ``np``
(``"0.1 + 0.01*np.sin(t)"``), or a CSV table of time and torque. Writes
``OUT.csv``, ``OUT.meta.json`` (units, run information) and PNG plots
``OUT_<plot>.png``.

Examples::

    gnt-sim G3T --tau-r 0.10 --tau-l 0.11 --t-end 25 --dt-out 0.05 -o out/g3t.csv
    gnt-sim my_vehicle.toml --tau-r "np.where(t < 5, 1.0, -0.5)" --tau-l 1.0 \\
        --tau-brake-r 0 --t-end 10 --dt-out 0.01 -o out/run.csv

Exit status: 0 done, 2 bad input (an input that breaks its rule during the run
stops it, results up to there are written), 3 stopped by a jackknife (results
up to the stop are written), 4 integration failure.
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

from .config import ConfigError, load_vehicle
from .inputs import SignalError, parse_signal
from .integration import Tolerances


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="gnt-sim", description="Direct simulation of a tractor with N trailers (GNT).",
        epilog="Example: gnt-sim G3T --tau-r 0.1 --tau-l 0.11 --t-end 25 --dt-out 0.05 -o out/g3t.csv",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("vehicle", help="vehicle TOML file, or a preset name (G1T, G2T, G3T, unicycle, husky_G2T)")
    parser.add_argument("--tau-r", required=True, metavar="EXPR", help="right drive torque [N m]: number, expression in t, or CSV")
    parser.add_argument("--tau-l", required=True, metavar="EXPR", help="left drive torque [N m]")
    parser.add_argument("--tau-brake-r", default="0", metavar="EXPR", help="right friction-brake torque magnitude [N m] (>= 0)")
    parser.add_argument("--tau-brake-l", default="0", metavar="EXPR", help="left friction-brake torque magnitude [N m] (>= 0)")
    parser.add_argument("--t-end", required=True, type=float, metavar="T", help="end time [s]")
    parser.add_argument("--dt-out", required=True, type=float, metavar="D", help="output interval [s]")
    parser.add_argument("-o", "--output", required=True, metavar="OUT.csv", help="results CSV file")
    parser.add_argument("--rtol", type=float, default=Tolerances.rtol, help="relative tolerance (default %(default)g)")
    parser.add_argument("--atol", type=float, default=Tolerances.atol, help="absolute tolerance (default %(default)g)")
    parser.add_argument("--method", default=Tolerances.method, help="scipy solve_ivp method (default %(default)s)")
    parser.add_argument("--no-plots", action="store_true", help="write the CSV only")
    parser.add_argument("--quiet", action="store_true", help="no progress output")
    return parser


class Progress:
    """A one-line progress report on stderr, at most every 0.5 s of wall time."""

    def __init__(self, quiet: bool):
        self.quiet = quiet
        self.start = time.perf_counter()
        self.last = -1.0

    def __call__(self, t: float, t_end: float) -> None:
        now = time.perf_counter() - self.start
        if self.quiet or (now - self.last < 0.5 and t < t_end):
            return
        self.last = now
        frac = t / t_end
        eta = now / frac - now if frac > 0 else float("nan")
        bar = "#" * int(30 * frac)
        print(f"\r[{bar:<30}] t = {t:8.3f} / {t_end:g} s  {100 * frac:5.1f} %  elapsed {now:6.1f} s  eta {eta:6.1f} s",
              end="" if t < t_end else "\n", file=sys.stderr, flush=True)


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    from .results import write_csv, write_metadata
    from .simulation import simulate

    try:
        vehicle = load_vehicle(args.vehicle)
        signals = {name: parse_signal(getattr(args, name.replace("-", "_")), f"--{name}")
                   for name in ("tau-r", "tau-l", "tau-brake-r", "tau-brake-l")}
        tolerances = Tolerances(rtol=args.rtol, atol=args.atol, method=args.method)
        for flag, value in (("--t-end", args.t_end), ("--dt-out", args.dt_out)):
            if not (math.isfinite(value) and value > 0):
                raise SignalError(f"{flag} = {value}: must be finite and > 0")
    except (ConfigError, SignalError, ValueError) as exc:
        print(f"gnt-sim: error: {exc}", file=sys.stderr)
        return 2
    try:
        result = simulate(vehicle, signals["tau-r"], signals["tau-l"], args.t_end, args.dt_out,
                          tau_brake_r=signals["tau-brake-r"], tau_brake_l=signals["tau-brake-l"],
                          tolerances=tolerances, progress=Progress(args.quiet))
    except Exception as exc:  # a user expression or the integrator failed: report, don't trace back
        print(f"\ngnt-sim: error: simulation failed: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 4
    out = Path(args.output)
    try:
        write_csv(result, out)
        write_metadata(result, out.with_suffix(".meta.json"), vehicle=str(args.vehicle),
                       tolerances=vars(tolerances), command=sys.argv)
        written = [out, out.with_suffix(".meta.json")]
        if not args.no_plots:
            from .plots import write_plots

            written += write_plots(result, vehicle, out.with_suffix(""))
    except OSError as exc:
        print(f"gnt-sim: error: -o = {str(out)!r}: cannot write results ({exc.strerror or exc})", file=sys.stderr)
        return 2
    if not args.quiet:
        print(f"wrote {', '.join(str(p) for p in written)}", file=sys.stderr)
        print(f"t = {result.time[-1]:.6g} s: x0 = {result['x0'][-1]:.6g} m, y0 = {result['y0'][-1]:.6g} m, "
              f"v0 = {result['v0'][-1]:.6g} m/s, E_mech = {result['E_mech'][-1]:.6g} J, "
              f"E_regen = {result['E_regen'][-1]:.6g} J", file=sys.stderr)
    if result.jackknife:
        print(f"gnt-sim: stopped: {result.jackknife.message}", file=sys.stderr)
        return 3
    if result.error:
        print(f"gnt-sim: error: stopped at t = {result.time[-1]:.6g} s (results up to there written): "
              f"{result.error}", file=sys.stderr)
        return 2 if result.error_kind == "input" else 4
    return 0


if __name__ == "__main__":
    sys.exit(main())
