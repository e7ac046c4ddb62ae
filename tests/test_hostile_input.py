"""Hostile and careless input on the command lines: never executed, rejected before the run with exit
status 2 and a message naming the part or option, no stale or invalid result files."""
from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gnt_cli import gnt_sim as gnt_sim_cli
from gnt_fmu.expressions import FUNCTIONS, compile_expression
from gnt_fmu.inputs import SignalError, parse_signal

ROOT = Path(__file__).resolve().parents[1]

ISSUE_EXPLOIT = ("[c for c in ().__class__.__base__.__subclasses__() if c.__name__=='_wrap_close'][0]"
                 ".__init__.__globals__['system']('touch pwned') or 1")
HOSTILE = [   # (expression, the part the message must name)
    (ISSUE_EXPLOIT, "[c for c in"),
    ("np.savetxt('pwned2',[1]) or 1", "np.savetxt('pwned2',[1]) or 1"),
    ("np.savetxt('pwned2', t)", "np.savetxt"),
    ("__import__('os').system('touch pwned')", "__import__('os').system"),
    ("open('pwned', 'w').write('x')", "open('pwned', 'w').write"),
    ("np.load('pwned.npy')", "np.load"),
    ("np.os.system('touch pwned')", "np.os.system"),
    ("np.sin.__self__", "np.sin.__self__"),
    ("t.__class__.__mro__", "t.__class__.__mro__"),
    ("().__class__", "().__class__"),
    ("(lambda: 1)()", "lambda: 1"),
    ("[x for x in (1,)][0]", "[x for x in (1,)][0]"),
    ("np.where(t > 0, 1, 0)[0]", "np.where(t > 0, 1, 0)[0]"),
    ("getattr(np, 'load')", "getattr"),
    ("eval('1')", "eval"),
    ("np", "np"),
    ("x + 1", "x"),
    ("'__import__'", "'__import__'"),
    ("f'{t}'", "f'{t}'"),
    ("np.sin(t, out=None)", "None"),
    ("np.sin(*(t,))", "*(t,)"),
    ("(t := 2)", "t := 2"),
    ("1 if t else 0", "1 if t else 0"),
    ("{'a': 1}", "{'a': 1}"),
    ("np.frompyfunc(print, 1, 1)(t)", "np.frompyfunc"),
    ("-" * 3000 + "1", "3001 characters"),
]
SUPPORTED = {   # every form the README, the CLI's help and the tests use, with its value at t = 0.5 s and 30 s
    "np.where(t < 20, 4, 3)": (4.0, 3.0),
    "np.where(t > 25, 5, 0)": (0.0, 5.0),
    "np.where(t < 5, 1.0, -0.5)": (1.0, -0.5),
    "1.0 + 0.1*np.sin(t)": (1.0 + 0.1 * np.sin(0.5), 1.0 + 0.1 * np.sin(30.0)),
    "0.1 + 0.01*np.sin(t)": (0.1 + 0.01 * np.sin(0.5), 0.1 + 0.01 * np.sin(30.0)),
    "0.5 + 0.1*t": (0.55, 3.5),
    "np.where(t < 0.3, 1.0, np.nan)": (np.nan, np.nan),
    "2*pi*t - np.pi": (0.0, 59.0 * np.pi),
    "np.where((t > 1) & (t < 40) | (t < 0), 1, 0)": (0.0, 1.0),
    "np.clip(-t**2 + 3*t, 0, 1.5)": (1.25, 0.0),
    "np.minimum(t, 2) / np.maximum(t, 1) % 2": (0.5, 2.0 / 30.0),
    "(0 < t <= 1) * 2.5": (2.5, 0.0),
    "~(t > 1) * 1.0": (1.0, 0.0),
}


@pytest.mark.parametrize("text, value", list(SUPPORTED.items()))
def test_supported_forms_keep_working(text, value):
    f = compile_expression(text)
    np.testing.assert_allclose([f(0.5), f(30.0)], value, rtol=1e-15, atol=0)


