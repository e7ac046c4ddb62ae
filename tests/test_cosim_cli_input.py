"""gnt-cosim with careless input: named errors with exit status 2 before anything runs, output folders
that never lose a user's file, strict JSON, and sweeps whose exit status says whether any point ran."""
from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from gnt_cli import gnt_cosim as cli
from gnt_kit.result_files import MANIFEST, OutputFolder, ResultFileError, dumps_json
from test_cosim import scenario


def run(*args) -> int:
    return cli.main([str(a) for a in args])


@pytest.mark.parametrize("options, message", [
    (["--step", "-0.01"], "--step = -0.01: must be > 0"),
    (["--step", "-1"], "--step = -1: must be > 0"),
    (["--step", "nan"], "--step = nan: must be finite"),
    (["--step", "0.3", "--t-end", "5"], "--step = 0.3: must divide --t-end = 5"),
    (["--step", "10", "--t-end", "5"], "--step = 10: must not exceed --t-end = 5"),
    (["--t-end", "-5"], "--t-end = -5: must be > 0"),
    (["--iterations", "-1"], "--iterations = -1: must be a whole number >= 0"),
])
def test_bad_options_exit_2_before_anything_runs(options, message, tmp_path, capsys):
    out = tmp_path / "out"
    assert run("run", "-o", out, *options) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not out.exists()


def test_step_longer_than_the_scenario_in_the_file(tmp_path, capsys):
    path = scenario(tmp_path, t_end=5.0, extra="")
    path.write_text(path.read_text().replace("step_s = 0.01", "step_s = 10"))
    assert run("run", path, "-o", tmp_path / "out") == 2
    assert "simulation.step_s = 10: must not exceed simulation.t_end_s = 5" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_unusable_output_folders(tmp_path, capsys):
    blocker = tmp_path / "a_file"
    blocker.write_text("mine")
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        cases = [(blocker, "is a file, not a folder"), (blocker / "sub", "cannot create the folder")]
        if os.geteuid() != 0:                    # root writes into a read-only folder anyway
            cases.append((locked, "the folder is not writable"))
        for target, message in cases:
            assert run("run", "-o", target, "--t-end", "1") == 2
            err = capsys.readouterr().err
            assert message in err and "Traceback" not in err
    finally:
        locked.chmod(0o700)
    assert blocker.read_text() == "mine"


@pytest.mark.parametrize("target", [".", "~"])
def test_folder_with_a_users_files_is_refused_and_kept(target, tmp_path, capsys, monkeypatch):
    home = tmp_path / "home"
    home.mkdir()
    (home / "thesis.tex").write_text("years of work")
    (home / "plots").mkdir()
    (home / "plots" / "path.png").write_bytes(b"a user's own plot")
    monkeypatch.chdir(home)
    monkeypatch.setenv("HOME", str(home))
    assert run("run", "-o", target, "--t-end", "1") == 2
    err = capsys.readouterr().err
    assert "holds files this tool did not write" in err and "thesis.tex" in err and "plots/path.png" in err
    assert sorted(p.name for p in home.rglob("*")) == ["path.png", "plots", "thesis.tex"]


def test_manifest_removes_only_what_the_previous_run_wrote(tmp_path):
    folder = OutputFolder(tmp_path / "out").claim()
    (folder.path / "a.png").write_text("1")
    (folder.path / "fmus").mkdir()
    (folder.path / "fmus" / "X.fmu").write_text("2")
    folder.add(folder.path / "a.png", folder.path / "fmus" / "X.fmu")
    again = OutputFolder(tmp_path / "out").claim()           # a rerun: the previous files go, folders too
    assert sorted(p.name for p in again.path.iterdir()) == [MANIFEST]
    (again.path / "user.txt").write_text("mine")
    with pytest.raises(ResultFileError, match="user.txt"):
        OutputFolder(tmp_path / "out").claim()
    assert (again.path / "user.txt").read_text() == "mine"
    (again.path / MANIFEST).write_text('{"files": ["../../etc/passwd", "/etc/passwd", "user.txt"]}')
    OutputFolder(tmp_path / "out").claim()                   # only relative names inside are honoured
    assert not (again.path / "user.txt").exists() and Path("/etc/passwd").exists()


