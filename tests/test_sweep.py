"""Sizing studies: serial and Dask runs agree, a killed worker, resuming, invalid points, structures."""
from __future__ import annotations

import sqlite3
import threading
import time
from pathlib import Path

import pytest

from cosim.study import load_study
from cosim.sweep import run_study

BASE = Path(__file__).resolve().parents[1] / "examples" / "studies" / "short_mission.toml"


def write_study(tmp_path, extra_factor="", t_end=3.0):
    path = tmp_path / "study.toml"
    path.write_text(f"""[study]
base = "{BASE}"
design = "grid"
[fixed]
"simulation.t_end_s" = {t_end}
[[factor]]
key = "powertrain.battery.cells_parallel"
values = [4, 8]
[[factor]]
key = "powertrain.gearbox.ratio"
values = [70.0, 78.71]
{extra_factor}
""")
    return path


def kpis_by_id(run):
    return {r["id"]: r["kpis"] for r in run.rows if r["status"] == "ok"}


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("serial")
    run = run_study(write_study(tmp), tmp / "out", workers=1, progress=False)
    run.out = tmp / "out"
    return run


@pytest.fixture(scope="module")
def cluster():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as local, distributed.Client(local) as client:
        yield client


def test_serial_run_writes_store_table_plots_and_report(serial):
    assert serial.ran == 4 and serial.invalid == 0
    assert all(r["status"] == "ok" for r in serial.rows)
    kpis = kpis_by_id(serial)
    for k in kpis.values():
        assert k["Wh_per_km"] > 0 and 0.0 <= k["SOC_min"] <= k["SOC_final"] + 1e-12 <= 1.0
        assert abs(k["energy_closure_rel_error"]) < 1e-3 and k["completed"]
    assert len({round(k["Wh_per_km"], 9) for k in kpis.values()}) == 4        # the parameters took effect
    capacities = sorted({k["battery_capacity_Ah"] for k in kpis.values()})
    assert capacities == [10.0, 20.0]                                          # 4 and 8 cells of 2.5 A h
    for name in ("results.sqlite", "points.csv", "report.md", "pareto.png", "sensitivity.png",
                 "heatmap_Wh_per_km.png", "soc_best.png"):
        assert (serial.out / name).is_file(), name


def test_fmus_are_built_once_per_structure(serial):
    """cells_parallel is structural (pack topology), the gear ratio an FMU parameter: two powertrain
    builds for four points, one vehicle and one driver build."""
    built = {kind: len(list((serial.out / "fmus" / kind).iterdir())) for kind in ("vehicle", "powertrain", "driver")}
    assert built == {"vehicle": 1, "powertrain": 2, "driver": 1}


def test_dask_local_cluster_gives_identical_kpis(serial, cluster, tmp_path):
    run = run_study(write_study(tmp_path), tmp_path / "out", scheduler=cluster, progress=False)
    assert kpis_by_id(run) == kpis_by_id(serial)


def test_a_killed_worker_does_not_lose_points(cluster, tmp_path):
    import os
    import signal

    out = tmp_path / "out"
    study = write_study(tmp_path, t_end=6.0)
    killed = []

    def kill_one_worker_after_the_first_point():
        deadline = time.time() + 300
        while time.time() < deadline:
            try:
                with sqlite3.connect(out / "results.sqlite") as db:
                    if db.execute("SELECT COUNT(*) FROM points").fetchone()[0] >= 1:
                        break
            except sqlite3.Error:
                pass
            time.sleep(0.2)
        pids = cluster.run(os.getpid)                  # worker address -> process id
        killed.append(pids[sorted(pids)[0]])
        os.kill(killed[0], signal.SIGKILL)              # the nanny starts a new worker; its tasks move

    killer = threading.Thread(target=kill_one_worker_after_the_first_point, daemon=True)
    killer.start()
    run = run_study(study, out, scheduler=cluster, progress=False)
    killer.join(timeout=60)
    assert killed and killed[0] not in cluster.run(os.getpid).values()     # that process is gone
    assert len(run.rows) == 4 and all(r["status"] == "ok" for r in run.rows), [r["error"] for r in run.rows]


def test_an_interrupted_study_resumes_without_repeating_points(tmp_path):
    study = write_study(tmp_path)
    first = run_study(study, tmp_path / "out", workers=1, progress=False, stop_after=2, report=False)
    assert first.ran == 2 and len(first.rows) == 2
    second = run_study(study, tmp_path / "out", workers=1, progress=False)
    assert second.ran == 2 and second.skipped == 2 and len(second.rows) == 4
    assert {r["id"] for r in first.rows} < {r["id"] for r in second.rows}


