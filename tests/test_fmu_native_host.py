"""GNTVehicle.fmu of the pythonfmu backend in a non-Python host: the Rust fmi-sim CLI (installed by
scripts/setup-hosts.sh); the native backend's runs are in tests/test_native_fmu.py.

No LD_PRELOAD, no PYTHONPATH: the FMU's shim must find libpython and the packages itself.
"""
from __future__ import annotations

import csv
import os
import subprocess
import sys

import pytest

from fmu_helpers import LoggedFMU, fmi_sim_executable


@pytest.fixture(scope="module")
def fmi_sim():
    exe = fmi_sim_executable()
    if exe is None:
        pytest.fail("the Rust fmi-sim host is missing: run scripts/setup-hosts.sh (scripts/test.sh does)")
    return exe


@pytest.fixture(scope="module")
def g2t_fmu(tmp_path_factory):
    out = tmp_path_factory.mktemp("native")
    proc = subprocess.run([sys.executable, "-m", "gnt_cli.gnt_fmu", "build", "G2T", "-o", str(out), "--backend", "python"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    return out / "GNTVehicle.fmu"


def clean_env(**extra):
    env = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "PYTHONPATH", "PYTHONHOME")}
    env["RUST_BACKTRACE"] = "0"
    env["RUST_LOG"] = "warn"            # fmi-sim prints the FMU's warnings and errors
    env.update(extra)
    return env


def run_fmi_sim(fmi_sim, fmu, tmp_path, t_end, step, init_values=(), env=None):
    inputs = tmp_path / "in.csv"
    inputs.write_text(f"time,tau_r0,tau_l0\n0,0.3,0.32\n{t_end},0.3,0.32\n")
    out = tmp_path / "out.csv"
    command = [fmi_sim, "--model", str(fmu), "-i", str(inputs), "-o", str(out), "co-simulation",
               "--step", str(step), "-s", "0", "-f", str(t_end), "-n", "0"]
    for item in init_values:
        command += ["--init-values", item]
    proc = subprocess.run(command, capture_output=True, text=True, timeout=600, env=env or clean_env())
    return proc, out


def read_table(path):
    with open(path) as handle:
        rows = list(csv.reader(handle))
    return rows[0], [[float(v) for v in row] for row in rows[1:]]


def test_rust_host_equals_fmpy(fmi_sim, g2t_fmu, tmp_path):
    proc, out = run_fmi_sim(fmi_sim, g2t_fmu, tmp_path, t_end=5.0, step=0.01, init_values=["segment[2].m=24"])
    assert proc.returncode == 0, proc.stderr[-2000:]
    header, rows = read_table(out)
    assert len(rows) == 501 and header[0] == "time"
    # the same run in FMPy: same inputs, parameter, tolerance (fmi-sim passes the default 1e-8) and steps
    fmu = LoggedFMU(g2t_fmu)
    fmu.initialize(parameters={"segment[2].m": 24.0}, tolerance=1e-8)
    worst = 0.0
    for k, row in enumerate(rows):
        if k:
            fmu.set_inputs(tau_r0=0.3, tau_l0=0.32)
            fmu.fmu.doStep(currentCommunicationPoint=0.01 * (k - 1), communicationStepSize=0.01)
        ours = fmu.get(header[1:])
        for name, value in zip(header[1:], row[1:]):
            worst = max(worst, abs(value - ours[name]) / max(abs(value), abs(ours[name]), 1e-9))
    fmu.close()
    assert worst <= 1e-9
    final = dict(zip(header, rows[-1]))
    assert final["x0"] > 1.0 and final["y0"] < -0.1 and abs(final["beta2"]) > 1e-4   # it moved and turned


def test_rust_host_reports_missing_numpy_without_crashing(fmi_sim, g2t_fmu, tmp_path):
    """A Python without numpy: a clear error through the FMI logger, and the host exits normally."""
    bare = tmp_path / "bare"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(bare)], check=True, timeout=120)
    proc, _ = run_fmi_sim(fmi_sim, g2t_fmu, tmp_path, t_end=0.1, step=0.01,
                          env=clean_env(GNT_FMU_PYTHON=str(bare / "bin" / "python")))
    output = proc.stdout + proc.stderr
    assert proc.returncode == 1                              # an error status, not a signal
    assert "GNTVehicle needs numpy and scipy" in output and "No module named 'numpy'" in output


def test_rust_host_reports_a_missing_libpython(fmi_sim, g2t_fmu, tmp_path):
    proc, _ = run_fmi_sim(fmi_sim, g2t_fmu, tmp_path, t_end=0.1, step=0.01,
                          env=clean_env(GNT_FMU_LIBPYTHON=str(tmp_path / "libpython-missing.so")))
    assert proc.returncode == 1
    assert "cannot load the Python runtime" in proc.stdout + proc.stderr


def test_rust_host_names_a_missing_python_executable(fmi_sim, g2t_fmu, tmp_path):
    """The interpreter of resources/gnt_fmu_python.txt (here overridden) does not exist: the log names
    that path instead of failing later with "No module named 'numpy'"."""
    missing = tmp_path / "gone" / "bin" / "python3"
    proc, _ = run_fmi_sim(fmi_sim, g2t_fmu, tmp_path, t_end=0.1, step=0.01,
                          env=clean_env(GNT_FMU_PYTHON=str(missing)))
    output = proc.stdout + proc.stderr
    assert proc.returncode == 1
    assert f"the Python executable {missing}" in output and "does not exist" in output
    assert "No module named" not in output
