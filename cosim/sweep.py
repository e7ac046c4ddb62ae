"""Sizing studies: run every point of a study, locally on all cores or on a Dask cluster.

Data flow: study TOML (:mod:`cosim.study`) -> one scenario variant per point
(validated: an invalid point is recorded with its key, value and rule, the
rest still runs) -> FMUs built once per *structure* (the files with every FMU
parameter taken out: points that differ only in parameters share FMUs and set
their values at initialization) -> co-simulations (processes: pythonfmu keeps
one interpreter per process) -> KPIs (:mod:`cosim.kpis`) -> a SQLite store,
one row per point as it arrives -> ``points.csv``, plots and ``report.md``
(:mod:`cosim.study_report`).

Layout of the output directory::

    results.sqlite            the store (table points: id, status, error, changes, kpis, wall_time_s)
    points.csv                every point with its factors and KPIs
    points/<id>/              the point's variant files and results.csv
    fmus/<kind>/<structure>/  the FMUs of each structure
    *.png, report.md
    manifest.json             every file of the study (a rerun replaces the report, keeps the rest)

Rerunning a study skips the points already in the store (finished, failed or
invalid); a failing point is recorded with its error and does not stop the
study.
"""
from __future__ import annotations

import copy
import hashlib
import json
import sqlite3
import sys
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

from gnt_fmu.files import OutputFolder
from gnt_fmu.validation import ConfigError, get_key_path, read_toml, set_key_path

from .study import Study, base_signature, load_study, point_id

KINDS = ("vehicle", "powertrain", "driver")
STUDY_FILES = ("results.sqlite", "points/", "fmus/")    # kept by a rerun (the resume data)
FMU_NAME = {"vehicle": "gnt", "powertrain": "powertrain", "driver": "driver"}


@dataclass
class PointJob:
    """Everything a worker needs to run one point (plain data: it travels to other processes)."""

    id: str
    changes: dict
    scenario: str                            # the variant's scenario file
    out_dir: str
    fmus: dict = field(default_factory=dict)        # FMU name -> path
    parameters: dict = field(default_factory=dict)  # FMU name -> {parameter: value}
    speed_tolerance: float = 0.15
    soc_min: float | None = None


# ------------------------------------------------------------------ structures
def _canonical(kind: str, scenario) -> tuple[dict, list[str]]:
    """(raw description, FMU parameter names) of one of the scenario's files."""
    if kind == "vehicle":
        from gnt_fmu.config import load_vehicle, vehicle_to_dict
        from gnt_fmu.variables import parameter_variables

        vehicle = load_vehicle(scenario.vehicle)
        raw = vehicle_to_dict(vehicle)
        names = [v.name for v in parameter_variables(len(vehicle.segments),
                                                     vehicle.options.friction_model == "lugre")]
    elif kind == "powertrain":
        from powertrain.config import load_powertrain
        from powertrain.variables import parameter_variables

        raw = read_toml(Path(load_powertrain(scenario.powertrain).name), "powertrain")
        names = [v.name for v in parameter_variables(raw)]
    else:
        from cosim.driver_fmu_slave import parameter_variables

        raw = read_toml(Path(scenario.driver), "driver")
        names = [v.name for v in parameter_variables()]
    return raw, [n for n in names if not n.startswith("integrator.")]


def split_structure(kind: str, scenario) -> tuple[str, dict]:
    """(structure hash, parameter values) of one file: the hash ignores every FMU parameter."""
    raw, names = _canonical(kind, scenario)
    skeleton, values = copy.deepcopy(raw), {}
    for name in names:
        try:
            value = get_key_path(raw, name)
        except (KeyError, IndexError, TypeError, ValueError):
            continue                         # a default the file does not set
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            values[name] = float(value)
            set_key_path(skeleton, name, None)
    digest = hashlib.sha256(json.dumps(skeleton, sort_keys=True, default=str).encode()).hexdigest()[:12]
    return digest, values


