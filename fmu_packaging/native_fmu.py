"""What every native FMU build shares (:mod:`fmu_packaging.native_build`, :mod:`~fmu_packaging.native_powertrain`,
:mod:`~fmu_packaging.native_driver`), between a model's own data and the toolchain:

* the generated C data: :func:`c_double`, :func:`c_string`, :func:`rows`, and :data:`RULES`, the key-rule codes
  of ``build/native/fmi2/fmw_text.h`` (``FMW_RULE_*``) that each FMU's parameter table carries;
* Model Exchange's continuous states and their derivatives (:class:`StateName`, :func:`model_exchange`);
* the model description: :func:`guid` (a digest of the build's inputs), :func:`default_experiment` (the
  Python slave's, in pythonfmu's text), :func:`describe_native` (the one writer, ``needsExecutionTool="false"``);
* ``documentation/index.html`` (:func:`documentation`: the page, the minimum host, every variable) and
  :func:`package`, which stages those files with the generated data and hands them to
  :func:`fmu_packaging.native_toolchain.build_native_fmu`.

Each build module keeps what is its own: its sources, its generated data, its states and its page's text.
"""
from __future__ import annotations

import hashlib
import html
import math
import tempfile
import uuid
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

from . import native_toolchain
from .model_description import ModelExchange, Scalar

MINIMUM_HOST = ("Linux x86_64 with glibc 2.17 or later (RHEL/CentOS 7, Ubuntu 14.04, Debian 8 and newer); "
                "Windows 10 or later, x64, with the universal C runtime (part of Windows 10)")
RULES = {"finite": 1, "> 0": 2, ">= 0": 3}          # FMW_RULE_* of build/native/fmi2/fmw_text.h


# ------------------------------------------------------------------------------ the generated C source
def c_double(value: float) -> str:
    """A C double literal: repr reads back to the same double in C; infinities as HUGE_VAL (math.h)."""
    if math.isinf(value):
        return "HUGE_VAL" if value > 0 else "-HUGE_VAL"
    return repr(float(value))


def c_string(text: str) -> str:
    """A C string literal."""
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def rows(items: Iterable[str], per_line: int = 4, indent: str = "    ") -> str:
    """The items of a C initializer, ``per_line`` to a line, each followed by a comma."""
    items = list(items)
    return "\n".join(indent + ", ".join(items[k:k + per_line]) + "," for k in range(0, len(items), per_line))


# ------------------------------------------------------------------------------ Model Exchange
@dataclass(frozen=True)
class StateName:
    name: str          # the state's variable name, e.g. "state.psi[1]"
    unit: str
    der_unit: str
    description: str


def model_exchange(names: Sequence[StateName], first_vr: int, event_indicators: int = 0
                   ) -> tuple[ModelExchange, dict]:
    """The ``<ModelExchange>`` declaration of the states ``names`` (value references from ``first_vr`` on, then
    their derivatives) and the :class:`gnt_kit.variables.Variable` of each for the model-description writer."""
    from gnt_kit.variables import Variable

    n_states = len(names)
    states, derivatives, variables = [], [], {}
    for k, s in enumerate(names):
        states.append(Scalar(s.name, first_vr + k, "Real", "local", "continuous", "calculated",
                             description=f"continuous state: {s.description}"))
        variables[s.name] = Variable(s.name, s.unit, f"continuous state: {s.description}")
    for k, s in enumerate(names):
        der = f"der({s.name})"
        # the 1-based index of its state: states follow the scalars of the Python backend
        derivatives.append(Scalar(der, first_vr + n_states + k, "Real", "local", "continuous", "calculated",
                                  description=f"time derivative of {s.name}", derivative=first_vr + k + 1))
        variables[der] = Variable(der, s.der_unit, f"time derivative of {s.name}")
    return ModelExchange(tuple(states), tuple(derivatives), event_indicators=event_indicators), variables


