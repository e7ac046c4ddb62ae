"""``powertrain-fmu``: build the powertrain FMU.

Usage (this form is a contract)::

    powertrain-fmu build POWERTRAIN.toml -o DIR     # writes DIR/Powertrain.fmu (native C binaries, linux64 and win64)
    powertrain-fmu build POWERTRAIN.toml -o DIR --backend python     # the pythonfmu FMU

POWERTRAIN may be a preset name (husky_24V, husky_24V_map, hauler_48V_LFP, lumped_chain).
Exit status: 0 built, 2 invalid powertrain file, 3 a build step failed.
"""
from __future__ import annotations

import sys


def main(argv: list[str] | None = None) -> int:
    from fmu_packaging.recipe import build_command
    from fmu_packaging.recipes import build_powertrain

    return build_command("powertrain-fmu", "powertrain", build_powertrain, argv,
                         backends=("native", "python"))


if __name__ == "__main__":
    sys.exit(main())