# ------------------------------------------------------------------ preparing
def prepare(study: Study, out_dir: Path, log=print, skip=frozenset()) -> tuple[list[PointJob], list[dict], list]:
    """Variant files, validation and FMU builds for the points not in ``skip``.

    Returns (jobs to run, rows of points that cannot run, the ids of every
    point of the design).
    """
    from cosim import master
    from cosim.scenario import load_scenario
    from cosim.variants import write_variant
    from gnt_fmu_build.fmu_recipe import BuildError

    jobs, invalid, built, ids = [], [], {}, []
    signature = base_signature(study.base)
    for changes in study.design_points():
        pid = point_id(changes, signature)
        ids.append(pid)
        if pid in skip:
            continue
        point_dir = out_dir / "points" / pid
        try:
            scenario = load_scenario(write_variant(study.base, changes, point_dir))
            split = {kind: split_structure(kind, scenario) for kind in KINDS}
        except ConfigError as exc:
            invalid.append({"id": pid, "changes": changes, "status": "invalid", "error": str(exc)})
            continue
        fmus = {}
        try:
            for kind, (digest, _) in split.items():
                key = (kind, digest)
                if key not in built:
                    log(f"building {FMU_NAME[kind]} FMU for structure {digest}")
                    built[key] = str(master.build_fmu(FMU_NAME[kind], scenario, out_dir / "fmus" / kind / digest))
                fmus[FMU_NAME[kind]] = built[key]
        except (BuildError, ConfigError, RuntimeError) as exc:
            invalid.append({"id": pid, "changes": changes, "status": "failed", "error": f"FMU build: {exc}"})
            continue
        jobs.append(PointJob(id=pid, changes=changes, scenario=str(point_dir / "scenario.toml"),
                             out_dir=str(point_dir), fmus=fmus,
                             parameters={FMU_NAME[k]: values for k, (_, values) in split.items()},
                             speed_tolerance=study.speed_rms_error, soc_min=study.soc_min))
    return jobs, invalid, ids


# ------------------------------------------------------------------ one point
def run_point(job: PointJob) -> dict:
    """Co-simulate one point; never raises: a failure is a row with status 'failed' and its error."""
    start = time.perf_counter()
    row = {"id": job.id, "changes": job.changes, "status": "failed", "error": "", "kpis": {}}
    try:
        from cosim import master
        from cosim.kpis import compute_kpis
        from cosim.scenario import load_scenario
        from cosim.summary import summarize
        from gnt_fmu.config import load_vehicle
        from gnt_fmu.files import dumps_json
        from gnt_fmu.results import read_csv
        from powertrain.config import load_powertrain

        import os

        scenario = load_scenario(job.scenario)
        csv_path = Path(job.out_dir) / "results.csv"
        # written under a name of this process, renamed when complete: a run on a worker that dies
        # (and is rerun elsewhere) never leaves a partial results.csv
        partial = csv_path.with_name(f"results.{os.getpid()}.partial.csv")
        result = master.run(scenario, {k: Path(v) for k, v in job.fmus.items()}, partial, progress=False,
                            parameters=job.parameters)
        partial.replace(csv_path)
        if not result.completed:
            row["error"] = result.message
        else:
            summary = summarize(result.final, result.initial)
            kpis = compute_kpis(read_csv(csv_path), summary, load_vehicle(scenario.vehicle),
                                load_powertrain(scenario.powertrain), job.speed_tolerance, job.soc_min)
            dumps_json(kpis, "KPIs")            # a non-finite KPI fails the point, naming the KPI
            row["kpis"], row["status"] = kpis, "ok"
    except Exception as exc:  # noqa: BLE001 - recorded, the study goes on
        row["error"] = f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=3)}"
    row["wall_time_s"] = time.perf_counter() - start
    return row


# ------------------------------------------------------------------ the store
class Store:
    """SQLite store of the study: one row per point, written as results arrive."""

    def __init__(self, path: Path):
        self.db = sqlite3.connect(path)
        self.db.execute("CREATE TABLE IF NOT EXISTS points (id TEXT PRIMARY KEY, status TEXT, error TEXT, "
                        "changes TEXT, kpis TEXT, wall_time_s REAL, finished_at REAL)")
        self.db.commit()

    def finished(self) -> set[str]:
        """Points not to run again: those that ran or are invalid (failed ones are retried)."""
        return {r[0] for r in self.db.execute("SELECT id FROM points WHERE status != 'failed'")}

    def add(self, row: dict) -> None:
        self.db.execute("INSERT OR REPLACE INTO points VALUES (?, ?, ?, ?, ?, ?, ?)",
                        (row["id"], row["status"], row.get("error", ""), json.dumps(row["changes"], sort_keys=True),
                         json.dumps(row.get("kpis", {}), allow_nan=False), row.get("wall_time_s", 0.0), time.time()))
        self.db.commit()

    def rows(self, ids=None) -> list[dict]:
        """The stored rows (of ``ids`` only, in that order, when given)."""
        out = []
        for pid, status, error, changes, kpis, wall, _ in self.db.execute("SELECT * FROM points ORDER BY rowid"):
            if ids is not None and pid not in ids:
                continue
            out.append({"id": pid, "status": status, "error": error, "changes": json.loads(changes),
                        "kpis": json.loads(kpis), "wall_time_s": wall})
        return out

    def close(self) -> None:
        self.db.close()


