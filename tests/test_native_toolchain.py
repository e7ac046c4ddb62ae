"""The native (C) FMU toolchain and the shared FMI 2 wrapper, on the wrapper's example model.

build/native/fmi2/example/ (a damped oscillator with an event indicator) is compiled with zig
(fmu_packaging/native_toolchain.py; scripts/setup-native.sh installs it) for linux64 and win64 into
one FMU with both interfaces, then:

* FMPy simulates it (Co-Simulation, Model Exchange with CVode) as the closed form says, and finds
  nothing to report in validate_fmu;
* the .so exports only fmi2* functions, needs only libc and libm and no GLIBC_ symbol newer than 2.17;
  the .dll exports only fmi2* and imports only KERNEL32 and the universal C runtime;
* a C host compiled for both platforms prints the same numbers on Linux and under wine (Windows);
* bad instances, arguments and call sequences return fmi2Error with a message, never crash, and leave
  the instance usable; serialized states of another model, build or interface are refused; two
  instances run in two threads as they do alone.
"""
from __future__ import annotations

import ctypes
import math
import re
import shutil
import subprocess
import threading
import time
import zipfile
from ctypes import POINTER, byref, c_char_p, c_double, c_int, c_size_t, c_uint, c_void_p
from pathlib import Path

import numpy as np
import pytest

from fmu_packaging import native_toolchain as nt
from native_build_helpers import declare

pytestmark = pytest.mark.fmu          # builds FMUs (the mutation run deselects these)

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = nt.FMI2_DIR / "example"
MODEL_DESCRIPTION = EXAMPLE / "modelDescription.xml"
IDENTIFIER, GUID = nt.fmu_identity(MODEL_DESCRIPTION)
OMEGA, ZETA, F = 2.0, 0.1, 1.0            # the example's start values and the input the tests apply
VR = dict(time=0, x=1, der_x=2, v=3, der_v=4, omega=5, zeta=6, F=7, energy=8)
OK, WARNING, DISCARD, ERROR, FATAL = range(5)
TIMINGS = {}


def closed_form(t, omega=OMEGA, zeta=ZETA, force=F, x0=1.0, v0=0.0):
    """x, v of x'' + 2 zeta omega x' + omega^2 x = force (underdamped)."""
    xe = force / omega**2
    wd = omega * math.sqrt(1 - zeta**2)
    a = x0 - xe
    b = (v0 + zeta * omega * a) / wd
    decay = np.exp(-zeta * omega * t)
    x = xe + decay * (a * np.cos(wd * t) + b * np.sin(wd * t))
    v = decay * ((-zeta * omega * a + wd * b) * np.cos(wd * t) + (-zeta * omega * b - wd * a) * np.sin(wd * t))
    return x, v


def crossings_until(t_end, n=200001):
    x, _ = closed_form(np.linspace(0.0, t_end, n))
    return int(np.count_nonzero(np.diff(np.sign(x))))


# ------------------------------------------------------------------ fixtures


@pytest.fixture(scope="module")
def zig():
    try:
        return nt.find_zig()
    except nt.ToolchainError as exc:
        pytest.fail(f"{exc}\n(scripts/setup-native.sh installs it)")


@pytest.fixture(scope="module")
def fmu(zig, tmp_path_factory):
    out = tmp_path_factory.mktemp("native") / f"{IDENTIFIER}.fmu"
    start = time.perf_counter()
    nt.build_native_fmu(MODEL_DESCRIPTION, [EXAMPLE / "oscillator.c"], out, zig=zig)
    TIMINGS["first build (both targets)"] = time.perf_counter() - start
    return out


@pytest.fixture(scope="module")
def unzipped(fmu, tmp_path_factory):
    folder = tmp_path_factory.mktemp("unzipped")
    with zipfile.ZipFile(fmu) as z:
        z.extractall(folder)
    return folder


@pytest.fixture(scope="module")
def so(unzipped):
    return unzipped / "binaries" / "linux64" / f"{IDENTIFIER}.so"


@pytest.fixture(scope="module")
def dll(unzipped):
    return unzipped / "binaries" / "win64" / f"{IDENTIFIER}.dll"


# ------------------------------------------------------------------ FMPy


def constant_input(value=F, t_end=10.0):
    return np.array([(0.0, value), (t_end, value)], dtype=[("time", float), ("F", float)])


def test_fmu_layout_and_validation(fmu):
    from fmpy.model_description import read_model_description
    from fmpy.validation import validate_fmu

    with zipfile.ZipFile(fmu) as z:
        assert sorted(z.namelist()) == ["binaries/linux64/Oscillator.so", "binaries/win64/Oscillator.dll",
                                        "modelDescription.xml"]
    assert validate_fmu(str(fmu)) == []
    md = read_model_description(str(fmu))
    assert md.modelExchange and md.coSimulation
    assert md.modelExchange.needsExecutionTool is False and md.coSimulation.needsExecutionTool is False


def test_co_simulation_matches_the_closed_form(fmu):
    from fmpy import simulate_fmu

    result = simulate_fmu(str(fmu), fmi_type="CoSimulation", stop_time=10.0, output_interval=0.01,
                          input=constant_input(), output=["x", "v", "energy", "crossings", "positive"])
    t = result["time"]
    x, v = closed_form(t)
    assert len(t) == 1001
    assert np.max(np.abs(result["x"] - x)) < 1e-9 and np.max(np.abs(result["v"] - v)) < 1e-9
    assert np.max(np.abs(result["energy"] - (0.5 * v**2 + 0.5 * OMEGA**2 * x**2))) < 1e-8
    assert result["crossings"][-1] == crossings_until(10.0) == 4
    assert bool(result["positive"][-1]) == (x[-1] > 0)