def test_an_invalid_point_is_reported_and_skipped(tmp_path):
    extra = '[[factor]]\nkey = "powertrain.battery.capacity_Ah"\nvalues = [2.5, -1.0]\n'
    run = run_study(write_study(tmp_path, extra_factor=extra), tmp_path / "out", workers=2, progress=False)
    invalid = [r for r in run.rows if r["status"] == "invalid"]
    assert len(invalid) == 4 and run.ran == 4
    assert all("battery.capacity_Ah = -1" in r["error"] and "must be > 0" in r["error"] for r in invalid)
    assert all(r["status"] == "ok" for r in run.rows if r["changes"]["powertrain.battery.capacity_Ah"] == 2.5)
    report = (tmp_path / "out" / "report.md").read_text()
    assert "4 invalid" in report and "battery.capacity_Ah = -1" in report


def test_study_validation_names_key_value_and_rule(tmp_path):
    from gnt_fmu.validation import ConfigError

    path = tmp_path / "bad.toml"
    path.write_text('[study]\nbase = "missing.toml"\ndesign = "random"\n[[factor]]\nkey = "x.y"\nvalues = []\n')
    with pytest.raises(ConfigError) as err:
        load_study(path)
    text = str(err.value)
    assert "study.base = 'missing.toml': file not found" in text
    assert "study.design = 'random': must be one of grid, list, lhs" in text
    assert "factor[0].values = []: must be a list of one or more values" in text


def test_latin_hypercube_covers_every_stratum(tmp_path):
    path = tmp_path / "lhs.toml"
    path.write_text(f'[study]\nbase = "{BASE}"\ndesign = "lhs"\nsamples = 10\nseed = 3\n'
                    '[[factor]]\nkey = "powertrain.gearbox.ratio"\nrange = [60.0, 100.0]\n'
                    '[[factor]]\nkey = "powertrain.battery.cells_series"\nrange = [6, 8]\ninteger = true\n')
    points = load_study(path).design_points()
    ratios = sorted(p["powertrain.gearbox.ratio"] for p in points)
    assert [int((r - 60.0) / 4.0) for r in ratios] == list(range(10))        # one point per tenth of the range
    assert {p["powertrain.battery.cells_series"] for p in points} <= {6, 7, 8}
    assert points == load_study(path).design_points()                          # the seed fixes the sample


def test_an_edited_base_scenario_runs_its_points_again(tmp_path):
    """Point ids include the base scenario's files: after an edit the old rows are not reused, and
    the report covers only the current design."""
    base = tmp_path / "base.toml"
    base.write_text(BASE.read_text().replace('"../../cosim/scenarios/', f'"{BASE.parents[2]}/cosim/scenarios/')
                    .replace("t_end_s = 40.0", "t_end_s = 2.0"))
    study = tmp_path / "study.toml"
    study.write_text(f'[study]\nbase = "{base}"\ndesign = "list"\n[[point]]\n"powertrain.gearbox.ratio" = 70.0\n'
                     '[[point]]\n"vehicle.terrain.surface" = "sand"\n')
    first = run_study(study, tmp_path / "out", workers=1, progress=False)
    base.write_text(base.read_text().replace("t_end_s = 2.0", "t_end_s = 3.0"))
    second = run_study(study, tmp_path / "out", workers=1, progress=False)
    assert first.ran == 2 and second.ran == 2 and second.skipped == 0 and len(second.rows) == 2
    assert {r["id"] for r in first.rows}.isdisjoint({r["id"] for r in second.rows})
    assert all(r["kpis"]["mission_time_s"] == pytest.approx(3.0) for r in second.rows)


def test_a_dead_local_worker_process_is_replaced_and_its_point_rerun(tmp_path):
    from cosim.sweep import PointJob, _local_results
    from sweep_crash_helper import crash_once

    jobs = [PointJob(id=name, changes={"n": k}, scenario="", out_dir=str(tmp_path / name))
            for k, name in enumerate(("crashes", "a", "b"))]
    rows = list(_local_results(jobs, workers=2, function=crash_once))
    assert sorted(r["id"] for r in rows) == ["a", "b", "crashes"]
    assert all(r["status"] == "ok" for r in rows)
    assert (tmp_path / "crashes" / "crashed-once").exists()