# ------------------------------------------------------------------------------ model description
def guid(kind: str, *parts: bytes) -> str:
    """A GUID from the build's inputs: the same sources and file give the same GUID (reproducible). ``kind``
    keeps the FMUs' name spaces apart ("native" for GNTVehicle, "native-powertrain", "native-driver")."""
    digest = hashlib.sha256(b"\0".join(parts)).hexdigest()
    return "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, f"gnt-fmu:{kind}:" + digest)) + "}"


def source_guid(kind: str, data_source: str, zig, sources: Sequence[Path], headers: Sequence[Path],
                *extra: bytes) -> str:
    """:func:`guid` of a native build: its generated data, the compiler's version, ``extra`` (build options),
    then the model's sources and headers and the shared wrapper's files."""
    return guid(kind, data_source.encode(), zig.version.encode(), *extra,
                *(p.read_bytes() for p in [*sources, *headers, *native_toolchain.wrapper_files()]))


def default_experiment(slave) -> dict[str, str]:
    """A Python slave class's default experiment in pythonfmu's text (``str`` of each number; what it leaves
    unset, such as the driver's tolerance, is left out)."""
    de = slave.default_experiment
    values = {"startTime": de.start_time, "stopTime": de.stop_time, "stepSize": de.step_size,
              "tolerance": de.tolerance}
    return {k: str(v) for k, v in values.items() if v is not None}


def describe_native(scalars, variables: dict, *, model_identifier: str, guid: str, description: str,
                    zig_version: str, default_experiment: dict, model_exchange: ModelExchange | None = None) -> bytes:
    """modelDescription.xml of a native FMU: the one writer (the Python backend's variables, plus Model Exchange
    where given), generated now, ``needsExecutionTool="false"``."""
    from gnt_fmu import __version__

    from .model_description import describe

    return describe(scalars, variables, model_identifier=model_identifier, guid=guid, description=description,
                    generation_tool=f"gnt-fmu {__version__} (native C, zig {zig_version})",
                    generated=datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%S+00:00"),
                    default_experiment=default_experiment, needs_execution_tool=False, model_exchange=model_exchange)


# ------------------------------------------------------------------------------ documentation, the build
def documentation(model_identifier: str, title: str, note: str, about: str, variables: dict) -> str:
    """documentation/index.html: the title, the build (``note``, e.g. the GUID), what the FMU does (``about``:
    the model's own HTML paragraphs, its behaviour), the minimum host, every variable."""
    from gnt_fmu import __version__

    from .recipe import variables_table_html

    return f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>{model_identifier}</title></head><body>
<h1>{html.escape(title)}</h1>
<p>gnt-fmu {__version__}, native build ({html.escape(note)}).</p>
{about}<h2>What the host machine needs</h2>
<ul>
<li>{html.escape(MINIMUM_HOST)}.</li>
<li>Nothing else: no Python, no shared library beyond the C runtime (the Linux binary needs only libc and
libm; the Windows DLL imports only KERNEL32 and the universal C runtime). Instances are independent and may
run in different threads.</li>
</ul>
{variables_table_html(variables)}
</body></html>
"""


def package(out: Path, xml: bytes, data_name: str, data_source: str, index_html: str, sources: Sequence[Path],
            include_dirs: Sequence[Path], zig, targets: Sequence[str], defines: Mapping[str, str] | None = None,
            prefix: str = "gnt-native-") -> Path:
    """The FMU at ``out``: modelDescription.xml, the generated ``data_name`` compiled with ``sources`` and
    documentation/index.html, staged in a temporary folder (:func:`native_toolchain.build_native_fmu`)."""
    with tempfile.TemporaryDirectory(prefix=prefix) as tmp:
        tmp = Path(tmp)
        (tmp / "modelDescription.xml").write_bytes(xml)
        (tmp / data_name).write_text(data_source)
        (tmp / "index.html").write_text(index_html)
        native_toolchain.build_native_fmu(
            tmp / "modelDescription.xml", [*sources, tmp / data_name], out, include_dirs=include_dirs,
            defines=defines, targets=targets, files={"documentation/index.html": tmp / "index.html"}, zig=zig)
    return out
