"""What the native FMUs' tests check the same way for GNTVehicle, Powertrain and Driver (test_native_fmu.py,
test_native_powertrain.py, test_native_driver.py): a C test host compiled for both platforms with the FMU's
toolchain, run on Linux (optionally under ``env -i`` from a copied folder) and under wine, and fmi-sim under
``env -i``. The checks of the binaries themselves (imports, symbol versions) are test_native_toolchain.py's
``check_shared_object`` and ``check_dll``.
"""
from __future__ import annotations

import subprocess
from pathlib import Path

import pytest


def compile_host(host_c: Path, target: str, out: Path) -> Path:
    """A C test host (build/native/*/host.c on fmw_test_host.h) for "linux64" or "win64", with the FMU's zig."""
    from fmu_packaging import native_toolchain as nt

    return nt.compile_native([host_c], [nt.FMI2_INCLUDE, nt.FMI2_DIR], target, out, shared=False, exports=None,
                             libs=["dl"] if target == "linux64" else ())


def run_linux_host(host_c: Path, library: str, args, folder: Path, *, env_i: bool = False
                   ) -> subprocess.CompletedProcess:
    """The linux64 host compiled into ``folder`` and run there on ``library`` (a path, or a name relative to
    ``folder``); ``env_i``: with no environment at all. Fails the test when the host fails."""
    host = compile_host(host_c, "linux64", folder / "host")
    proc = subprocess.run([*(["env", "-i"] if env_i else []), str(host), library, *args], capture_output=True,
                          text=True, timeout=120, cwd=folder)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc


def run_windows_host(host_c: Path, dll: Path, args, folder: Path) -> subprocess.CompletedProcess:
    """The win64 host run under wine (a fresh prefix in ``folder``) on a copy of ``dll``; skipped without a
    64-bit wine. Waits for the prefix's wineserver, so the next test starts clean; fails the test when the
    host fails."""
    import shutil

    from test_native_toolchain import find_wine

    wine = find_wine()
    if wine is None:
        pytest.skip("no 64-bit wine (its loader with x86_64-unix/ntdll.so and x86_64-windows/ucrtbase.dll): "
                    "scripts/setup-native.sh installs Debian's wine64")
    host = compile_host(host_c, "win64", folder / "host.exe")
    shutil.copy2(dll, folder / dll.name)
    env = {"PATH": "/usr/bin:/bin", "HOME": str(folder), "WINEPREFIX": str(folder / "wineprefix"),
           "WINEDEBUG": "-all", "WINEDLLOVERRIDES": "mscoree=;mshtml=;winemenubuilder.exe="}
    try:
        proc = subprocess.run([wine, str(host), dll.name, *args], capture_output=True, text=True, timeout=300,
                              cwd=folder, env=env)
    finally:
        server = Path(wine).with_name("wineserver64")
        if server.exists():
            subprocess.run([str(server), "-w"], env=env, timeout=60, capture_output=True)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc


def run_fmi_sim(exe: str, folder: Path, fmu_name: str, inputs_csv: str, mode: str, step: float, t_end: float
                ) -> list[str]:
    """fmi-sim under ``env -i`` in ``folder`` (holding ``fmu_name``) with the inputs ``inputs_csv``: the lines
    of its output CSV (a header, then one row per output point). Fails the test when fmi-sim fails."""
    (folder / "in.csv").write_text(inputs_csv)
    # fmi-sim 0.7 takes Model Exchange's Euler step from --output-interval (its --step is not used there)
    command = ["env", "-i", exe, "--model", fmu_name, "-i", "in.csv", "-o", f"{mode}.csv", mode,
               "--step" if mode == "co-simulation" else "--output-interval", str(step), "-s", "0", "-f", str(t_end),
               "-n", "0"]
    proc = subprocess.run(command, capture_output=True, text=True, timeout=600, cwd=folder)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    return (folder / f"{mode}.csv").read_text().splitlines()