def test_model_exchange_with_cvode_matches_the_closed_form(fmu):
    from fmpy import simulate_fmu

    result = simulate_fmu(str(fmu), fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-10,
                          stop_time=10.0, output_interval=0.01, input=constant_input(),
                          output=["x", "v", "crossings", "positive"])
    t = result["time"]
    x, v = closed_form(t)
    assert np.max(np.abs(result["x"] - x)) < 1e-6 and np.max(np.abs(result["v"] - v)) < 1e-6
    # one event per zero crossing of x: the count follows the closed form away from the crossings
    away = np.abs(x) > 1e-3
    counts = np.array([crossings_until(ti, 2001) if ti > 0 else 0 for ti in t[away][::25]])
    assert np.array_equal(result["crossings"][away][::25], counts)
    assert result["crossings"][-1] == 4
    assert np.array_equal(result["positive"][away].astype(bool), x[away] > 0)


# ------------------------------------------------------------------ what the binaries need


def check_shared_object(so):
    """A native FMU's .so: exports exactly the fmi2* functions, needs only libc and libm, no GLIBC_ symbol version
    newer than 2.17, and no writable global data (.data, .bss). Returns (needed, highest GLIBC version)."""
    readelf, objdump = shutil.which("readelf"), shutil.which("objdump")
    assert readelf and objdump, "binutils (readelf, objdump) are needed"
    symbols = subprocess.run([readelf, "--dyn-syms", "-W", str(so)], capture_output=True, text=True, check=True).stdout
    defined = {row.split()[7].split("@")[0] for row in symbols.splitlines()
               if re.match(r"\s*\d+:", row) and len(row.split()) >= 8 and row.split()[6] != "UND"
               and row.split()[4] != "LOCAL"}
    assert defined == set(nt.FMI2_FUNCTIONS)
    dynamic = subprocess.run([readelf, "-d", str(so)], capture_output=True, text=True, check=True).stdout
    needed = set(re.findall(r"\(NEEDED\)\s+Shared library: \[([^]]+)\]", dynamic))
    assert needed <= {"libc.so.6", "libm.so.6"}, needed
    table = subprocess.run([objdump, "-T", str(so)], capture_output=True, text=True, check=True).stdout
    versions = {tuple(int(p) for p in v.split(".")) for v in re.findall(r"GLIBC_([0-9.]+)", table)}
    assert versions and max(versions) <= (2, 17), sorted(versions)
    # no writable global data of the wrapper or the model: nothing in .data or .bss
    sections = subprocess.run([readelf, "-SW", str(so)], capture_output=True, text=True, check=True).stdout
    writable = {m.group(1): int(m.group(2), 16) for m in
                re.finditer(r"\]\s+(\.data|\.bss)\s+\S+\s+[0-9a-f]+\s+[0-9a-f]+\s+([0-9a-f]+)", sections)}
    assert not any(writable.values()), writable
    return needed, max(versions)


def test_shared_object_exports_fmi2_only_and_needs_glibc_2_17(so):
    check_shared_object(so)


def pe_dump(dll):
    """`objdump -p` of a PE file: mingw's objdump or LLVM's, whichever the machine has."""
    for tool in ("x86_64-w64-mingw32-objdump", "llvm-objdump", *sorted(
            p.name for d in ("/usr/bin",) for p in Path(d).glob("llvm-objdump-*"))):
        exe = shutil.which(tool)
        if exe:
            return subprocess.run([exe, "-p", str(dll)], capture_output=True, text=True, check=True).stdout
    pytest.fail("no PE objdump (llvm-objdump or x86_64-w64-mingw32-objdump): scripts/setup-native.sh installs one")


def check_dll(dll):
    """A native FMU's .dll: exports exactly the fmi2* functions, imports only KERNEL32 and the universal C
    runtime. Returns the imported DLLs."""
    dump = pe_dump(dll)
    imports = {name.lower() for name in re.findall(r"DLL Name:\s*(\S+)", dump)}
    assert imports and all(n == "kernel32.dll" or n == "ucrtbase.dll" or n.startswith("api-ms-win-crt-")
                           for n in imports), imports
    table = dump[dump.index("Export Table"):]
    exports = set(re.findall(r"^\s+\d+\s+0x[0-9a-f]+\s+(\w+)\s*$", table, re.M))
    assert exports == set(nt.FMI2_FUNCTIONS)
    return imports


def test_dll_exports_fmi2_only_and_imports_system_dlls_only(dll):
    check_dll(dll)


def test_a_cached_rebuild_is_quick(fmu, zig, tmp_path):
    start = time.perf_counter()
    nt.build_native_fmu(MODEL_DESCRIPTION, [EXAMPLE / "oscillator.c"], tmp_path / "again.fmu", zig=zig)
    TIMINGS["cached rebuild (both targets)"] = elapsed = time.perf_counter() - start
    print({k: round(v, 2) for k, v in TIMINGS.items()})
    assert elapsed < 30.0
    assert nt.cache_dir().is_dir() and any(nt.cache_dir().iterdir())


# ------------------------------------------------------------------ Windows, under wine


def find_wine():
    proc = subprocess.run(["bash", str(ROOT / "scripts" / "setup-native.sh"), "--find-wine"], capture_output=True,
                          text=True, timeout=60)
    return proc.stdout.strip() if proc.returncode == 0 else None