def test_every_listed_function_is_numpys():
    for name, arity in FUNCTIONS.items():
        f = compile_expression(f"np.{name}({', '.join(['0.25'] * arity)})")
        assert f(0.0) == pytest.approx(getattr(np, name)(*([0.25] * arity)), nan_ok=True), name


@pytest.mark.parametrize("text, part", HOSTILE)
def test_hostile_expression_is_rejected_by_gnt_sim_without_side_effects(text, part, tmp_path, capsys,
                                                                        monkeypatch):
    monkeypatch.chdir(tmp_path)
    status = gnt_sim_cli.main(["G1T", f"--tau-r={text}", "--tau-l", "0", "--t-end", "1", "--dt-out", "0.5",
                               "-o", "out.csv", "--quiet"])
    err = capsys.readouterr().err
    assert status == 2
    assert part in err and ("is not allowed" in err or "characters, more than" in err)
    assert "Traceback" not in err
    assert list(tmp_path.iterdir()) == []          # no output, no pwned file


def test_issue_exploit_as_a_user_runs_it(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "gnt_cli.gnt_sim", "G1T", "--tau-r", ISSUE_EXPLOIT, "--tau-l", "0",
                           "--t-end", "1", "--dt-out", "0.5", "-o", "out.csv"], cwd=tmp_path, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 2 and "is not allowed" in proc.stderr
    assert list(tmp_path.iterdir()) == []


def test_no_eval_or_exec_in_the_project():
    """The project never evaluates a string as code (the expression language is compiled from its AST)."""
    calls = []
    for package in ("gnt_fmu", "powertrain", "cosim", "build", "examples"):
        for path in (ROOT / package).rglob("*.py"):
            for node in ast.walk(ast.parse(path.read_text())):
                if isinstance(node, ast.Call) and getattr(node.func, "id", None) in ("eval", "exec"):
                    calls.append(f"{path.relative_to(ROOT)}:{node.lineno}")
    assert calls == []


@pytest.mark.parametrize("text, message", [
    ("nan", "--tau-r = 'nan': must be finite"),
    ("inf", "--tau-r = 'inf': must be finite"),
    ("1e400", "--tau-r = '1e400': must be finite"),
    ("9**9**9", "value at t = 0 is inf, must be finite"),
    ("np.log(t)", "value at t = 0 is -inf, must be finite"),
])
def test_non_finite_torque_is_rejected_before_running(text, message, tmp_path, capsys):
    out = tmp_path / "o.csv"
    status = gnt_sim_cli.main(["G1T", "--tau-r", text, "--tau-l", "1", "--t-end", "1", "--dt-out", "0.5",
                               "-o", str(out), "--quiet"])
    assert status == 2 and message in capsys.readouterr().err
    assert not out.exists()


def test_negative_brake_and_table_values_are_rejected_before_running(tmp_path, capsys):
    table = tmp_path / "brake.csv"
    table.write_text("0,1\n1,-2\n")
    for brake, message in (("-1", "--tau-brake-r = '-1': must be >= 0, its smallest value is -1"),
                           (str(table), "must be >= 0, its smallest value is -2"),
                           ("t - 0.5", "its value at t = 0 is -0.5")):
        status = gnt_sim_cli.main(["G1T", "--tau-r", "1", "--tau-l", "1", "--tau-brake-r", brake, "--t-end", "1",
                                   "--dt-out", "0.5", "-o", str(tmp_path / "o.csv"), "--quiet"])
        assert status == 2 and message in capsys.readouterr().err
    assert not (tmp_path / "o.csv").exists()


