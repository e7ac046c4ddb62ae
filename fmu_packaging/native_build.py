"""The native GNTVehicle.fmu: C binaries for Linux and Windows, Co-Simulation and Model Exchange, no Python at run
time (``gnt-fmu build``'s default backend).

Steps of :func:`build_native_gnt_vehicle`:

1. validate the vehicle file and take the FMU's variables from the same table as the pythonfmu backend
   (:func:`fmu_packaging.recipes.prepare_vehicle`; :func:`fmu_packaging.native_data.gnt_scalars` gives the
   value references, causality, variability and start texts the Python slave registers), plus the continuous
   states and their derivatives (:func:`fmu_packaging.native_data.model_exchange`);
2. generate ``gnt_vehicle_data.c``, the vehicle's structural data and parameter defaults
   (:func:`fmu_packaging.native_data.vehicle_data_source`);
3. write ``modelDescription.xml`` with the one writer (:func:`fmu_packaging.model_description.describe`,
   ``needsExecutionTool="false"``) and ``documentation/index.html`` (the minimum host);
4. compile the FMI wrapper, the model (``build/native/gnt_vehicle/``), the mechanics
   (``build/native/gnt_fmu/``), the solvers (``build/native/solvers/``) and the generated data with zig for
   ``linux64`` (glibc 2.17) and ``win64`` (:func:`fmu_packaging.native_toolchain.build_native_fmu`), and zip.

A missing compiler is a :class:`fmu_packaging.native_toolchain.ToolchainError` (a
:class:`~fmu_packaging.recipe.BuildError`) that says how to install it.
"""
from __future__ import annotations

import hashlib
import html
import tempfile
import uuid
from datetime import datetime, timezone
from pathlib import Path

from . import native_data, native_toolchain
from .model_description import describe

ROOT = Path(__file__).resolve().parents[1]
NATIVE = ROOT / "build" / "native"
VEHICLE_DIR = NATIVE / "gnt_vehicle"
MECHANICS_DIR = NATIVE / "gnt_fmu"
SOLVERS_DIR = NATIVE / "solvers"
MODEL_SOURCES = ("gnt_vehicle.c", "stepper.c", "checks.c")
MECHANICS_SOURCES = ("kinematics.c", "dynamics.c", "forces.c", "power.c", "terrain.c", "slip.c", "model.c")
SOLVER_SOURCES = ("ode_common.c", "dop853.c", "rodas5p.c")
MODEL_IDENTIFIER = "GNTVehicle"

MINIMUM_HOST = ("Linux x86_64 with glibc 2.17 or later (RHEL/CentOS 7, Ubuntu 14.04, Debian 8 and newer); "
                "Windows 10 or later, x64, with the universal C runtime (part of Windows 10)")


def c_sources() -> list[Path]:
    """The tracked C sources of the native GNTVehicle (the generated data file comes on top)."""
    return ([VEHICLE_DIR / s for s in MODEL_SOURCES] + [MECHANICS_DIR / s for s in MECHANICS_SOURCES]
            + [SOLVERS_DIR / s for s in SOLVER_SOURCES])


def c_headers() -> list[Path]:
    return sorted([*VEHICLE_DIR.glob("*.h"), *MECHANICS_DIR.glob("*.h"), *SOLVERS_DIR.glob("*.h")])


def _default_experiment() -> dict[str, str]:
    """The Python slave's default experiment, in pythonfmu's text (``str`` of each number)."""
    from .gnt_vehicle_slave import GNTVehicleSlave

    de = GNTVehicleSlave.default_experiment
    return {"startTime": str(de.start_time), "stopTime": str(de.stop_time), "stepSize": str(de.step_size),
            "tolerance": str(de.tolerance)}


def _guid(*parts: bytes) -> str:
    """A GUID from the build's inputs: the same sources and vehicle give the same GUID (reproducible)."""
    digest = hashlib.sha256(b"\0".join(parts)).hexdigest()
    return "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, "gnt-fmu:native:" + digest)) + "}"


def documentation(title: str, variables: dict, tag_note: str) -> str:
    """documentation/index.html: what the FMU does, the minimum host, every variable."""
    from gnt_fmu import __version__

    from .recipe import variables_table_html

    return f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>{MODEL_IDENTIFIER}</title></head><body>
