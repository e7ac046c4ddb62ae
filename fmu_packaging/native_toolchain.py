"""The C toolchain of the native FMUs: zig's clang (PyPI ``ziglang``) for Linux and Windows.

One compiler for both platforms of an FMU, from any Linux machine:

* ``binaries/linux64/<id>.so`` for ``x86_64-linux-gnu.2.17``: glibc's symbol versions of a 2.17 system
  (Debian's gcc would link ``exp@GLIBC_2.29``), needing only libc.so.6 and libm.so.6;
* ``binaries/win64/<id>.dll`` for ``x86_64-windows-gnu``: mingw-w64's C runtime start-up code linked in,
  importing only KERNEL32 and the universal C runtime (``api-ms-win-crt-*``, Windows 10 and later).

Only the FMI 2 functions are exported (a version script, a ``.def`` file). zig keeps its cache of the
C libraries it builds for each target in :func:`cache_dir` (about a minute for the first Windows build
of a machine, well under a second afterwards).

The compiler is found (:func:`find_zig`) as ``GNT_FMU_ZIG``, the ``ziglang`` package of this Python or of
the project's ``.venv``, or ``zig`` on PATH; :func:`install_zig` (and ``scripts/setup-native.sh``) installs
``ziglang`` into the project's ``.venv``. Every failure is a :class:`ToolchainError` (a
:class:`~fmu_packaging.recipe.BuildError`) whose message has the command and the compiler's output.

:func:`build_native_fmu` compiles the shared FMI 2 wrapper (``build/native/fmi2/``: :func:`wrapper_sources`,
the FMI functions and the Python-worded message text) with a model's sources for both platforms and zips the FMU.
"""
from __future__ import annotations

import hashlib
import importlib.util
import os
import shutil
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from .recipe import BuildError

ROOT = Path(__file__).resolve().parents[1]
FMI2_DIR = ROOT / "build" / "native" / "fmi2"        # the wrapper shared by the native FMUs
FMI2_INCLUDE = FMI2_DIR / "include"                 # the FMI 2.0 headers (2-clause BSD, as shipped by FMPy)
FMI2_WRAPPER = FMI2_DIR / "fmw_fmi2.c"
FMI2_TEXT = FMI2_DIR / "fmw_text.c"                 # the Python-worded numbers and messages every model's checks use
ZIG_VERSION = "0.17.0"                              # the PyPI ziglang that install_zig installs

# FMI platform folder -> (zig target triple, file suffix)
TARGETS = {"linux64": ("x86_64-linux-gnu.2.17", ".so"), "win64": ("x86_64-windows-gnu", ".dll")}


def host_target() -> str:
    """The target of this machine's own binaries: a study's FMUs run only here, so they are built for it alone."""
    return "win64" if sys.platform == "win32" else "linux64"

FMI2_FUNCTIONS = (
    # common
    "fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2SetDebugLogging", "fmi2Instantiate", "fmi2FreeInstance",
    "fmi2SetupExperiment", "fmi2EnterInitializationMode", "fmi2ExitInitializationMode", "fmi2Terminate",
    "fmi2Reset", "fmi2GetReal", "fmi2GetInteger", "fmi2GetBoolean", "fmi2GetString", "fmi2SetReal",
    "fmi2SetInteger", "fmi2SetBoolean", "fmi2SetString", "fmi2GetFMUstate", "fmi2SetFMUstate",
    "fmi2FreeFMUstate", "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    # Model Exchange
    "fmi2EnterEventMode", "fmi2NewDiscreteStates", "fmi2EnterContinuousTimeMode", "fmi2CompletedIntegratorStep",
    "fmi2SetTime", "fmi2SetContinuousStates", "fmi2GetDerivatives", "fmi2GetEventIndicators",
    "fmi2GetContinuousStates", "fmi2GetNominalsOfContinuousStates",
    # Co-Simulation
    "fmi2SetRealInputDerivatives", "fmi2GetRealOutputDerivatives", "fmi2DoStep", "fmi2CancelStep",
    "fmi2GetStatus", "fmi2GetRealStatus", "fmi2GetIntegerStatus", "fmi2GetBooleanStatus", "fmi2GetStringStatus",
)