def numbers_agree(a: str, b: str, tol=1e-12):
    rows_a, rows_b = a.replace("\r", "").splitlines(), b.replace("\r", "").splitlines()
    assert len(rows_a) == len(rows_b), (rows_a, rows_b)
    for row_a, row_b in zip(rows_a, rows_b):
        words_a, words_b = row_a.split(), row_b.split()
        assert len(words_a) == len(words_b) and words_a[0] == words_b[0], (row_a, row_b)
        for u, w in zip(words_a[1:], words_b[1:]):
            try:
                fu, fw = float(u), float(w)
            except ValueError:
                assert u == w, (row_a, row_b)
                continue
            assert abs(fu - fw) <= tol * max(1.0, abs(fu)), (row_a, row_b)


def test_windows_host_under_wine_equals_linux_host(zig, so, dll, tmp_path):
    linux_host = nt.compile_native([EXAMPLE / "host.c"], [nt.FMI2_INCLUDE, nt.FMI2_DIR], "linux64", tmp_path / "host",
                                   shared=False, exports=None, libs=["dl"], zig=zig)
    linux = subprocess.run([str(linux_host), str(so), GUID], capture_output=True, text=True, timeout=120)
    assert linux.returncode == 0, linux.stderr
    assert "cs-replayed 1" in linux.stdout and "bad-calls 5 of 5 refused, 4 errors logged" in linux.stdout
    cs = [row.split() for row in linux.stdout.splitlines() if row.startswith("cs ")]
    x, v = closed_form(np.array([float(r[1]) for r in cs]))
    assert np.max(np.abs(np.array([float(r[2]) for r in cs]) - x)) < 1e-9

    wine = find_wine()
    if wine is None:
        pytest.skip("no 64-bit wine (its loader with x86_64-unix/ntdll.so and x86_64-windows/ucrtbase.dll): "
                    "scripts/setup-native.sh installs Debian's wine64")
    windows_host = nt.compile_native([EXAMPLE / "host.c"], [nt.FMI2_INCLUDE, nt.FMI2_DIR], "win64", tmp_path / "host.exe",
                                     shared=False, exports=None, zig=zig)
    imports = {n.lower() for n in re.findall(r"DLL Name:\s*(\S+)", pe_dump(windows_host))}
    assert all(n == "kernel32.dll" or n.startswith("api-ms-win-crt-") for n in imports), imports
    shutil.copy2(dll, tmp_path / dll.name)
    env = {"PATH": "/usr/bin:/bin", "HOME": str(tmp_path), "WINEPREFIX": str(tmp_path / "wineprefix"),
           "WINEDEBUG": "-all", "WINEDLLOVERRIDES": "mscoree=;mshtml=;winemenubuilder.exe="}
    try:
        windows = subprocess.run([wine, str(windows_host), dll.name, GUID], capture_output=True, text=True,
                                 timeout=300, cwd=tmp_path, env=env)
    finally:       # this prefix's wineserver ends with its last client; wait for it
        server = Path(wine).with_name("wineserver64") if Path(wine).with_name("wineserver64").exists() else None
        if server:
            subprocess.run([str(server), "-w"], env=env, timeout=60, capture_output=True)
    assert windows.returncode == 0, windows.stderr[-3000:]
    numbers_agree(linux.stdout, windows.stdout)
    assert linux.stdout.count("\n") == windows.stdout.replace("\r", "").count("\n") == 23


# ------------------------------------------------------------------ the FMI functions, called directly


LOGGER = ctypes.CFUNCTYPE(None, c_void_p, c_char_p, c_int, c_char_p, c_char_p)
ALLOCATE = ctypes.CFUNCTYPE(c_void_p, c_size_t, c_size_t)
FREE = ctypes.CFUNCTYPE(None, c_void_p)


class Callbacks(ctypes.Structure):
    _fields_ = [("logger", LOGGER), ("allocateMemory", ALLOCATE), ("freeMemory", FREE),
                ("stepFinished", c_void_p), ("componentEnvironment", c_void_p)]


class EventInfo(ctypes.Structure):
    _fields_ = [("newDiscreteStatesNeeded", c_int), ("terminateSimulation", c_int),
                ("nominalsOfContinuousStatesChanged", c_int), ("valuesOfContinuousStatesChanged", c_int),
                ("nextEventTimeDefined", c_int), ("nextEventTime", c_double)]


_libc = ctypes.CDLL(None)
_libc.calloc.restype, _libc.calloc.argtypes = c_void_p, [c_size_t, c_size_t]
_libc.free.restype, _libc.free.argtypes = None, [c_void_p]
CALLOC = ctypes.cast(_libc.calloc, c_void_p).value
FREE_FN = ctypes.cast(_libc.free, c_void_p).value


