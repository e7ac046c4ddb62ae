"""The native Driver.fmu: C binaries for Linux and Windows, Co-Simulation only, no Python at run time
(``build_driver``'s default backend).

Steps of :func:`build_native_driver`:

1. validate the driver file (:func:`gnt_driver.config.load_driver`) and take the FMU's variables from the same
   table as the pythonfmu backend (the ``Driver`` row of :data:`fmu_packaging.recipes.RECIPES`;
   :func:`driver_scalars` gives the value references, causality, variability and start texts the Python slave
   registers, :func:`fmu_packaging.model_description.slave_scalars`);
2. generate ``driver_fmu_data.c``, the file's structural data and the parameters' defaults, rules and bounds
   (:func:`driver_data_source`, the record of ``build/native/driver_fmu/driver_fmu_data.h``);
3. write ``modelDescription.xml`` with the one writer (:func:`fmu_packaging.native_fmu.describe_native`,
   ``needsExecutionTool="false"``, no ``<ModelExchange>``: the driver is sampled, one command per communication
   step) and ``documentation/index.html``;
4. compile the FMI wrapper, the FMU glue (``build/native/driver_fmu/``), the driver
   (``build/native/gnt_driver/``) and the generated data with zig for ``linux64`` (glibc 2.17) and ``win64``
   (:func:`fmu_packaging.native_toolchain.build_native_fmu`), and zip.

Why the cycle, route, yaw and torque tables are generated C data rather than parameters or a ``resources/``
file: they are structural in both backends (the Python FMU embeds the file and exposes only the controller
gains), the binary then needs no file access and no parser at run time (nothing to fail at
``fmi2Instantiate``), the tables are covered by the build tag that versions serialized states, and they sit in
read-only memory shared by every instance. The route's arc-length table is the one the Python ``Driver``
computes (``np.hypot`` is the C library's, whose last bit differs between glibc and the UCRT), so both
binaries start from the Python's bits.

A missing compiler is a :class:`fmu_packaging.native_toolchain.ToolchainError` (a
:class:`~fmu_packaging.recipe.BuildError`) that says how to install it.
"""
from __future__ import annotations

from pathlib import Path

from . import native_fmu, native_toolchain
from .model_description import Scalar, slave_scalars
from .native_fmu import c_double, c_string
from .recipe import BuildError

ROOT = Path(__file__).resolve().parents[1]
NATIVE = ROOT / "build" / "native"
FMU_DIR = NATIVE / "driver_fmu"
DRIVER_DIR = NATIVE / "gnt_driver"
FMU_SOURCES = ("driver_fmu.c", "checks.c")
DRIVER_SOURCES = ("model.c",)
MODEL_IDENTIFIER = "Driver"

# DriverSpec's controller fields in the order of model.h's gain enum (GNT_WHEEL_RADIUS ...): the C indexes the
# parameters by it, so the build checks it against gnt_driver.config.CONTROLLER (the parameters' order)
GAIN_FIELDS = ("wheel_radius", "mass", "resistance", "kp_speed", "ki_speed", "kp_yaw", "tau_max", "lookahead_min",
               "lookahead_gain")
# what driver_fmu.c assumes of gnt_driver.variables (its enums IN_* and OUT_*)
INPUT_NAMES = ("v0", "w0", "x0", "y0", "psi0")
OUTPUT_NAMES = ("tau_cmd_r", "tau_cmd_l", "v_ref", "distance")
BOOLEAN_NAMES = ("cycle_done",)
RULES = native_fmu.RULES                            # FMW_RULE_* of build/native/fmi2/fmw_text.h
BASES = {"time": 0, "distance": 1}                  # GNT_BASIS_* of model.h


def c_sources() -> list[Path]:
    """The tracked C sources of the native Driver (the generated data file comes on top)."""
    return [FMU_DIR / s for s in FMU_SOURCES] + [DRIVER_DIR / s for s in DRIVER_SOURCES]


def c_headers() -> list[Path]:
    return sorted([*FMU_DIR.glob("*.h"), *DRIVER_DIR.glob("*.h")])


