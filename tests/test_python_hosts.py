"""The pythonfmu-backed FMUs in Python hosts: a host of another Python minor version is refused at
fmi2Instantiate with both versions named, and a Python host exits cleanly after running FMUs (the
abort at exit had its root cause in the stock wrapper's teardown, fixed by the shim)."""
from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
OTHER_PYTHON = ROOT / ".hosts" / "python-other" / "bin" / "python"   # scripts/setup-hosts.sh makes it

HOST = """
import sys
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2CallbackAllocateMemoryTYPE, \\
    fmi2CallbackFreeMemoryTYPE
from fmpy import calloc, free
log = []
def logger(env, name, status, category, message):
    log.append(message.decode())
callbacks = fmi2CallbackFunctions()
callbacks.logger = fmi2CallbackLoggerTYPE(logger)
callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
for path in sys.argv[1:]:
    md = read_model_description(path)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), modelIdentifier=md.coSimulation.modelIdentifier,
                    instanceName="host")
    try:
        fmu.instantiate(callbacks=callbacks)
    except Exception:
        print("REFUSED:", " | ".join(log))
        continue
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    for k in range(20):
        fmu.doStep(currentCommunicationPoint=0.01 * k, communicationStepSize=0.01)
    fmu.terminate()
    fmu.freeInstance()
    print("RAN:", md.coSimulation.modelIdentifier)
"""


def test_host_of_another_python_minor_version_is_refused_and_exits_cleanly(fmus, pt_fmus, tmp_path):
    if not OTHER_PYTHON.is_file():
        pytest.skip("no Python host of another minor version: scripts/setup-hosts.sh makes .hosts/python-other "
                    "from a python3.X (X other than this one's) on PATH or under pyenv, and this machine has none")
    script = tmp_path / "host.py"
    script.write_text(HOST)
    for _ in range(3):                               # an abort at exit came in 10 of 10 runs before the fix
        proc = subprocess.run([str(OTHER_PYTHON), str(script), str(fmus["G2T"]), str(pt_fmus["husky_24V"])],
                              capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stderr[-2000:]
    version = subprocess.run([str(OTHER_PYTHON), "-c", "import sys; print(sys.version.split()[0])"],
                             capture_output=True, text=True).stdout.strip()
    ours = f"{sys.version_info[0]}.{sys.version_info[1]}"
    refusals = [line for line in proc.stdout.splitlines() if line.startswith("REFUSED")]
    assert len(refusals) == 2
    for line in refusals:
        assert f"this process runs Python {'.'.join(version.split('.')[:2])} ({version}" in line
        assert f"the FMU was built for Python {ours}" in line


def test_python_host_runs_fmus_and_exits_cleanly(fmus, pt_fmus, tmp_path):
    script = tmp_path / "host.py"
    script.write_text(HOST)
    proc = subprocess.run([sys.executable, str(script), str(fmus["G2T"]), str(pt_fmus["husky_24V"])],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.count("RAN:") == 2


@pytest.mark.slow
def test_no_use_after_free_at_exit_under_valgrind(pt_fmus, tmp_path):
    """The root cause of the abort at exit, checked directly: the stock wrapper's library destructor
    released its static shared_ptr after exit had destroyed it (valgrind: an invalid read in
    finalizePythonInterpreter). The shim now resets that state first."""
    valgrind = shutil.which("valgrind")
    if valgrind is None:
        pytest.skip("valgrind is not installed (Debian package valgrind)")
    script = tmp_path / "host.py"
    script.write_text(HOST)
    proc = subprocess.run([valgrind, "-q", "--error-limit=no", sys.executable, str(script),
                           str(pt_fmus["husky_24V"])], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0 and "RAN: Powertrain" in proc.stdout, proc.stderr[-3000:]
    assert "finalizePythonInterpreter" not in proc.stderr and "onLibraryUnload" not in proc.stderr