class Library:
    """An FMU's shared object through ctypes, with a logger that records (status, category, message)."""

    SIGNATURES = {
        "fmi2Instantiate": (c_void_p, [c_char_p, c_int, c_char_p, c_char_p, POINTER(Callbacks), c_int, c_int]),
        "fmi2FreeInstance": (None, [c_void_p]),
        "fmi2SetupExperiment": (c_int, [c_void_p, c_int, c_double, c_double, c_int, c_double]),
        "fmi2EnterInitializationMode": (c_int, [c_void_p]),
        "fmi2ExitInitializationMode": (c_int, [c_void_p]),
        "fmi2Terminate": (c_int, [c_void_p]),
        "fmi2Reset": (c_int, [c_void_p]),
        "fmi2SetDebugLogging": (c_int, [c_void_p, c_int, c_size_t, POINTER(c_char_p)]),
        "fmi2GetReal": (c_int, [c_void_p, POINTER(c_uint), c_size_t, POINTER(c_double)]),
        "fmi2SetReal": (c_int, [c_void_p, POINTER(c_uint), c_size_t, POINTER(c_double)]),
        "fmi2GetInteger": (c_int, [c_void_p, POINTER(c_uint), c_size_t, POINTER(c_int)]),
        "fmi2SetInteger": (c_int, [c_void_p, POINTER(c_uint), c_size_t, POINTER(c_int)]),
        "fmi2GetBoolean": (c_int, [c_void_p, POINTER(c_uint), c_size_t, POINTER(c_int)]),
        "fmi2SetBoolean": (c_int, [c_void_p, POINTER(c_uint), c_size_t, POINTER(c_int)]),
        "fmi2GetString": (c_int, [c_void_p, POINTER(c_uint), c_size_t, POINTER(c_char_p)]),
        "fmi2DoStep": (c_int, [c_void_p, c_double, c_double, c_int]),
        "fmi2CancelStep": (c_int, [c_void_p]),
        "fmi2GetRealStatus": (c_int, [c_void_p, c_int, POINTER(c_double)]),
        "fmi2GetBooleanStatus": (c_int, [c_void_p, c_int, POINTER(c_int)]),
        "fmi2GetStatus": (c_int, [c_void_p, c_int, POINTER(c_int)]),
        "fmi2GetFMUstate": (c_int, [c_void_p, POINTER(c_void_p)]),
        "fmi2SetFMUstate": (c_int, [c_void_p, c_void_p]),
        "fmi2FreeFMUstate": (c_int, [c_void_p, POINTER(c_void_p)]),
        "fmi2SerializedFMUstateSize": (c_int, [c_void_p, c_void_p, POINTER(c_size_t)]),
        "fmi2SerializeFMUstate": (c_int, [c_void_p, c_void_p, c_char_p, c_size_t]),
        "fmi2DeSerializeFMUstate": (c_int, [c_void_p, c_char_p, c_size_t, POINTER(c_void_p)]),
        "fmi2GetDirectionalDerivative": (c_int, [c_void_p, c_void_p, c_size_t, c_void_p, c_size_t, c_void_p,
                                                 c_void_p]),
        "fmi2EnterEventMode": (c_int, [c_void_p]),
        "fmi2NewDiscreteStates": (c_int, [c_void_p, POINTER(EventInfo)]),
        "fmi2EnterContinuousTimeMode": (c_int, [c_void_p]),
        "fmi2CompletedIntegratorStep": (c_int, [c_void_p, c_int, POINTER(c_int), POINTER(c_int)]),
        "fmi2SetTime": (c_int, [c_void_p, c_double]),
        "fmi2SetContinuousStates": (c_int, [c_void_p, POINTER(c_double), c_size_t]),
        "fmi2GetContinuousStates": (c_int, [c_void_p, POINTER(c_double), c_size_t]),
        "fmi2GetDerivatives": (c_int, [c_void_p, POINTER(c_double), c_size_t]),
        "fmi2GetEventIndicators": (c_int, [c_void_p, POINTER(c_double), c_size_t]),
        "fmi2GetNominalsOfContinuousStates": (c_int, [c_void_p, POINTER(c_double), c_size_t]),
    }

    def __init__(self, path: Path, guid: str = GUID):
        self.dll = declare(ctypes.CDLL(str(path)), self.SIGNATURES)
        self.guid = guid
        self.messages: list[tuple[int, str, str]] = []
        self._lock = threading.Lock()

        def log(env, name, status, category, message):
            with self._lock:
                self.messages.append((status, category.decode(), message.decode()))

        self.callbacks = Callbacks(LOGGER(log), ALLOCATE(CALLOC), FREE(FREE_FN), None, None)

    def __getattr__(self, name):
        return getattr(self.dll, name)

    def instantiate(self, kind=1, name=b"inst", guid=None, logging_on=0):
        return self.fmi2Instantiate(name, kind, (guid or self.guid).encode(), None, byref(self.callbacks), 0,
                                    logging_on)

    def ready(self, kind=1, stop=None, **start):
        """An instance out of initialization (CS: step complete; ME: event mode)."""
        c = self.instantiate(kind)
        assert c
        assert self.fmi2SetupExperiment(c, 0, 0.0, 0.0, stop is not None, stop or 0.0) == OK
        self.set(c, F=F, **start)
        assert self.fmi2EnterInitializationMode(c) == OK
        assert self.fmi2ExitInitializationMode(c) == OK
        return c

    def set(self, c, **values):
        for name, value in values.items():
            assert self.fmi2SetReal(c, byref(c_uint(VR[name])), 1, byref(c_double(value))) == OK, self.messages[-1:]

    def get(self, c, *names):
        vrs = (c_uint * len(names))(*(VR[n] for n in names))
        values = (c_double * len(names))()
        assert self.fmi2GetReal(c, vrs, len(names), values) == OK, self.messages[-1:]
        return list(values)

    def last(self):
        return self.messages[-1] if self.messages else None

    def serialize(self, c):
        state = c_void_p()
        assert self.fmi2GetFMUstate(c, byref(state)) == OK
        size = c_size_t()
        assert self.fmi2SerializedFMUstateSize(c, state, byref(size)) == OK
        buffer = ctypes.create_string_buffer(size.value)
        assert self.fmi2SerializeFMUstate(c, state, buffer, size.value) == OK
        assert self.fmi2FreeFMUstate(c, byref(state)) == OK and state.value is None
        return buffer.raw


@pytest.fixture
def lib(so):
    return Library(so)


def run_steps(lib, c, t0, n, h=0.01):
    for k in range(n):
        assert lib.fmi2DoStep(c, t0 + k * h, h, 1) == OK, lib.last()
    return t0 + n * h


def expect_error(lib, status, *words):
    assert status == ERROR, (status, lib.last())
    status_, category, message = lib.last()
    assert status_ == ERROR and category == "logStatusError"
    for word in words:
        assert word in message, message


