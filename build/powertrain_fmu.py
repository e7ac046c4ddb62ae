"""Recipe: Powertrain.fmu (FMI 2.0 Co-Simulation) from a powertrain TOML file.

The mode, the pack topology, the OCV grid and an efficiency map are structural;
every other constant is a parameter. Generic steps: :mod:`fmu_recipe`.
"""
from __future__ import annotations

import json
from pathlib import Path

from .fmu_recipe import (SCRIPT_HEADER, BuildError, build_fmu, build_tag, host_requirements_html,
                         stage_packages, variables_table_html)

MODEL_IDENTIFIER = "Powertrain"
PACKAGES = ("gnt_fmu", "powertrain")

BODY = '''    from {package}.fmu_slave import PowertrainSlave

    class Powertrain(PowertrainSlave):
        POWERTRAIN = {raw!r}

        def __init__(self, **kwargs):
            _balance_wrapper_refcount()
            super().__init__(**kwargs)
'''

__all__ = ["BuildError", "build_powertrain"]


def build_powertrain(powertrain_file: str | Path, out_dir: str | Path, cc: str | None = None) -> Path:
    """Build ``out_dir/Powertrain.fmu`` from ``powertrain_file`` (or a preset name); returns its path."""
    from gnt_fmu.variables import Variable
    from powertrain.config import load_powertrain
    from powertrain.variables import BOOLEAN_OUTPUTS, INPUTS, INTEGER_OUTPUTS, REAL_OUTPUTS, parameter_variables
    from gnt_fmu.validation import read_toml

    pt = load_powertrain(powertrain_file)            # validates
    path = Path(pt.name)
    raw = read_toml(path, "powertrain")
    tag = build_tag(json.dumps(raw, sort_keys=True).encode(), PACKAGES)

    def write_script(staging: Path):
        files = stage_packages(staging, tag, PACKAGES)
        script = staging / f"powertrain_slave_{tag}.py"   # not the name of the package copy
        body = BODY.format(package=f"powertrain_{tag}", raw=raw)
        script.write_text(SCRIPT_HEADER.format(model_identifier=MODEL_IDENTIFIER, source=path.name, tag=tag,
                                               body=body))
        return script, files, tag

    variables = {v.name: v for v in (*INPUTS, *REAL_OUTPUTS, *parameter_variables(raw))}
    variables.update((name, Variable(name, "1", text)) for name, text in (*BOOLEAN_OUTPUTS, *INTEGER_OUTPUTS))
    description = f"Electric drive ({pt.mode} mode) from {path.name}: two DC motors, gearboxes, choppers, battery"
    docs = f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>Powertrain</title></head><body>
<h1>Powertrain ({pt.mode} mode)</h1>
<p>Two brushed DC motors with gearboxes, their choppers and one battery pack (build tag {{tag}}). Wheel speeds
and torque requests in; delivered wheel torques, friction-brake torques, battery and loss outputs out.
Regeneration is limited, in this order, by the speed floor, the motor current, the chopper, the battery charge
acceptance and the SOC ceiling (cause codes 1-5); the rest becomes friction-brake torque.</p>
{host_requirements_html(MODEL_IDENTIFIER)}
{variables_table_html(variables)}
</body></html>
"""
    return build_fmu(MODEL_IDENTIFIER, f"powertrain_slave_{tag}", write_script, (), variables, description, docs,
                     Path(out_dir), cc)
