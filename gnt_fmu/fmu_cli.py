"""``gnt-fmu``: build the GNT mechanics FMU.

Usage (this form is a contract)::

    gnt-fmu build VEHICLE.toml -o DIR      # writes DIR/GNTVehicle.fmu

VEHICLE may also be a preset name (G1T, G2T, G3T, unicycle, husky_G2T).
Exit status: 0 built, 2 invalid vehicle file, 3 a build step failed.
"""
from __future__ import annotations

import argparse
import sys


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="gnt-fmu", description="Build FMI 2.0 Co-Simulation FMUs of gnt-fmu.",
                                     epilog="Example: gnt-fmu build G3T -o out/")
    sub = parser.add_subparsers(dest="command", required=True)
    build = sub.add_parser("build", help="build GNTVehicle.fmu from a vehicle file")
    build.add_argument("vehicle", help="vehicle TOML file or preset name")
    build.add_argument("-o", "--output", required=True, metavar="DIR", help="output folder")
    build.add_argument("--cc", default=None, help="C compiler for the FMU's shim (default: $CC or cc)")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    from gnt_fmu.config import ConfigError
    from gnt_fmu_build.gnt_vehicle import BuildError, build_gnt_vehicle

    try:
        path = build_gnt_vehicle(args.vehicle, args.output, cc=args.cc)
    except ConfigError as exc:
        print(f"gnt-fmu: error: {exc}", file=sys.stderr)
        return 2
    except (BuildError, OSError) as exc:
        print(f"gnt-fmu: error: {exc}", file=sys.stderr)
        return 3
    print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
