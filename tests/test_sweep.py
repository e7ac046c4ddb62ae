"""Sizing studies: serial and Dask runs agree, a killed worker, resuming, retrying failed points,
invalid points, structures.

Regression values are marked as such: measured on commit 7498880 (``git rev-parse --short HEAD``);
the runs are deterministic (bit-identical from run to run, and the Dask run equals the serial one),
so their tolerance (rel 1e-6) only leaves room for another numpy/scipy build's rounding."""
from __future__ import annotations

import sqlite3
import threading
import time
from pathlib import Path

import distributed          # a test dependency (pyproject's test extra): missing, the tests must fail
import pytest

from gnt_studies.study import load_study
from gnt_cli.gnt_cosim import run_study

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
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as local, distributed.Client(local) as client:
        yield client


# regression values of the serial study's four points (3 s of the default field), measured since the default
# vehicle is the skid-steer husky (issue 16; the two-wheel one gave 37.2117 Wh/km at (4, 70.0)) and the vehicle
# FMU starts LuGre on DOP853 (at 70:1 since the variants scale the geared rotor's inertia, tractor.drive_inertia,
# with the square of the gear ratio: 0.293 kg m2 instead of 0.37; before, 40.99936 Wh/km at (4, 70.0), the
# distance 1.2722492 m): (cells in parallel, gear ratio) -> KPIs
SERIAL_KPIS = {
    (4, 70.0): {"Wh_per_km": 40.20458982276485, "E_batt_J": 185.03416763012603, "P_batt_peak_W": 93.0991489466307,
                "P_batt_rms_W": 64.34217188700998, "C_rate_peak": 0.3365246611404921,
                "SOC_final": 0.7998150433340072, "loss_motor_J": 27.465264931878732,
                "loss_chopper_J": 10.618251775869009, "loss_gear_J": 17.273707820933875,
                "loss_battery_J": 0.5614807067462996, "speed_rms_error_m_s": 0.014870172763420494,
                "distance_m": 1.278420700816457},
    (4, 78.71): {"Wh_per_km": 40.861294278310886, "E_batt_J": 187.1487066403188,
                 "P_batt_peak_W": 95.49569844686114, "P_batt_rms_W": 65.4428027085189,
                 "C_rate_peak": 0.3452265253403551, "SOC_final": 0.7998129296358466,
                 "loss_motor_J": 27.518424987387647, "loss_chopper_J": 10.480582650808522,
                 "loss_gear_J": 17.710080884994902, "loss_battery_J": 0.5783089674904941,
                 "speed_rms_error_m_s": 0.012860077222156763, "distance_m": 1.2722492706778248},
    (8, 70.0): {"Wh_per_km": 40.14164752959622, "E_batt_J": 184.74450232176375, "P_batt_peak_W": 93.0999812786276,
                "P_batt_rms_W": 64.34282697031296, "C_rate_peak": 0.16788335627928522,
                "SOC_final": 0.7999076674084113, "loss_motor_J": 27.465259554596212,
                "loss_chopper_J": 10.620235967000676, "loss_gear_J": 17.27370015177153,
                "loss_battery_J": 0.2797939902693223, "speed_rms_error_m_s": 0.014870199735768341,
                "distance_m": 1.278420804072992},
    (8, 78.71): {"Wh_per_km": 40.79612536498933, "E_batt_J": 186.8502361164225, "P_batt_peak_W": 95.49664132315047,
                 "P_batt_rms_W": 65.44344209023312, "C_rate_peak": 0.17221483603673196,
                 "SOC_final": 0.7999066149824188, "loss_motor_J": 27.518423310594617,
                 "loss_chopper_J": 10.482443696277393, "loss_gear_J": 17.710076063658843,
                 "loss_battery_J": 0.2881575624302985, "speed_rms_error_m_s": 0.012860093915509671,
                 "distance_m": 1.2722493349874648},
}


def by_design(run) -> dict:
    """(cells in parallel, gear ratio) -> KPIs of the ok points."""
    return {(r["changes"]["powertrain.battery.cells_parallel"], r["changes"]["powertrain.gearbox.ratio"]): r["kpis"]
            for r in run.rows if r["status"] == "ok"}