class ToolchainError(BuildError):
    """No C compiler for the native FMUs, or a compile failed; the message has the command and its output."""


@dataclass(frozen=True)
class Zig:
    """A zig compiler: the command that runs it and its version."""
    command: tuple[str, ...]
    version: str


def cache_dir() -> Path:
    """zig's global and local cache, kept between builds: ``GNT_FMU_ZIG_CACHE``, else
    ``$XDG_CACHE_HOME/gnt-fmu/zig`` (``~/.cache/gnt-fmu/zig``)."""
    if os.environ.get("GNT_FMU_ZIG_CACHE"):
        return Path(os.environ["GNT_FMU_ZIG_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "gnt-fmu" / "zig"


def project_python() -> Path:
    """The project's ``.venv`` interpreter (where ``ziglang`` is installed)."""
    return ROOT / ".venv" / ("Scripts/python.exe" if os.name == "nt" else "bin/python")


def _zig_in_package(package_dir: Path) -> Path | None:
    exe = package_dir / ("zig.exe" if os.name == "nt" else "zig")
    return exe if exe.is_file() and os.access(exe, os.X_OK) else None


def _candidates() -> Iterable[tuple[str, ...]]:
    if os.environ.get("GNT_FMU_ZIG"):
        yield (os.environ["GNT_FMU_ZIG"],)
    spec = importlib.util.find_spec("ziglang")
    if spec is not None and spec.origin:
        exe = _zig_in_package(Path(spec.origin).parent)
        yield (str(exe),) if exe else (sys.executable, "-m", "ziglang")
    venv = project_python()
    if venv.is_file() and Path(sys.executable).resolve() != venv.resolve():
        proc = subprocess.run([str(venv), "-c", "import os, ziglang; print(os.path.dirname(ziglang.__file__))"],
                              capture_output=True, text=True, timeout=60)
        if proc.returncode == 0:
            exe = _zig_in_package(Path(proc.stdout.strip()))
            yield (str(exe),) if exe else (str(venv), "-m", "ziglang")
    on_path = shutil.which("zig")
    if on_path:
        yield (on_path,)


def find_zig(install: bool = False) -> Zig:
    """The first zig that answers ``zig version``; with ``install``, installs ``ziglang`` when none does.

    Raises :class:`ToolchainError` naming what was tried."""
    tried = []
    for command in _candidates():
        try:
            proc = subprocess.run([*command, "version"], capture_output=True, text=True, timeout=120)
        except OSError as exc:
            tried.append(f"{' '.join(command)}: {exc}")
            continue
        if proc.returncode == 0 and proc.stdout.strip():
            return Zig(command, proc.stdout.strip())
        tried.append(f"{' '.join(command)}: exit {proc.returncode} {proc.stderr.strip()[:200]}")
    if install:
        install_zig()
        return find_zig(install=False)
    raise ToolchainError("no zig C compiler found for the native FMUs (GNT_FMU_ZIG, the ziglang package of "
                         f"{sys.executable} or of {project_python()}, zig on PATH); run scripts/setup-native.sh "
                         f"or pip install ziglang=={ZIG_VERSION}" + "".join(f"\n  tried {t}" for t in tried))


def install_zig(python: Path | str | None = None) -> None:
    """pip-install ``ziglang`` (PyPI) into the project's ``.venv`` (or the given interpreter)."""
    python = str(python or (project_python() if project_python().is_file() else sys.executable))
    command = [python, "-m", "pip", "install", "--quiet", f"ziglang=={ZIG_VERSION}"]
    try:
        proc = subprocess.run(command, capture_output=True, text=True, timeout=900)
    except (OSError, subprocess.TimeoutExpired) as exc:
        raise ToolchainError(f"installing zig failed ({' '.join(command)}): {exc}") from exc
    if proc.returncode != 0:
        raise ToolchainError(f"installing zig failed ({' '.join(command)}):\n{proc.stderr[-4000:]}")


def zig_environment() -> dict[str, str]:
    """The environment zig runs in: its caches in :func:`cache_dir`."""
    cache = cache_dir()
    cache.mkdir(parents=True, exist_ok=True)
    return {**os.environ, "ZIG_GLOBAL_CACHE_DIR": str(cache), "ZIG_LOCAL_CACHE_DIR": str(cache)}


def target_flags(target: str, shared: bool = True) -> list[str]:
    """zig cc's flags for an FMI platform folder ("linux64", "win64"), without the export list."""
    if target not in TARGETS:
        raise ToolchainError(f"unknown native target {target!r}: one of {', '.join(TARGETS)}")
    flags = ["-target", TARGETS[target][0], "-mcpu=baseline", "-O2", "-std=c99", "-fvisibility=hidden",
             "-Wall", "-s"]
    if target == "linux64":
        flags += ["-fPIC", "-Wl,-z,defs"] if shared else []
    if shared:
        flags.append("-shared")
    return flags


def c_string(value: str) -> str:
    """A C string literal for ``-DNAME=...``."""
    return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'


def compile_native(sources: Sequence[Path | str], include_dirs: Sequence[Path | str], target: str, out: Path | str,
                   defines: Mapping[str, str | None] | None = None, *, shared: bool = True,
                   exports: Sequence[str] | None = FMI2_FUNCTIONS, libs: Sequence[str] = (),
                   zig: Zig | None = None, install: bool = False) -> Path:
    """Compile C sources for ``target`` ("linux64" or "win64") into ``out`` (a shared library, or with
    ``shared=False`` an executable) with zig cc: -O2, -std=c99, -fvisibility=hidden, the target triple;
    a shared library exports exactly ``exports`` (a version script on Linux, a .def file on Windows) and
    links libm on Linux. ``defines`` are ``-DNAME=VALUE`` (``None``: ``-DNAME``; strings need
    :func:`c_string`). Raises :class:`ToolchainError`."""
    flags = target_flags(target, shared)          # checks the target first
    sources = [Path(s) for s in sources]
    missing = [str(s) for s in sources if not s.is_file()]
    if missing:
        raise ToolchainError(f"C sources missing: {', '.join(missing)} (native FMUs are built from a checkout of the "
                             "repository: build/native/ holds the C sources)")
    zig = zig or find_zig(install=install)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="gnt-zig-") as tmp:
        artifact = Path(tmp) / out.name          # zig writes .lib/.pdb beside a DLL: only `out` is kept
        command = [*zig.command, "cc", *flags]
        command += [f"-I{d}" for d in include_dirs]
        command += [f"-D{k}" if v is None else f"-D{k}={v}" for k, v in (defines or {}).items()]
        extra_inputs = []
        if shared and exports is not None:
            if target == "linux64":
                script = Path(tmp) / "exports.map"
                script.write_text("{\n  global:\n" + "".join(f"    {name};\n" for name in exports) + "  local: *;\n};\n")
                command.append(f"-Wl,--version-script={script}")
            else:
                definition = Path(tmp) / "exports.def"
                definition.write_text(f"LIBRARY {out.name}\nEXPORTS\n" + "".join(f"    {n}\n" for n in exports))
                extra_inputs.append(str(definition))
        command += [str(s) for s in sources] + extra_inputs + ["-o", str(artifact)]
        if target == "linux64":
            command += ["-lm"] + [f"-l{lib}" for lib in libs]
        else:
            command += [f"-l{lib}" for lib in libs]
        try:
            proc = subprocess.run(command, capture_output=True, text=True, env=zig_environment(), timeout=1800)
        except (OSError, subprocess.TimeoutExpired) as exc:
            raise ToolchainError(f"zig cc could not run for {target} ({' '.join(command)}): {exc}") from exc
        if proc.returncode != 0 or not artifact.is_file():
            raise ToolchainError(f"compiling for {target} failed (exit {proc.returncode}):\n  {' '.join(command)}\n"
                                 f"{proc.stderr.strip()}")
        shutil.move(str(artifact), str(out))
    return out


# ------------------------------------------------------------------ native FMUs


def fmu_identity(model_description: Path | str) -> tuple[str, str]:
    """(modelIdentifier, guid) of a modelDescription.xml; both interfaces must share the identifier."""
    try:
        root = ET.parse(model_description).getroot()
    except (OSError, ET.ParseError) as exc:
        raise ToolchainError(f"cannot read {model_description}: {exc}") from exc
    identifiers = {e.get("modelIdentifier") for e in root if e.tag in ("ModelExchange", "CoSimulation")}
    guid = root.get("guid")
    if len(identifiers) != 1 or None in identifiers or not guid:
        raise ToolchainError(f"{model_description}: needs a guid and one modelIdentifier shared by "
                             f"<ModelExchange>/<CoSimulation> (found {sorted(map(str, identifiers))})")
    return identifiers.pop(), guid


def build_tag(files: Iterable[Path | str], extra: str = "") -> str:
    """16 hex digits of the files' contents (and ``extra``): versions the FMU's serialized states."""
    digest = hashlib.sha256(extra.encode())
    for path in sorted(Path(f) for f in files):
        digest.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()[:16]


def wrapper_sources() -> list[Path]:
    """The shared wrapper's C sources, compiled into every native FMU (and into the tests' gcc builds of one)."""
    return [FMI2_WRAPPER, FMI2_TEXT]


def wrapper_files() -> list[Path]:
    """The shared wrapper's sources and headers."""
    return [*wrapper_sources(), FMI2_DIR / "fmw_model.h", FMI2_DIR / "fmw_text.h", *sorted(FMI2_INCLUDE.glob("*.h"))]


def build_native_fmu(model_description: Path | str, sources: Sequence[Path | str], out: Path | str,
                     include_dirs: Sequence[Path | str] = (), defines: Mapping[str, str | None] | None = None,
                     targets: Sequence[str] = ("linux64", "win64"), files: Mapping[str, Path | str] | None = None,
                     zig: Zig | None = None, install: bool = False) -> Path:
    """An FMU at ``out``: modelDescription.xml and binaries/<target>/<id>.so|.dll compiled from the FMI 2
    wrapper and the model's ``sources``; ``files`` maps further archive names to files
    (``documentation/index.html``, ``resources/...``). With ``install``, a missing zig is installed
    (:func:`install_zig`)."""
    identifier, guid = fmu_identity(model_description)
    sources = [Path(s) for s in sources]
    tag = build_tag([*wrapper_files(), *sources, Path(model_description)],
                    extra=repr(sorted((defines or {}).items())))
    all_defines = {"FMW_MODEL_IDENTIFIER": c_string(identifier), "FMW_GUID": c_string(guid),
                   "FMW_BUILD_TAG": c_string(tag), **(defines or {})}
    includes = [FMI2_DIR, FMI2_INCLUDE, *include_dirs]
    zig = zig or find_zig(install=install)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="gnt-native-fmu-") as tmp:
        binaries = {}
        for target in targets:
            suffix = TARGETS.get(target, ("", ""))[1]
            binaries[f"binaries/{target}/{identifier}{suffix}"] = compile_native(
                [*wrapper_sources(), *sources], includes, target, Path(tmp) / target / f"{identifier}{suffix}",
                all_defines, zig=zig)
        partial = Path(tmp) / out.name
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as z:
            z.write(model_description, "modelDescription.xml")
            for name, path in {**binaries, **(files or {})}.items():
                z.write(path, name)
        shutil.move(partial, out)
    return out