# ------------------------------------------------------------------------------ the FMU's variables
def check_declarations() -> None:
    """The Python declarations the C relies on (orders and names); a BuildError says which one moved."""
    from gnt_driver.config import CONTROLLER
    from gnt_driver.variables import BOOLEANS, INPUTS, OUTPUTS

    found = {"CONTROLLER fields": (tuple(k.field for k in CONTROLLER.values()), GAIN_FIELDS),
             "INPUTS": (tuple(v.name for v in INPUTS), INPUT_NAMES),
             "OUTPUTS": (tuple(v.name for v in OUTPUTS), OUTPUT_NAMES),
             "BOOLEANS": (tuple(name for name, _ in BOOLEANS), BOOLEAN_NAMES)}
    for what, (python, c) in found.items():
        if python != c:
            raise BuildError(f"gnt_driver {what} are {python}, the native driver's C expects {c} "
                             "(build/native/gnt_driver/model.h, build/native/driver_fmu/driver_fmu.c)")
    for key, declared in CONTROLLER.items():
        if declared.rule not in RULES or declared.min is None:
            raise BuildError(f"controller.{key}: rule {declared.rule!r} and min {declared.min!r}: the native "
                             f"driver's checks know the rules {', '.join(RULES)} with a min")


def gains(spec) -> list[float]:
    """The controller gains of a DriverSpec, in CONTROLLER (= value-reference) order."""
    return [float(getattr(spec, field)) for field in GAIN_FIELDS]


def driver_scalars(spec) -> list[Scalar]:
    """The FMU's variables in value-reference order, as DriverSlave registers them (a parameter's start: the
    file's value, DriverSpec's default where the file has none)."""
    from gnt_driver.config import CONTROLLER
    from gnt_driver.variables import BOOLEANS, INPUTS, OUTPUTS, parameter_variables

    def start(name: str) -> float:
        return float(getattr(spec, CONTROLLER[name.split(".", 1)[1]].field))

    return slave_scalars(INPUTS, OUTPUTS, BOOLEANS, (), parameter_variables(), start)


# ------------------------------------------------------------------------------ the generated C source
def _array(name: str, values) -> tuple[str, str]:
    """(definition, reference) of a static const double array; NULL for an empty one (C99 has none)."""
    values = [float(v) for v in values]
    if not values:
        return "", "NULL"
    rows = native_fmu.rows(map(c_double, values))[:-1]          # the last row without its comma
    return f"static const double {name}[{len(values)}] = {{\n{rows}\n}};\n", name


def driver_data_source(spec, scalars: list[Scalar], source_name: str = "") -> str:
    """``driver_fmu_data.c`` of one driver file: the ``driver_fmu_data`` record of driver_fmu_data.h."""
    import numpy as np

    from gnt_driver.config import CONTROLLER
    from gnt_driver.model import Driver
    from gnt_driver.variables import INPUTS, parameter_variables

    route = np.asarray(spec.route, float).reshape(-1, 2)
    route_s = Driver(spec)._route_s if spec.route else ()        # the Python's own arc-length table
    tables = {"CYCLE_X": spec.cycle_x, "CYCLE_SPEED": spec.cycle_speed, "ROUTE_X": route[:, 0],
              "ROUTE_Y": route[:, 1], "ROUTE_S": route_s, "YAW_TIME": spec.yaw_time, "YAW_RATE": spec.yaw_rate,
              "TORQUE_TIME": spec.torque_time, "TORQUE_RIGHT": spec.torque_right, "TORQUE_LEFT": spec.torque_left,
              "DEFAULTS": gains(spec)}
    definitions, ref = [], {}
    for name, values in tables.items():
        definition, ref[name] = _array(name, values)
        definitions.append(definition)
    parameters = []
    for var, declared in zip(parameter_variables(), CONTROLLER.values()):
        assert (var.min, var.max) == (declared.min, declared.max), var.name     # one range: checks.c relies on it
        parameters.append(f"    {{{c_string(var.name)}, {c_string(var.unit)}, {RULES[declared.rule]}, "
                          f"{c_double(var.min)}, {c_double(var.max)}}},")
    inputs = [f"    {{{c_string(v.name)}, {c_string(v.unit)}, {c_double(v.min)}, {c_double(v.max)}}},"
              for v in INPUTS]
    first = {causality: next(sc.vr for sc in scalars if sc.causality == causality and sc.type == kind)
             for causality, kind in (("output", "Real"), ("parameter", "Real"))}
    boolean = next(sc.vr for sc in scalars if sc.type == "Boolean")
    names = ", ".join(c_string(n) for n in (*OUTPUT_NAMES, *BOOLEAN_NAMES))
    return f"""/* Generated by fmu_packaging/native_driver.py for {source_name or 'a driver file'}: do not edit. */
#include <stddef.h>

#include "driver_fmu_data.h"

{"".join(definitions)}
static const driver_parameter_info PARAMETERS[{len(parameters)}] = {{
{chr(10).join(parameters)}
}};

static const driver_input_info INPUTS[{len(inputs)}] = {{
{chr(10).join(inputs)}
}};

static const char *const OUTPUT_NAMES[{len(OUTPUT_NAMES) + len(BOOLEAN_NAMES)}] = {{{names}}};

const driver_fmu_data_t driver_fmu_data = {{
    {{{BASES[spec.cycle_basis]}, {{{len(spec.cycle_x)}, {ref["CYCLE_X"]}, {ref["CYCLE_SPEED"]}}},
     {len(route_s)}, {ref["ROUTE_X"]}, {ref["ROUTE_Y"]}, {ref["ROUTE_S"]},
     {{{len(spec.yaw_time)}, {ref["YAW_TIME"]}, {ref["YAW_RATE"]}}},
     {len(spec.torque_time)}, {ref["TORQUE_TIME"]}, {ref["TORQUE_RIGHT"]}, {ref["TORQUE_LEFT"]}}},
    DEFAULTS, PARAMETERS, INPUTS, OUTPUT_NAMES,
    {first["output"]}u, {boolean}u, {first["parameter"]}u
}};
"""


