"""Sizing studies: run (or resume) every point of a study, locally on all cores or on a Dask cluster.

Data flow: study TOML (:mod:`gnt_studies.study`) -> one scenario variant per
point (:mod:`gnt_studies.variants`; validated: an invalid point is recorded
with its key, value and rule, the rest still runs) -> FMUs built once per
*structure* (:mod:`gnt_studies.runner`) -> co-simulations in processes
(:mod:`gnt_studies.executors`: pythonfmu keeps one interpreter per process)
-> KPIs (:mod:`gnt_studies.kpis`) -> the SQLite store
(:mod:`gnt_studies.store`), one row per point as it arrives. This module
draws nothing: ``gnt-cosim sweep`` (:func:`gnt_cli.gnt_cosim.run_study`)
then writes ``points.csv``, the plots and ``report.md``
(:mod:`gnt_studies.report`, :mod:`gnt_plots.study`) and adds them to the
returned folder's manifest.

Layout of the output directory::

    results.sqlite            the store (table points: id, status, error, changes, kpis, wall_time_s)
    points.csv                every point with its factors and KPIs
    points/<id>/              the point's variant files and results.csv
    fmus/<kind>/<structure>/  the FMUs of each structure
    *.png, report.md
    manifest.json             every file of the study (a rerun replaces the report, keeps the rest)

Rerunning a study skips the points already in the store (finished or
invalid; failed ones run again); a failing point is recorded with its error
and does not stop the study.
"""
from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass

from gnt_kit.config_files import ConfigError
from gnt_kit.result_files import OutputFolder

from .executors import dask_results, local_results
from .runner import prepare, run_point
from .store import Store
from .study import Study, load_study

STUDY_FILES = ("results.sqlite", "points/", "fmus/")    # kept by a rerun (the resume data)


class StudyProgress:
    """One line on stderr per finished point: counts, elapsed time and an estimate of the rest."""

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


@dataclass
class StudyRun:
    ran: int
    skipped: int
    invalid: int
    rows: list                 # every point of the design in the store
    wall_time_s: float
    study: Study
    folder: OutputFolder       # the claimed output folder: add the report's files to its manifest


def run_study(study_path, out_dir, workers: int | None = None, scheduler=None, progress: bool = True,
              stop_after: int | None = None) -> StudyRun:
    """Run (or resume) a study into ``out_dir``; ``scheduler``: a Dask address or Client, else local.

    ``workers`` (local): processes, default all cores; 1 runs in this process.
    ``stop_after`` stops after that many new points (as an interruption would).
    """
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
        # run_point is looked up here, at call time: a test may replace this module's run_point
        results = (dask_results(jobs, scheduler, function=run_point) if scheduler is not None
                   else local_results(jobs, workers or os.cpu_count() or 1, function=run_point))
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
    return StudyRun(ran=ran, skipped=skipped, invalid=len(invalid), rows=rows,
                    wall_time_s=time.perf_counter() - start, study=study, folder=folder)