def test_row_limit_names_the_rows_and_the_option(tmp_path, capsys):
    status = gnt_sim_cli.main(["G1T", "--tau-r", "1", "--tau-l", "1", "--t-end", "1e9", "--dt-out", "1e-9",
                               "-o", str(tmp_path / "o.csv")])
    err = capsys.readouterr().err
    assert status == 2 and "1e+18 output rows" in err and "--max-rows" in err
    assert gnt_sim_cli.output_rows(5.0, 0.1) == 51 and gnt_sim_cli.output_rows(1.0, 0.3) == 5


def test_output_interval_that_does_not_divide_the_end_time_is_said(tmp_path, capsys):
    out = tmp_path / "o.csv"
    status = gnt_sim_cli.main(["G1T", "--tau-r", "1", "--tau-l", "1", "--t-end", "1", "--dt-out", "0.3",
                               "-o", str(out), "--no-plots"])
    err = capsys.readouterr().err
    assert status == 0
    assert "--dt-out = 0.3 s does not divide --t-end = 1 s: the last output interval is shortened to 0.1 s" in err
    times = np.loadtxt(out, delimiter=",", skiprows=1, usecols=0)
    np.testing.assert_allclose(times, [0.0, 0.3, 0.6, 0.9, 1.0], atol=1e-12)


def test_numpy_warnings_become_one_named_message(tmp_path, capsys):
    """np.where evaluates both branches: log of a negative number warns although the value is 1."""
    status = gnt_sim_cli.main(["G1T", "--tau-r", "np.where(t < 1e6, 1, np.log(t - 1e6))", "--tau-l", "1",
                               "--t-end", "1", "--dt-out", "0.5", "-o", str(tmp_path / "o.csv"), "--no-plots"])
    err = capsys.readouterr().err
    assert status == 0
    assert "gnt-sim: warning: during the integration: RuntimeWarning: invalid value encountered in log (" in err
    assert err.count("invalid value encountered in log") == 1


def test_output_checked_before_the_run(tmp_path, capsys):
    (tmp_path / "folder.csv").mkdir()
    blocker = tmp_path / "file"
    blocker.write_text("a file where a folder would be")
    for target, message in ((tmp_path / "folder.csv", "it is a folder"),
                            (blocker / "o.csv", "cannot write results")):
        status = gnt_sim_cli.main(["G1T", "--tau-r", "1", "--tau-l", "1", "--t-end", "100", "--dt-out", "0.5",
                                   "-o", str(target), "--quiet"])
        assert status == 2 and message in capsys.readouterr().err
    assert blocker.read_text() == "a file where a folder would be"


def test_rerun_replaces_the_previous_runs_files_only(tmp_path):
    out = tmp_path / "run.csv"
    mine = tmp_path / "run_notes.txt"
    mine.write_text("a user's file with the run's prefix")
    common = ["G1T", "--tau-r", "1", "--tau-l", "1", "--t-end", "1", "--dt-out", "0.5", "-o", str(out), "--quiet"]
    assert gnt_sim_cli.main(common) == 0
    pngs = sorted(p.name for p in tmp_path.glob("run_*.png"))
    assert len(pngs) == 4
    meta = json.loads(out.with_suffix(".meta.json").read_text(), parse_constant=_no_constant)
    assert sorted(meta["files"]) == sorted(["run.csv", "run.meta.json", *pngs])
    assert gnt_sim_cli.main([*common, "--no-plots"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.csv", "run.meta.json", "run_notes.txt"]
    assert mine.read_text() == "a user's file with the run's prefix"


def test_surface_table_is_not_a_vehicle_preset(tmp_path, capsys):
    status = gnt_sim_cli.main(["surfaces", "--tau-r", "1", "--tau-l", "1", "--t-end", "1", "--dt-out", "0.5",
                               "-o", str(tmp_path / "o.csv")])
    err = capsys.readouterr().err
    assert status == 2 and "preset 'surfaces': not found" in err and "G2T" in err


def _no_constant(name):
    raise ValueError(f"not strict JSON: {name}")


def test_signal_errors_are_value_errors():
    with pytest.raises(SignalError, match="is not allowed"):
        parse_signal("__import__('os')", "tau")