def test_kept_study_files_survive_a_rerun(tmp_path):
    folder = OutputFolder(tmp_path / "s", keep=("results.sqlite", "points/")).claim()
    (folder.path / "points" / "p1").mkdir(parents=True)
    (folder.path / "points" / "p1" / "results.csv").write_text("kept")
    (folder.path / "results.sqlite").write_text("kept")
    (folder.path / "report.md").write_text("replaced")
    folder.add(folder.path / "results.sqlite", folder.path / "report.md")
    OutputFolder(tmp_path / "s", keep=("results.sqlite", "points/")).claim()
    assert sorted(p.relative_to(tmp_path / "s").as_posix() for p in (tmp_path / "s").rglob("*") if p.is_file()) \
        == [MANIFEST, "points/p1/results.csv", "results.sqlite"]


def test_strict_json_names_the_non_finite_value():
    with pytest.raises(ResultFileError, match=r"a.b\[1\] = nan"):
        dumps_json({"a": {"b": [1.0, float("nan")]}})
    assert json.loads(dumps_json({"Wh_per_km": None, "x": 1.5})) == {"Wh_per_km": None, "x": 1.5}


def test_rerun_replaces_plots_and_writes_strict_json(tmp_path, capsys):
    path = scenario(tmp_path, t_end=1.0)
    out = tmp_path / "out"
    assert run("run", path, "-o", out, "--quiet") == 0
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert len(pngs) == 7
    manifest = json.loads((out / MANIFEST).read_text())["files"]
    assert {"results.csv", "summary.json", "system.ssp", *pngs} <= set(manifest)
    assert run("run", path, "-o", out, "--quiet", "--no-plots", "--t-end", "0.5", "--step", "0.05") == 0
    assert list(out.glob("*.png")) == []
    summary = json.loads((out / "summary.json").read_text(), parse_constant=_reject)
    assert summary["step_s"] == 0.05 and summary["distance_m"] >= 0.0
    assert sorted(json.loads((out / MANIFEST).read_text())["files"]) == sorted(
        p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file() and p.name != MANIFEST)


def test_summary_of_a_run_that_does_not_move_is_strict_json(tmp_path):
    """Zero distance: Wh/km is undefined, written as null, not NaN."""
    from cosim.summary import summarize

    final = {"powertrain.E_batt": 3.0, "driver.distance": 0.0, "gnt.KE": 0.0, "gnt.PE": 0.0,
             "powertrain.E_stored": 0.0, "powertrain.E_regen_batt": 0.0, "powertrain.E_wheel": 0.0,
             "gnt.E_mech": 0.0, "powertrain.SOC": 0.9, **{c: 0.0 for c in (
                 "powertrain.E_loss_motor", "powertrain.E_loss_chopper", "powertrain.E_loss_gear",
                 "powertrain.E_loss_batt", "powertrain.E_aux", "gnt.E_drag", "gnt.E_roll", "gnt.E_brake")}}
    summary = summarize(final, {})
    assert summary["Wh_per_km"] is None
    assert json.loads(dumps_json(summary))["Wh_per_km"] is None


def test_sweep_with_no_successful_point_and_zero_workers(tmp_path, capsys):
    from test_sweep import write_study

    study = write_study(tmp_path, extra_factor='[[factor]]\nkey = "powertrain.battery.soc_initial"\n'
                                               'values = [2.0]\n')
    assert run("sweep", study, "-o", tmp_path / "out", "--workers", "1", "--quiet") == 3
    err = capsys.readouterr().err
    assert "(0 ok)" in err and "no point of the study succeeded" in err
    assert run("sweep", study, "-o", tmp_path / "out2", "--workers", "0") == 2
    assert "--workers = 0: must be >= 1" in capsys.readouterr().err


def _reject(name):
    raise ValueError(f"not strict JSON: {name}")