# ------------------------------------------------------------------------------ model description, documentation
def documentation(spec, variables: dict, guid: str) -> str:
    """documentation/index.html: what the FMU does, the minimum host, every variable."""
    mode = ("open loop (torque profile)" if spec.torque_time else
            f"speed cycle against {spec.cycle_basis}, " + ("route by pure pursuit" if spec.route
                                                            else "yaw-rate profile"))
    return native_fmu.documentation(MODEL_IDENTIFIER, f"Driver ({mode})", f"GUID {guid}", ABOUT, variables)


# what documentation/index.html says of the FMU (native_fmu.documentation adds the host and the variables)
ABOUT = """<p>The driver of the GNT co-simulation as an FMI 2.0 Co-Simulation FMU compiled from C: the tractor's speed,
yaw rate and pose in, the two wheel torque requests out. Speed: feed-forward plus PI with conditional-integration
anti-windup on a piecewise-linear cycle; steering: pure pursuit on the route, or a yaw-rate profile; or an
open-loop torque profile. Cycle, route and profiles are fixed in this build; the controller gains are
parameters.</p>
<h2>Behaviour</h2>
<p>A sampled controller: <code>fmi2DoStep(t, h)</code> reads the measurements at <code>t</code>, computes the
torques the master holds over <code>[t, t + h]</code> and advances the driver's time, travelled distance and
speed-error integral by <code>h</code>. Before the first step the outputs are the command for the inputs as
set. Bad inputs (NaN, infinite, beyond their declared bounds) return fmi2Error at <code>fmi2DoStep</code> (the
step is not taken, the instance stays usable), impossible parameters fmi2Error at
<code>fmi2ExitInitializationMode</code>, each with a log message naming the variable, the value and the rule,
also with logging off. FMU states (get/set/serialize) are bit-exact.</p>
"""


# ------------------------------------------------------------------------------ the build
def build_native_driver(driver_file: str | Path, out_dir: str | Path, zig=None, install: bool = False,
                        targets=("linux64", "win64")) -> Path:
    """Build ``out_dir/Driver.fmu`` (native) from a driver file; ConfigError when the file is invalid,
    :class:`~fmu_packaging.recipe.BuildError` when a build step fails."""
    from gnt_driver.config import load_driver

    from .driver_slave import DriverSlave
    from .recipes import DRIVER

    check_declarations()
    spec = load_driver(driver_file)
    prepared = DRIVER.prepare(driver_file)          # the pythonfmu backend's variables and description
    scalars = driver_scalars(spec)
    data_source = driver_data_source(spec, scalars, Path(driver_file).name)
    zig = zig or native_toolchain.find_zig(install=install)
    sources = c_sources()
    guid = native_fmu.source_guid("native-driver", data_source, zig, sources, c_headers())
    xml = native_fmu.describe_native(scalars, prepared.variables, model_identifier=MODEL_IDENTIFIER, guid=guid,
                                     description=prepared.description, zig_version=zig.version,
                                     default_experiment=native_fmu.default_experiment(DriverSlave))
    return native_fmu.package(Path(out_dir) / f"{MODEL_IDENTIFIER}.fmu", xml, "driver_fmu_data.c", data_source,
                              documentation(spec, prepared.variables, guid), sources, [FMU_DIR, DRIVER_DIR], zig,
                              targets, prefix="gnt-native-driver-")