# ------------------------------------------------------------------ execution
class StudyProgress:
    def __init__(self, total: int, enabled: bool):
        self.total, self.enabled, self.start = total, enabled, time.perf_counter()
        self.ok = self.failed = 0

    def __call__(self, row: dict) -> None:
        if row["status"] == "ok":
            self.ok += 1
        else:
            self.failed += 1
        if not self.enabled:
            return
        done = self.ok + self.failed
        elapsed = time.perf_counter() - self.start
        eta = elapsed / done * (self.total - done) if done else float("nan")
        print(f"points {done}/{self.total}: {self.ok} ok, {self.failed} failed, {self.total - done} remaining, "
              f"elapsed {elapsed:.0f} s, eta {eta:.0f} s", file=sys.stderr, flush=True)


def _failed_row(job: PointJob, error: str) -> dict:
    return {"id": job.id, "changes": job.changes, "status": "failed", "kpis": {}, "error": error,
            "wall_time_s": 0.0}


def _local_results(jobs, workers: int, attempts: int = 3, function=None):
    """Rows as points finish. A worker process that dies (a crash in native code, an OOM kill)
    breaks the pool: the points it took down are run again in a new pool, up to ``attempts`` times.
    ``function`` (default :func:`run_point`) runs one job."""
    function = function or run_point
    if workers <= 1:
        for job in jobs:
            yield function(job)
        return
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    tries = {job.id: 0 for job in jobs}
    pending = list(jobs)
    while pending:
        retry = []
        with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn")) as pool:
            futures = {pool.submit(function, job): job for job in pending}
            try:
                for future in as_completed(futures):
                    job = futures[future]
                    try:
                        yield future.result()
                    except BrokenProcessPool:
                        tries[job.id] += 1
                        if tries[job.id] < attempts:
                            retry.append(job)
                        else:
                            yield _failed_row(job, f"worker process died {attempts} times running this point")
            finally:
                for future in futures:
                    future.cancel()
        pending = retry


def _dask_results(jobs, scheduler):
    from distributed import Client, as_completed

    import uuid

    client = scheduler if isinstance(scheduler, Client) else Client(scheduler)
    run_tag = uuid.uuid4().hex[:8]          # keys unique per run: a shared client may hold older ones
    try:
        futures = {client.submit(run_point, job, key=f"point-{job.id}-{run_tag}", pure=False, retries=2): job
                   for job in jobs}
        for future in as_completed(list(futures)):
            try:
                yield future.result()
            except Exception as exc:  # noqa: BLE001 - e.g. KilledWorker after the retries
                yield _failed_row(futures[future], f"{type(exc).__name__}: {exc}")
    finally:
        if not isinstance(scheduler, Client):
            client.close()


@dataclass
class StudyRun:
    ran: int
    skipped: int
    invalid: int
    rows: list
    wall_time_s: float


def run_study(study_path, out_dir, workers: int | None = None, scheduler=None, progress: bool = True,
              report: bool = True, stop_after: int | None = None) -> StudyRun:
    """Run (or resume) a study into ``out_dir``; ``scheduler``: a Dask address or Client, else local.

    ``workers`` (local): processes, default all cores; 1 runs in this process.
    ``stop_after`` stops after that many new points (as an interruption would).
    """
    import os

    start = time.perf_counter()
    study = load_study(study_path)
    if workers is not None and workers < 1:
        raise ConfigError([f"--workers = {workers}: must be >= 1"], what="study options")
    folder = OutputFolder(out_dir, keep=STUDY_FILES).claim()
    out = folder.path
    folder.add(out / "results.sqlite")
    store = Store(out / "results.sqlite")
    try:
        finished = store.finished()
        log = (lambda m: print(m, file=sys.stderr, flush=True)) if progress else (lambda m: None)
        jobs, invalid, ids = prepare(study, out, log, skip=finished)
        for row in invalid:
            log(f"{row['status']} point {row['id']}: {row['error']}")
            store.add(row)
        skipped = sum(1 for pid in ids if pid in finished)
        if skipped:
            log(f"resuming: {skipped} point(s) already in the store are skipped")
        show = StudyProgress(len(jobs), progress)
        ran = 0
        results = (_dask_results(jobs, scheduler) if scheduler is not None
                   else _local_results(jobs, workers or os.cpu_count() or 1))
        for row in results:
            store.add(row)
            show(row)
            ran += 1
            if stop_after is not None and ran >= stop_after:
                results.close()
                break
        rows = store.rows(ids)
    finally:
        store.close()
    if report:
        from .study_report import write_report

        folder.add(*write_report(study, rows, out))
    return StudyRun(ran=ran, skipped=skipped, invalid=len(invalid), rows=rows, wall_time_s=time.perf_counter() - start)