def test_bad_instantiation_returns_null_with_a_message(lib):
    assert lib.fmi2Instantiate(b"a", 1, GUID.encode(), None, None, 0, 0) is None       # no callbacks: no logger
    assert lib.instantiate(guid="{00000000-0000-0000-0000-000000000000}") is None
    assert "GUID {00000000-0000-0000-0000-000000000000} is not this FMU's" in lib.last()[2]
    assert lib.instantiate(kind=7) is None and "fmuType 7" in lib.last()[2]
    assert lib.instantiate(guid="{%s#1}") is None           # the message is a format: '%' and '#' doubled
    assert "GUID {%%s##1} is not this FMU's" in lib.last()[2]
    assert lib.instantiate(name=b"") is None and "instanceName is NULL or empty" in lib.last()[2]
    assert lib.fmi2Instantiate(None, 1, GUID.encode(), None, byref(lib.callbacks), 0, 0) is None
    no_memory = Callbacks(lib.callbacks.logger, ALLOCATE(0), FREE(0), None, None)
    assert lib.fmi2Instantiate(b"a", 1, GUID.encode(), None, byref(no_memory), 0, 0) is None
    assert "allocateMemory and freeMemory are required" in lib.last()[2]


def test_bad_calls_return_error_with_a_message_and_leave_the_instance_usable(lib):
    one = byref(c_uint(VR["x"]))
    value = c_double()
    assert lib.fmi2GetReal(None, one, 1, byref(value)) == ERROR                      # no instance, no logger
    assert lib.fmi2DoStep(None, 0.0, 0.01, 1) == ERROR
    lib.fmi2FreeInstance(None)                                                       # a no-op
    c = lib.instantiate()
    expect_error(lib, lib.fmi2GetReal(c, one, 1, byref(value)), "fmi2GetReal", "not allowed in instantiated")
    expect_error(lib, lib.fmi2DoStep(c, 0.0, 0.01, 1), "fmi2DoStep", "not allowed in instantiated")
    expect_error(lib, lib.fmi2SetupExperiment(c, 1, -1.0, 0.0, 0, 0.0), "tolerance")
    expect_error(lib, lib.fmi2SetupExperiment(c, 0, 0.0, 1.0, 1, 0.5), "stopTime")
    expect_error(lib, lib.fmi2SetReal(c, byref(c_uint(VR["omega"])), 1, byref(c_double(-1.0))), "omega", "> 0")
    expect_error(lib, lib.fmi2SetReal(c, byref(c_uint(VR["F"])), 1, byref(c_double(math.nan))), "not finite")
    expect_error(lib, lib.fmi2SetReal(c, byref(c_uint(VR["energy"])), 1, byref(c_double(1.0))), "calculated")
    expect_error(lib, lib.fmi2SetReal(c, byref(c_uint(99)), 1, byref(c_double(1.0))), "value reference 99")
    expect_error(lib, lib.fmi2SetReal(c, None, 1, byref(value)), "vr is NULL")
    expect_error(lib, lib.fmi2SetReal(c, one, 1, None), "value is NULL")
    expect_error(lib, lib.fmi2SetInteger(c, byref(c_uint(0)), 1, byref(c_int(3))), "crossings", "calculated")
    expect_error(lib, lib.fmi2SetDebugLogging(c, 1, 1, (c_char_p * 1)(b"logNothing")), "logNothing")
    assert lib.fmi2SetDebugLogging(c, 1, 1, (c_char_p * 1)(b"logEvents")) == OK
    expect_error(lib, lib.fmi2GetDerivatives(c, (c_double * 2)(), 2), "Model Exchange function")
    lib.fmi2FreeInstance(c)

    c = lib.ready(stop=1.0)
    expect_error(lib, lib.fmi2SetReal(c, byref(c_uint(VR["omega"])), 1, byref(c_double(3.0))),
                 "'omega' cannot be set in step complete")
    lib.set(c, zeta=ZETA, F=F)                                                        # tunable, input: fine
    expect_error(lib, lib.fmi2DoStep(c, 0.5, 0.01, 1), "not the FMU's time")
    expect_error(lib, lib.fmi2DoStep(c, 0.0, -0.01, 1), "a step > 0")
    expect_error(lib, lib.fmi2DoStep(c, 0.0, math.inf, 1), "finite")
    expect_error(lib, lib.fmi2DoStep(c, 0.0, 2.0, 1), "past stopTime")
    expect_error(lib, lib.fmi2CancelStep(c), "no step is in progress")
    expect_error(lib, lib.fmi2GetDirectionalDerivative(c, None, 0, None, 0, None, None), "providesDirectional")
    expect_error(lib, lib.fmi2GetString(c, byref(c_uint(0)), 1, (c_char_p * 1)()), "no String variable")
    expect_error(lib, lib.fmi2GetRealStatus(c, 9, byref(value)), "unknown status kind 9")
    expect_error(lib, lib.fmi2GetRealStatus(c, 2, None), "value is NULL")
    assert lib.fmi2GetStatus(c, 0, byref(c_int())) == DISCARD
    expect_error(lib, lib.fmi2FreeFMUstate(c, None), "FMUstate is NULL")
    expect_error(lib, lib.fmi2SetFMUstate(c, None), "FMUstate is NULL")
    expect_error(lib, lib.fmi2EnterInitializationMode(c), "not allowed in step complete")
    # none of it changed the instance: it steps on as a fresh one does
    t = run_steps(lib, c, 0.0, 100)
    x, v = closed_form(np.array([t]))
    assert abs(lib.get(c, "x")[0] - x[0]) < 1e-9
    last = c_double()
    assert lib.fmi2GetRealStatus(c, 2, byref(last)) == OK and abs(last.value - 1.0) < 1e-12
    assert all(status != FATAL for status, _, _ in lib.messages)
    assert lib.fmi2Terminate(c) == OK
    expect_error(lib, lib.fmi2DoStep(c, 1.0, 0.01, 1), "not allowed in terminated")
    lib.fmi2FreeInstance(c)