def test_serial_run_writes_store_table_plots_and_report(serial):
    assert serial.ran == 4 and serial.invalid == 0
    assert all(r["status"] == "ok" for r in serial.rows)
    kpis = by_design(serial)
    assert sorted(kpis) == sorted(SERIAL_KPIS)
    for design, expected in SERIAL_KPIS.items():
        for name, value in expected.items():
            assert kpis[design][name] == pytest.approx(value, rel=1e-6), (design, name)   # regression values
    for k in kpis.values():
        assert 0.0 <= k["SOC_min"] <= k["SOC_final"] + 1e-12 <= 1.0 and k["completed"]
        # measured -7.1e-6 to -8.0e-6 (the four points)
        assert abs(k["energy_closure_rel_error"]) < 4e-5
        assert k["Wh_per_km"] == pytest.approx(k["E_batt_J"] / 3.6 / k["distance_m"], rel=1e-12)
        assert k["Wh_per_tkm"] == pytest.approx(k["Wh_per_km"] / (k["vehicle_mass_kg"] / 1000.0), rel=1e-12)
        # 104 kg: the skid-steer husky_G2T (40 kg, four 2.5 kg wheels) and two trailers; 109 kg with the two-wheel one
        assert k["vehicle_mass_kg"] == 104.0 and k["E_regen_batt_J"] == 0.0 and k["mission_time_s"] == 3.0
    for (cells, ratio), k in kpis.items():
        # the drive is current (torque) controlled below its limits: at one gear ratio (so one drive inertia)
        # every pack gets the same wheel torques, so the same motion and the same mechanical losses, up to the
        # integration of the currents' transients, whose error depends on the design (measured spread 4.6e-7
        # relative at the FMUs' integrator.atol_current_A of 1e-4 A; 6e-13 when the currents had atol 1e-9 A);
        # a design that changed the torques would move them by 1e-3 and more
        same = kpis[(4, ratio)]
        assert k["distance_m"] == pytest.approx(same["distance_m"], rel=2e-6)
        assert k["loss_rolling_J"] == pytest.approx(same["loss_rolling_J"], rel=2e-6)
        assert k["tau_wheel_peak_Nm"] == pytest.approx(same["tau_wheel_peak_Nm"], rel=2e-6)
    # the lighter geared rotor at 70:1 (its inertia 0.79 of the 78.71:1 one's) lets the speed loop bring the
    # tractor up faster with less torque: measured 0.49 % farther in the 3 s, a 2.4 % lower torque peak
    assert kpis[(4, 70.0)]["distance_m"] > 1.003 * kpis[(4, 78.71)]["distance_m"]
    assert kpis[(4, 70.0)]["tau_wheel_peak_Nm"] < 0.99 * kpis[(4, 78.71)]["tau_wheel_peak_Nm"]
    for ratio in (70.0, 78.71):
        four, eight = kpis[(4, ratio)], kpis[(8, ratio)]
        # twice the cells in parallel: twice the capacity and the pack energy, exactly (4 and 8 x 2.5 A h)
        assert (four["battery_capacity_Ah"], eight["battery_capacity_Ah"]) == (10.0, 20.0)
        assert eight["battery_energy_Wh"] == 2.0 * four["battery_energy_Wh"]
        # ... half the pack resistance at about the same current: half the battery loss, half the C-rate
        # and half the SOC drop from the initial 0.8 (measured 0.4984, 0.4990, 0.4993)
        assert eight["loss_battery_J"] / four["loss_battery_J"] == pytest.approx(0.5, abs=0.01)
        assert eight["C_rate_peak"] / four["C_rate_peak"] == pytest.approx(0.5, abs=0.01)
        assert (0.8 - eight["SOC_final"]) / (0.8 - four["SOC_final"]) == pytest.approx(0.5, abs=0.01)
        assert eight["E_batt_J"] < four["E_batt_J"]
        # the motor and gear losses do not depend on the pack at one gear ratio (but for the currents'
        # integration error, which does: measured 2.5e-7 relative at their atol 1e-4 A)
        assert eight["loss_gear_J"] == pytest.approx(four["loss_gear_J"], rel=2e-6)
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
    from gnt_kit.config_files import ConfigError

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
    from gnt_studies.executors import local_results as _local_results
    from gnt_studies.runner import PointJob
    from sweep_crash_helper import crash_once

    jobs = [PointJob(id=name, changes={"n": k}, scenario="", out_dir=str(tmp_path / name))
            for k, name in enumerate(("crashes", "a", "b"))]
    rows = list(_local_results(jobs, workers=2, function=crash_once))
    assert sorted(r["id"] for r in rows) == ["a", "b", "crashes"]
    assert all(r["status"] == "ok" for r in rows)
    assert (tmp_path / "crashes" / "crashed-once").exists()


