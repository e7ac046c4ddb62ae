"""Recipe: Driver.fmu (FMI 2.0 Co-Simulation) from a driver TOML file (cycle, route, controller)."""
from __future__ import annotations

import json
from pathlib import Path

from .fmu_recipe import (SCRIPT_HEADER, BuildError, build_fmu, build_tag, host_requirements_html,
                         stage_packages, variables_table_html)

MODEL_IDENTIFIER = "Driver"
PACKAGES = ("gnt_fmu", "cosim")

BODY = '''    from {package}.driver_fmu_slave import DriverSlave

    class Driver(DriverSlave):
        DRIVER = {raw!r}

        def __init__(self, **kwargs):
            _balance_wrapper_refcount()
            super().__init__(**kwargs)
'''

__all__ = ["BuildError", "build_driver"]


def build_driver(driver_file: str | Path, out_dir: str | Path, cc: str | None = None) -> Path:
    """Build ``out_dir/Driver.fmu`` from ``driver_file``; returns its path."""
    from cosim.driver_config import load_driver
    from cosim.driver_fmu_slave import BOOLEANS, INPUTS, OUTPUTS, parameter_variables
    from gnt_fmu.validation import read_toml
    from gnt_fmu.variables import Variable

    load_driver(driver_file)                          # validates
    raw = read_toml(Path(driver_file), "driver")
    tag = build_tag(json.dumps(raw, sort_keys=True).encode(), PACKAGES)

    def write_script(staging: Path):
        files = stage_packages(staging, tag, PACKAGES)
        script = staging / f"driver_slave_{tag}.py"
        script.write_text(SCRIPT_HEADER.format(model_identifier=MODEL_IDENTIFIER, source=Path(driver_file).name,
                                               tag=tag, body=BODY.format(package=f"cosim_{tag}", raw=raw)))
        return script, files, tag

    variables = {v.name: v for v in (*INPUTS, *OUTPUTS, *parameter_variables())}
    variables.update((name, Variable(name, "1", text)) for name, text in BOOLEANS)
    docs = f"""<!DOCTYPE html><html><head><meta charset="utf-8"><title>Driver</title></head><body>
<h1>Driver</h1><p>Speed cycle with feed-forward PI and anti-windup, pure-pursuit steering; build tag {{tag}}.</p>
{host_requirements_html(MODEL_IDENTIFIER)}
{variables_table_html(variables)}
</body></html>
"""
    return build_fmu(MODEL_IDENTIFIER, f"driver_slave_{tag}", write_script, (), variables,
                     "Driver of the GNT co-simulation: cycle following and route steering", docs, Path(out_dir), cc)