def test_model_exchange_calls_are_checked(lib):
    c = lib.ready(kind=0)
    info = EventInfo()
    expect_error(lib, lib.fmi2NewDiscreteStates(c, None), "eventInfo is NULL")
    assert lib.fmi2NewDiscreteStates(c, byref(info)) == OK and not info.newDiscreteStatesNeeded
    expect_error(lib, lib.fmi2SetContinuousStates(c, (c_double * 2)(0.5, 0.0), 2), "not allowed in event mode")
    assert lib.fmi2EnterContinuousTimeMode(c) == OK
    expect_error(lib, lib.fmi2SetContinuousStates(c, (c_double * 3)(), 3), "3 given, the model has 2")
    expect_error(lib, lib.fmi2SetContinuousStates(c, (c_double * 2)(math.nan, 0.0), 2), "x[0] is not finite")
    expect_error(lib, lib.fmi2GetEventIndicators(c, None, 1), "the array is NULL")
    expect_error(lib, lib.fmi2SetTime(c, math.nan), "time is not finite")
    expect_error(lib, lib.fmi2CompletedIntegratorStep(c, 1, None, None), "NULL")
    expect_error(lib, lib.fmi2DoStep(c, 0.0, 0.01, 1), "Co-Simulation function")
    expect_error(lib, lib.fmi2SetReal(c, byref(c_uint(VR["zeta"])), 1, byref(c_double(0.2))),
                 "'zeta' cannot be set in continuous-time mode")
    assert lib.fmi2SetContinuousStates(c, (c_double * 2)(0.5, -1.0), 2) == OK
    assert lib.fmi2SetTime(c, 0.25) == OK
    dx, z, nominal = (c_double * 2)(), (c_double * 1)(), (c_double * 2)()
    assert lib.fmi2GetDerivatives(c, dx, 2) == OK
    assert list(dx) == [-1.0, F - 2 * ZETA * OMEGA * -1.0 - OMEGA**2 * 0.5]
    assert lib.fmi2GetEventIndicators(c, z, 1) == OK and list(z) == [0.5]
    assert lib.fmi2GetNominalsOfContinuousStates(c, nominal, 2) == OK and list(nominal) == [1.0, 1.0]
    assert lib.get(c, "time", "der_x") == [0.25, -1.0]
    enter, stop = c_int(7), c_int(7)
    assert lib.fmi2CompletedIntegratorStep(c, 1, byref(enter), byref(stop)) == OK and (enter.value, stop.value) == (0, 0)
    lib.fmi2FreeInstance(c)


def test_event_messages_only_when_debug_logging_is_on(lib):
    for logging_on in (0, 1):
        lib.messages.clear()
        c = lib.instantiate(logging_on=logging_on)
        assert lib.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) == OK
        lib.set(c, F=F)
        assert lib.fmi2EnterInitializationMode(c) == OK and lib.fmi2ExitInitializationMode(c) == OK
        run_steps(lib, c, 0.0, 10)
        lib.fmi2FreeInstance(c)
        events = [m for m in lib.messages if m[1] == "logEvents"]
        assert bool(events) == bool(logging_on)
        assert all(status == OK for status, _, _ in events)


def test_states_restore_exactly_and_reset_restarts(lib):
    c = lib.ready()
    run_steps(lib, c, 0.0, 50)
    blob = lib.serialize(c)
    assert blob.startswith(b"GNTFMU2S")
    state = c_void_p()
    assert lib.fmi2GetFMUstate(c, byref(state)) == OK
    again = state.value
    assert lib.fmi2GetFMUstate(c, byref(state)) == OK and state.value == again       # reused when passed back
    at_half = lib.get(c, "x", "v", "energy")
    run_steps(lib, c, 0.5, 50)
    at_one = lib.get(c, "x", "v", "energy")
    assert lib.fmi2SetFMUstate(c, state) == OK
    assert lib.get(c, "x", "v", "energy") == at_half
    run_steps(lib, c, 0.5, 50)                                 # the restored time is 0.5
    assert lib.get(c, "x", "v", "energy") == at_one
    restored = c_void_p()
    assert lib.fmi2DeSerializeFMUstate(c, blob, len(blob), byref(restored)) == OK
    assert lib.fmi2SetFMUstate(c, restored) == OK and lib.get(c, "x", "v", "energy") == at_half
    assert lib.fmi2FreeFMUstate(c, byref(restored)) == OK and lib.fmi2FreeFMUstate(c, byref(state)) == OK
    # reset: the start values, the instantiated state; a second run equals the first
    assert lib.fmi2Reset(c) == OK
    expect_error(lib, lib.fmi2DoStep(c, 0.0, 0.01, 1), "not allowed in instantiated")
    assert lib.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) == OK
    lib.set(c, F=F)
    assert lib.fmi2EnterInitializationMode(c) == OK and lib.fmi2ExitInitializationMode(c) == OK
    assert lib.get(c, "x", "v") == [1.0, 0.0]
    run_steps(lib, c, 0.0, 100)
    assert lib.get(c, "x", "v", "energy") == at_one
    lib.fmi2FreeInstance(c)