def test_a_failed_point_is_retried_on_a_rerun_and_finished_ones_are_not(tmp_path, monkeypatch):
    """A point that fails (here: its powertrain FMU is missing on the first run, as after a failed copy)
    is stored as failed; the rerun runs that point again, and only that one, and it ends ok."""
    import dataclasses

    from gnt_studies import sweep

    study = tmp_path / "study.toml"
    study.write_text(f'[study]\nbase = "{BASE}"\ndesign = "list"\n[fixed]\n"simulation.t_end_s" = 2.0\n'
                     '[[point]]\n"powertrain.gearbox.ratio" = 70.0\n[[point]]\n"powertrain.gearbox.ratio" = 78.71\n')
    real_run_point, calls = sweep.run_point, []

    def missing_fmu_for_70(job):
        calls.append(job.id)
        if job.changes["powertrain.gearbox.ratio"] == 70.0:
            job = dataclasses.replace(job, fmus={**job.fmus, "powertrain": str(tmp_path / "gone" / "Powertrain.fmu")})
        return real_run_point(job)

    monkeypatch.setattr(sweep, "run_point", missing_fmu_for_70)
    out = tmp_path / "out"
    first = run_study(study, out, workers=1, progress=False)
    status = {r["changes"]["powertrain.gearbox.ratio"]: r for r in first.rows}
    assert first.ran == 2 and status[70.0]["status"] == "failed" and status[78.71]["status"] == "ok"
    assert "Powertrain.fmu" in status[70.0]["error"] and status[70.0]["kpis"] == {}
    failed_id, ok_id = status[70.0]["id"], status[78.71]["id"]
    with sqlite3.connect(out / "results.sqlite") as db:
        before = dict(db.execute("SELECT id, finished_at FROM points").fetchall())
    ok_csv = out / "points" / ok_id / "results.csv"
    ok_mtime = ok_csv.stat().st_mtime_ns

    calls.clear()

    def recorded(job):
        calls.append(job.id)
        return real_run_point(job)

    monkeypatch.setattr(sweep, "run_point", recorded)
    second = run_study(study, out, workers=1, progress=False)
    assert calls == [failed_id]                                  # only the failed point ran again
    assert second.ran == 1 and second.skipped == 1 and second.invalid == 0
    rows = {r["id"]: r for r in second.rows}
    assert set(rows) == {failed_id, ok_id} and all(r["status"] == "ok" for r in rows.values())
    assert rows[failed_id]["error"] == "" and rows[failed_id]["kpis"]["completed"]
    # regression value of the retried point (45.084493 with the two-wheel default vehicle before issue 16,
    # 49.819219 before the variants scaled the drive inertia with the gear ratio), and its closure (measured -4.4e-6)
    assert rows[failed_id]["kpis"]["Wh_per_km"] == pytest.approx(48.834023396252036, rel=1e-6)
    assert abs(rows[failed_id]["kpis"]["energy_closure_rel_error"]) < 8e-6
    assert rows[ok_id]["kpis"] == status[78.71]["kpis"]              # the finished point kept its row
    with sqlite3.connect(out / "results.sqlite") as db:
        after = dict(db.execute("SELECT id, finished_at FROM points").fetchall())
        stored = dict(db.execute("SELECT id, status FROM points").fetchall())
    assert stored == {failed_id: "ok", ok_id: "ok"}
    assert after[ok_id] == before[ok_id] and after[failed_id] > before[failed_id]
    assert ok_csv.stat().st_mtime_ns == ok_mtime                     # its results were not rewritten
    # the two gear ratios give different designs (the retried point's parameters took effect)
    assert rows[failed_id]["kpis"]["Wh_per_km"] != pytest.approx(rows[ok_id]["kpis"]["Wh_per_km"], rel=1e-6)
