"""gnt-sim as a user runs it: the contract command form, inputs as number/expression/CSV,
clear errors with exit status 2, jackknife with exit status 3."""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from gnt_fmu.results import read_csv


def gnt_sim(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "gnt_cli.gnt_sim", *map(str, args)], capture_output=True,
                          text=True, cwd=cwd, timeout=300)


def test_contract_command_writes_csv_plots_and_metadata(tmp_path):
    out = tmp_path / "run" / "g3t.csv"
    proc = gnt_sim("G3T", "--tau-r", "0.10", "--tau-l", "0.11", "--t-end", "5", "--dt-out", "0.1", "-o", out)
    assert proc.returncode == 0, proc.stderr
    table = read_csv(out)
    assert table["time"][-1] == pytest.approx(5.0) and len(table["time"]) == 51
    required = ["time", "omega_r0", "omega_l0", "v0", "w0", "P_r0", "P_l0", "P_mech", "P_drag", "P_roll",
                "P_grav", "P_brake", "P_useful", "eta", "E_mech", "E_regen", "KE", "PE"]
    required += [f"{c}{i}" for i in range(4) for c in ("x", "y", "psi")] + ["beta1", "beta2", "beta3"]
    assert set(required) <= set(table)
    for plot in ("trajectory", "torques_speeds", "power", "losses"):
        png = out.with_name(f"g3t_{plot}.png")
        assert png.stat().st_size > 10_000 and png.read_bytes()[:4] == b"\x89PNG"
    meta = json.loads(out.with_suffix(".meta.json").read_text())
    assert meta["columns"]["P_mech"]["unit"] == "W" and meta["columns"]["omega_r0"]["unit"] == "rad/s"
    assert meta["completed"] is True


def test_expression_and_csv_table_inputs_agree(tmp_path):
    table = tmp_path / "tau.csv"
    times = np.linspace(0, 4, 401)
    table.write_text("time,tau\n" + "\n".join(f"{t:.4f},{0.5 + 0.1 * t:.6f}" for t in times))
    a = tmp_path / "a.csv"
    b = tmp_path / "b.csv"
    common = ["--t-end", "4", "--dt-out", "0.5", "--no-plots", "--quiet"]
    assert gnt_sim("G1T", "--tau-r", "0.5 + 0.1*t", "--tau-l", "0.5 + 0.1*t", *common, "-o", a).returncode == 0
    assert gnt_sim("G1T", "--tau-r", table, "--tau-l", table, *common, "-o", b).returncode == 0
    ra, rb = read_csv(a), read_csv(b)
    assert np.allclose(ra["x0"], rb["x0"], rtol=1e-7, atol=1e-9)
    assert ra["tau_r0"][-1] == pytest.approx(0.9)


def test_bad_vehicle_file_is_reported_with_key_value_and_rule(tmp_path):
    from conftest import vehicle_dict

    raw = vehicle_dict(2)
    lines = ["[environment]", "g = 9.81", "rho_air = 1.2", "[terrain]", "mu_rr = 0.015", "slope = [0.0, 0.0]",
             "[initial]", "psi = [0.0, 0.0, 0.0]"]
    for i, seg in enumerate(raw["segment"]):
        lines.append("[[segment]]")
        lines += [f"{k} = {0 if (i == 2 and k == 'L') else v}" for k, v in seg.items()]
    path = tmp_path / "bad.toml"
    path.write_text("\n".join(lines))
    proc = gnt_sim(path, "--tau-r", "1", "--tau-l", "1", "--t-end", "1", "--dt-out", "0.1", "-o", tmp_path / "o.csv")
    assert proc.returncode == 2
    assert "segment[2].L = 0: must be > 0" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert not (tmp_path / "o.csv").exists()


@pytest.mark.parametrize("expr, message", [
    ("foo(t)", "--tau-r = 'foo(t)': 'foo' is not allowed (not a listed numpy function)"),
    ("1 +", "--tau-r = '1 +': not a number, a CSV file or a valid expression"),
    ("missing.csv", "--tau-r = 'missing.csv': file not found"),
])
def test_bad_torque_expression(tmp_path, expr, message):
    proc = gnt_sim("G1T", "--tau-r", expr, "--tau-l", "1", "--t-end", "1", "--dt-out", "0.1", "-o", tmp_path / "o.csv")
    assert proc.returncode == 2
    assert message in proc.stderr


def test_jackknife_exit_status_and_partial_results(tmp_path):
    from conftest import vehicle_dict

    out = tmp_path / "rev.csv"
    vehicle = tmp_path / "rev.toml"
    raw = vehicle_dict(1)
    text = ["[initial]", "psi = [0.0, 0.05]", "omega_r0 = -10.0", "omega_l0 = -10.0", "[model]", "jackknife_limit = 0.8"]
    for seg in raw["segment"]:
        text.append("[[segment]]")
        text += [f"{k} = {v}" for k, v in seg.items()]
    vehicle.write_text("\n".join(text))
    proc = gnt_sim(vehicle, "--tau-r", "-0.2", "--tau-l", "-0.2", "--t-end", "30", "--dt-out", "0.1", "-o", out, "--no-plots")
    assert proc.returncode == 3, proc.stderr
    assert "jackknife at t = " in proc.stderr and "|beta1| = 0.8 rad" in proc.stderr
    table = read_csv(out)
    assert table["time"][-1] < 30 and abs(abs(table["beta1"][-1]) - 0.8) < 1e-9
    meta = json.loads(out.with_suffix(".meta.json").read_text())
    assert meta["completed"] is False and "jackknife" in meta["stop_message"]


def test_unwritable_output_and_infinite_end_time(tmp_path):
    (tmp_path / "taken").mkdir()
    proc = gnt_sim("G1T", "--tau-r", "1", "--tau-l", "1", "--t-end", "1", "--dt-out", "0.5", "-o", tmp_path / "taken")
    assert proc.returncode == 2 and "cannot write results" in proc.stderr and "Traceback" not in proc.stderr
    proc = gnt_sim("G1T", "--tau-r", "1", "--tau-l", "1", "--t-end", "inf", "--dt-out", "0.5", "-o", tmp_path / "o.csv")
    assert proc.returncode == 2 and "--t-end = inf: must be finite and > 0" in proc.stderr


def test_input_that_turns_bad_mid_run_keeps_results(tmp_path):
    out = tmp_path / "nan.csv"
    proc = gnt_sim("G1T", "--tau-r", "np.where(t < 0.3, 1.0, np.nan)", "--tau-l", "1", "--t-end", "1",
                   "--dt-out", "0.1", "-o", out, "--no-plots")
    assert proc.returncode == 2
    assert "tau_r0 = nan: must be finite" in proc.stderr and "Traceback" not in proc.stderr
    table = read_csv(out)
    assert 0.2 <= table["time"][-1] < 0.3 + 1e-9