def test_a_blob_of_another_model_build_or_interface_is_refused(lib, zig, tmp_path):
    c = lib.ready()
    run_steps(lib, c, 0.0, 10)
    blob = lib.serialize(c)
    other_build = nt.build_native_fmu(MODEL_DESCRIPTION, [EXAMPLE / "oscillator.c"], tmp_path / "b.fmu",
                                      defines={"GNT_TEST_VARIANT": "1"}, targets=("linux64",), zig=zig)
    renamed = tmp_path / "modelDescription.xml"
    renamed.write_text(MODEL_DESCRIPTION.read_text().replace('modelIdentifier="Oscillator"',
                                                             'modelIdentifier="Oscillator2"'))
    other_model = nt.build_native_fmu(renamed, [EXAMPLE / "oscillator.c"], tmp_path / "m.fmu",
                                      targets=("linux64",), zig=zig)
    for fmu, name, words in ((other_build, "Oscillator", ("serialized by build",)),
                             (other_model, "Oscillator2", ("serialized by model 'Oscillator'", "'Oscillator2'"))):
        folder = tmp_path / fmu.stem
        with zipfile.ZipFile(fmu) as z:
            z.extractall(folder)
        other = Library(folder / "binaries" / "linux64" / f"{name}.so")
        d = other.ready()
        state = c_void_p()
        expect_error(other, other.fmi2DeSerializeFMUstate(d, blob, len(blob), byref(state)), *words)
        assert state.value is None
        other.fmi2FreeInstance(d)
    # damaged, truncated or foreign bytes, a Model Exchange state in a Co-Simulation instance
    state = c_void_p()
    flipped = blob[:-20] + bytes([blob[-20] ^ 1]) + blob[-19:]
    expect_error(lib, lib.fmi2DeSerializeFMUstate(c, flipped, len(flipped), byref(state)), "checksum")
    expect_error(lib, lib.fmi2DeSerializeFMUstate(c, blob[:40], 40, byref(state)), "truncated")
    expect_error(lib, lib.fmi2DeSerializeFMUstate(c, blob[:-1], len(blob) - 1, byref(state)), "bytes")
    expect_error(lib, lib.fmi2DeSerializeFMUstate(c, b"\0" * 200, 200, byref(state)), "GNTFMU2S")
    expect_error(lib, lib.fmi2DeSerializeFMUstate(c, None, 0, byref(state)), "serializedState is NULL")
    m = lib.ready(kind=0)
    me_blob = lib.serialize(m)
    assert lib.fmi2DeSerializeFMUstate(c, me_blob, len(me_blob), byref(state)) == ERROR
    assert "a state of a Model Exchange instance cannot be set in a Co-Simulation instance" in lib.last()[2]
    too_small = ctypes.create_string_buffer(8)
    assert lib.fmi2GetFMUstate(c, byref(state)) == OK
    expect_error(lib, lib.fmi2SerializeFMUstate(c, state, too_small, 8), "the buffer has 8 bytes")
    assert lib.fmi2FreeFMUstate(c, byref(state)) == OK
    lib.fmi2FreeInstance(m)
    lib.fmi2FreeInstance(c)


def test_two_instances_in_two_threads_equal_each_alone(lib):
    def run(zeta, out):
        c = lib.ready()
        lib.set(c, zeta=zeta)
        rows = []
        t = 0.0
        for _ in range(20):
            t = run_steps(lib, c, t, 50)
            rows.append(lib.get(c, "x", "v", "energy"))
        lib.fmi2FreeInstance(c)
        out.extend(rows)

    alone = {z: [] for z in (0.05, 0.3)}
    for z, out in alone.items():
        run(z, out)
    together = {z: [] for z in alone}
    threads = [threading.Thread(target=run, args=(z, out)) for z, out in together.items()]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert together == alone and alone[0.05] != alone[0.3]


