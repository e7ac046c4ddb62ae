"""``powertrain-fmu``: build the powertrain FMU.

Usage (this form is a contract)::

    powertrain-fmu build POWERTRAIN.toml -o DIR     # writes DIR/Powertrain.fmu

POWERTRAIN may be a preset name (husky_24V, husky_24V_map, hauler_48V_LFP, lumped_chain).
Exit status: 0 built, 2 invalid powertrain file, 3 a build step failed.
"""
from __future__ import annotations

import argparse
import sys


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="powertrain-fmu", description="Build Powertrain.fmu (FMI 2.0 CS).",
                                     epilog="Example: powertrain-fmu build husky_24V -o out/")
    sub = parser.add_subparsers(dest="command", required=True)
    build = sub.add_parser("build", help="build Powertrain.fmu from a powertrain file")
    build.add_argument("powertrain", help="powertrain TOML file or preset name")
    build.add_argument("-o", "--output", required=True, metavar="DIR", help="output folder")
    build.add_argument("--cc", default=None, help="C compiler for the FMU's shim (default: $CC or cc)")
    args = parser.parse_args(argv)
    from gnt_fmu.validation import ConfigError
    from gnt_fmu_build.powertrain_fmu import BuildError, build_powertrain

    try:
        path = build_powertrain(args.powertrain, args.output, cc=args.cc)
    except ConfigError as exc:
        print(f"powertrain-fmu: error: {exc}", file=sys.stderr)
        return 2
    except (BuildError, OSError) as exc:
        print(f"powertrain-fmu: error: {exc}", file=sys.stderr)
        return 3
    print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