<h1>{html.escape(title)}</h1>
<p>gnt-fmu {__version__}, native build ({html.escape(tag_note)}).</p>
<p>Generalized N-trailer mechanics as an FMI 2.0 FMU with both interfaces, compiled from C: torques in, wheel
speeds, poses, powers and energies out. The number of trailers, the hitch geometry, a height map and the
terrain areas are fixed in this build; everything else is a parameter.</p>
<h2>Behaviour</h2>
<p>Co-Simulation: inputs are held constant over a communication step; an embedded solver integrates with error
control at the tighter of the master's tolerance and the parameter <code>integrator.rtol</code> (DOP853 for
the rolling model, handing a stiff step such as a brake holding the vehicle to Rodas5P; Rodas5P for the LuGre
model), continuing across communication points while the inputs do not change. Model Exchange: the continuous
states are the variables <code>state.*</code> with their derivatives <code>der(state.*)</code>; one event
indicator, the jackknife margin, at whose event <code>fmi2NewDiscreteStates</code> sets
<code>terminateSimulation</code>. Bad inputs (NaN, infinite, beyond their declared bounds) return fmi2Error
at <code>fmi2DoStep</code> (the step is not taken), impossible parameters fmi2Error at
<code>fmi2ExitInitializationMode</code>, a jackknife fmi2Discard with <code>fmi2Terminated</code>; each with
a log message naming the variable, the value and the rule, also with logging off. FMU states
(get/set/serialize) include the solver's internals.</p>
<h2>What the host machine needs</h2>
<ul>
<li>{html.escape(MINIMUM_HOST)}.</li>
<li>Nothing else: no Python, no shared library beyond the C runtime (the Linux binary needs only libc and
libm; the Windows DLL imports only KERNEL32 and the universal C runtime). Instances are independent and may
run in different threads.</li>
</ul>
{variables_table_html(variables)}
</body></html>
"""


def build_native_gnt_vehicle(vehicle_file: str | Path, out_dir: str | Path, zig=None, install: bool = False,
                             targets=("linux64", "win64")) -> Path:
    """Build ``out_dir/GNTVehicle.fmu`` (native) from a vehicle file or preset name; ConfigError when the file
    is invalid, :class:`~fmu_packaging.recipe.BuildError` when a build step fails."""
    from gnt_fmu import __version__
    from gnt_fmu.config import load_vehicle, vehicle_to_dict
    from gnt_fmu.integration import Tolerances

    from .recipes import prepare_vehicle

    vehicle = load_vehicle(vehicle_file)
    prepared = prepare_vehicle(vehicle_file)
    raw = vehicle_to_dict(vehicle)
    raw["integrator"] = {"rtol": Tolerances.rtol, "atol": Tolerances.atol}
    n_segments, slip = len(vehicle.segments), vehicle.options.friction_model == "lugre"
    scalars = native_data.gnt_scalars(raw, n_segments, slip)
    model_exchange, state_variables = native_data.model_exchange(len(scalars), n_segments, slip)
    variables = {**prepared.variables, **state_variables}
    n_states = len(model_exchange.states)
    data_source = native_data.vehicle_data_source(vehicle, raw, scalars, n_states, variables)
    zig = zig or native_toolchain.find_zig(install=install)
    sources = c_sources()
    guid = _guid(data_source.encode(), zig.version.encode(),
                 *(p.read_bytes() for p in [*sources, *c_headers(), *native_toolchain.wrapper_files()]))
    xml = describe(scalars, variables, model_identifier=MODEL_IDENTIFIER, guid=guid,
                   description=prepared.description, generation_tool=f"gnt-fmu {__version__} (native C, zig "
                   f"{zig.version})", generated=datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%S+00:00"),
                   default_experiment=_default_experiment(), needs_execution_tool=False,
                   model_exchange=model_exchange)
    out = Path(out_dir) / f"{MODEL_IDENTIFIER}.fmu"
    with tempfile.TemporaryDirectory(prefix="gnt-native-vehicle-") as tmp:
        tmp = Path(tmp)
        (tmp / "modelDescription.xml").write_bytes(xml)
        (tmp / "gnt_vehicle_data.c").write_text(data_source)
        (tmp / "index.html").write_text(documentation(f"{MODEL_IDENTIFIER} ({vehicle.n_trailers} trailer(s), "
                                                      f"{vehicle.options.friction_model})", variables,
                                                      f"GUID {guid}"))
        defines = {"GNT_VEHICLE_N_STATES": str(n_states),
                   "GNT_VEHICLE_N_EVENT_INDICATORS": str(model_exchange.event_indicators)}
        native_toolchain.build_native_fmu(
            tmp / "modelDescription.xml", [*sources, tmp / "gnt_vehicle_data.c"], out,
            include_dirs=[VEHICLE_DIR, MECHANICS_DIR, SOLVERS_DIR], defines=defines, targets=targets,
            files={"documentation/index.html": tmp / "index.html"}, zig=zig)
    return out