def test_random_calls_never_crash_and_never_return_fatal(lib):
    """5,000 calls in random order with random sizes and values (NaN, infinities, huge, negative) on a
    Co-Simulation and a Model Exchange instance: statuses stay fmi2OK..fmi2Error, every fmi2Error of an
    instance comes with a message, and both instances still run a normal simulation afterwards."""
    rng = np.random.default_rng(20261215)
    specials = [0.0, 1.0, -1.0, 0.01, 1e-300, 1e300, 1e9, -1e9, math.nan, math.inf, -math.inf]
    real = lambda: float(rng.choice(specials)) if rng.random() < 0.5 else float(rng.normal(0.0, 3.0))
    buffers = dict(r=(c_double * 4)(), i=(c_int * 4)(), vr=(c_uint * 4)(), names=(c_char_p * 2)(b"logEvents", b"x"))
    instances = {1: lib.ready(stop=5.0), 0: lib.ready(kind=0)}
    blobs = {kind: lib.serialize(c) for kind, c in instances.items()}
    states = []

    def call(kind, c):
        n = int(rng.integers(0, 5))
        for k in range(4):
            buffers["vr"][k] = int(rng.integers(0, 12))
            buffers["r"][k] = real()
            buffers["i"][k] = int(rng.integers(-2, 3))
        r, i, vr = buffers["r"], buffers["i"], buffers["vr"]
        choice = int(rng.integers(0, 30))
        state = c_void_p()
        if choice == 0:
            now = c_double(real())
            if rng.random() < 0.7:                      # mostly at the FMU's time (when it has one)
                lib.fmi2GetReal(c, byref(c_uint(VR["time"])), 1, byref(now))
            return lib.fmi2DoStep(c, now.value, real() if rng.random() < 0.5 else 0.01, 1)
        if choice == 1: return lib.fmi2SetReal(c, vr, n, r)
        if choice == 2: return lib.fmi2GetReal(c, vr, n, r)
        if choice == 3: return lib.fmi2SetInteger(c, vr, n, i)
        if choice == 4: return lib.fmi2GetInteger(c, vr, n, i)
        if choice == 5: return lib.fmi2SetBoolean(c, vr, n, i)
        if choice == 6: return lib.fmi2GetBoolean(c, vr, n, i)
        if choice == 7: return lib.fmi2EnterInitializationMode(c)
        if choice == 8: return lib.fmi2ExitInitializationMode(c)
        if choice == 9: return lib.fmi2Terminate(c) if rng.random() < 0.3 else OK
        if choice == 10: return lib.fmi2Reset(c) if rng.random() < 0.3 else OK
        if choice == 11: return lib.fmi2SetupExperiment(c, int(rng.integers(0, 2)), real(), real(),
                                                        int(rng.integers(0, 2)), real())
        if choice == 12: return lib.fmi2EnterEventMode(c)
        if choice == 13: return lib.fmi2NewDiscreteStates(c, byref(EventInfo()))
        if choice == 14: return lib.fmi2EnterContinuousTimeMode(c)
        if choice == 15: return lib.fmi2SetTime(c, real())
        if choice == 16: return lib.fmi2SetContinuousStates(c, r, min(n, 4))
        if choice == 17: return lib.fmi2GetDerivatives(c, r, min(n, 4))
        if choice == 18: return lib.fmi2GetEventIndicators(c, r, min(n, 4))
        if choice == 19: return lib.fmi2GetContinuousStates(c, r, min(n, 4))
        if choice == 20: return lib.fmi2GetNominalsOfContinuousStates(c, r, min(n, 4))
        if choice == 21: return lib.fmi2CompletedIntegratorStep(c, 1, byref(c_int()), byref(c_int()))
        if choice == 22:
            status = lib.fmi2GetFMUstate(c, byref(state))
            if status == OK:
                states.append(state.value)
            return status
        if choice == 23:
            return lib.fmi2SetFMUstate(c, states[int(rng.integers(len(states)))]) if states else OK
        if choice == 24:
            blob = bytearray(blobs[int(rng.integers(0, 2))])
            for _ in range(int(rng.integers(0, 3))):
                blob[int(rng.integers(len(blob)))] ^= 1 << int(rng.integers(8))
            cut = len(blob) if rng.random() < 0.7 else int(rng.integers(len(blob)))
            status = lib.fmi2DeSerializeFMUstate(c, bytes(blob[:cut]), cut, byref(state))
            if status == OK:
                states.append(state.value)
            return status
        if choice == 25: return lib.fmi2SetDebugLogging(c, int(rng.integers(0, 2)), n % 3, buffers["names"])
        if choice == 26: return lib.fmi2GetRealStatus(c, int(rng.integers(-1, 5)), r)
        if choice == 27: return lib.fmi2GetBooleanStatus(c, int(rng.integers(-1, 5)), i)
        if choice == 28: return lib.fmi2GetStatus(c, int(rng.integers(-1, 5)), i)
        return lib.fmi2CancelStep(c)

    for _ in range(5000):
        kind = int(rng.integers(0, 2))
        before = len(lib.messages)
        status = call(kind, instances[kind])
        assert status in (OK, WARNING, DISCARD, ERROR), status
        if status == ERROR:
            assert len(lib.messages) > before and lib.messages[-1][0] == ERROR
    assert all(status != FATAL for status, _, _ in lib.messages)
    for kind, c in instances.items():
        assert lib.fmi2Reset(c) == OK
        assert lib.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) == OK
        lib.set(c, F=F)
        assert lib.fmi2EnterInitializationMode(c) == OK and lib.fmi2ExitInitializationMode(c) == OK
        assert lib.get(c, "x", "v") == [1.0, 0.0]
    run_steps(lib, instances[1], 0.0, 100)
    assert abs(lib.get(instances[1], "x")[0] - closed_form(np.array([1.0]))[0][0]) < 1e-9
    for address in states:
        assert lib.fmi2FreeFMUstate(instances[1], byref(c_void_p(address))) == OK
    for c in instances.values():
        lib.fmi2FreeInstance(c)


# ------------------------------------------------------------------ the toolchain's errors


def test_a_compile_error_is_a_toolchain_error_with_the_command_and_stderr(zig, tmp_path):
    broken = tmp_path / "broken.c"
    broken.write_text("int fmi2GetVersion(void) { return undefined_thing; }\n")
    with pytest.raises(nt.ToolchainError) as info:
        nt.compile_native([broken], [], "linux64", tmp_path / "broken.so", zig=zig)
    message = str(info.value)
    assert "compiling for linux64 failed" in message and "-target x86_64-linux-gnu.2.17" in message
    assert "undefined_thing" in message and str(broken) in message
    with pytest.raises(nt.ToolchainError, match="C sources missing"):
        nt.compile_native([tmp_path / "absent.c"], [], "win64", tmp_path / "x.dll", zig=zig)
    with pytest.raises(nt.ToolchainError, match="unknown native target 'win32'"):
        nt.compile_native([broken], [], "win32", tmp_path / "x.dll", zig=zig)


def test_no_compiler_is_a_toolchain_error(monkeypatch):
    from fmu_packaging.recipe import BuildError

    monkeypatch.setattr(nt, "_candidates", lambda: iter([("/nonexistent/zig",)]))
    with pytest.raises(BuildError) as info:
        nt.find_zig()
    assert isinstance(info.value, nt.ToolchainError)
    assert "no zig C compiler found" in str(info.value) and "scripts/setup-native.sh" in str(info.value)


def test_the_fmi_headers_carry_their_license():
    """The FMI 2.0 headers (from FMPy's c-code) are 2-clause BSD: shipped with their notice."""
    headers = sorted(nt.FMI2_INCLUDE.glob("*.h"))
    assert [h.name for h in headers] == ["fmi2FunctionTypes.h", "fmi2Functions.h", "fmi2TypesPlatform.h"]
    for header in headers:
        text = header.read_text()
        assert "2-Clause BSD License" in text and "Modelica Association Project" in text
