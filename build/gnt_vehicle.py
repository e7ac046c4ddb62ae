"""Recipe: GNTVehicle.fmu (FMI 2.0 Co-Simulation) from a vehicle TOML file.

The number of trailers, the hitch geometry and a height map are structural
(fixed at build time); everything else becomes a parameter. The generic steps
(private package copies, pythonfmu, model description, shim) are in
:mod:`fmu_recipe`.
"""
from __future__ import annotations

import json
from pathlib import Path

from .fmu_recipe import (SCRIPT_HEADER, BuildError, build_fmu, build_tag, host_requirements_html,
                         stage_packages, variables_table_html)

MODEL_IDENTIFIER = "GNTVehicle"
PACKAGES = ("gnt_fmu",)

BODY = '''    from {package}.fmu_slave import GNTVehicleSlave

    class GNTVehicle(GNTVehicleSlave):
        VEHICLE = {vehicle!r}
        HEIGHTMAP_FILE = {heightmap!r}

        def __init__(self, **kwargs):
            _balance_wrapper_refcount()
            super().__init__(**kwargs)
'''

__all__ = ["BuildError", "build_gnt_vehicle"]


def documentation(vehicle, variables: dict) -> str:
    from gnt_fmu import __version__

    return f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>GNTVehicle</title></head><body>
<h1>GNTVehicle ({vehicle.n_trailers} trailer(s))</h1>
<p>Generalized N-trailer mechanics as an FMI 2.0 Co-Simulation FMU, gnt-fmu {__version__}, build tag {{tag}}.
Torques in, wheel speeds out; the number of trailers and the hitch geometry are fixed in this build.</p>
{host_requirements_html(MODEL_IDENTIFIER)}
<h2>Behaviour</h2>
<p>Inputs are held constant over a communication step; between communication points DOP853 integrates with
error control (the tighter of the master's tolerance and the parameter <code>integrator.rtol</code>),
continuing across points while the inputs do not change. Bad inputs (NaN, infinite, negative brake torque) and
impossible parameters return fmi2Error, a jackknife fmi2Discard, each with a log message naming the variable,
value and rule; warnings and errors are logged even with logging off. FMU state get/set and serialization
include the integrator.</p>
{variables_table_html(variables)}
</body></html>
"""


def build_gnt_vehicle(vehicle_file: str | Path, out_dir: str | Path, cc: str | None = None) -> Path:
    """Build ``out_dir/GNTVehicle.fmu`` from ``vehicle_file`` (or a preset name); returns its path.

    Raises :class:`gnt_fmu.config.ConfigError` for an invalid vehicle file and
    :class:`BuildError` when a build step fails.
    """
    from gnt_fmu.config import load_vehicle, vehicle_to_dict
    from gnt_fmu.variables import INPUTS, output_variables, parameter_variables

    vehicle = load_vehicle(vehicle_file)
    raw = vehicle_to_dict(vehicle)
    heightmap_src = raw["terrain"].pop("heightmap", None)
    heightmap_bytes = Path(heightmap_src).read_bytes() if heightmap_src else None
    tag = build_tag(json.dumps(raw, sort_keys=True).encode() + (heightmap_bytes or b""), PACKAGES)

    def write_script(staging: Path):
        files = stage_packages(staging, tag, PACKAGES)
        heightmap_name = None
        if heightmap_bytes is not None:
            heightmap_name = f"heightmap_{tag}.csv"
            (staging / heightmap_name).write_bytes(heightmap_bytes)
            files.append(staging / heightmap_name)
        script = staging / f"gnt_vehicle_{tag}.py"
        body = BODY.format(package=f"gnt_fmu_{tag}", vehicle=raw, heightmap=heightmap_name)
        script.write_text(SCRIPT_HEADER.format(model_identifier=MODEL_IDENTIFIER, source=Path(vehicle_file).name,
                                               tag=tag, body=body))
        return script, files, tag

    n_segments = len(vehicle.segments)
    slip = vehicle.options.friction_model == "lugre"     # structural: the slip model has more outputs
    variables = {v.name: v for v in INPUTS}
    variables.update(output_variables(n_segments, slip))
    variables.update((v.name, v) for v in parameter_variables(n_segments, slip))
    description = (f"Generalized N-trailer mechanics, {vehicle.n_trailers} trailer(s), from "
                   f"{Path(vehicle_file).name}: exact nonholonomic dynamics, torques in, wheel speeds out")
    return build_fmu(MODEL_IDENTIFIER, f"gnt_vehicle_{tag}", write_script, (), variables, description,
                     documentation(vehicle, variables), Path(out_dir), cc)
