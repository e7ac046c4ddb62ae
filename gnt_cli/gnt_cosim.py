"""``gnt-cosim``: run a co-simulation scenario.

Usage (these forms are a contract)::

    gnt-cosim run [SCENARIO.toml] -o DIR      # without a scenario: the default scenario
    gnt-cosim run [SCENARIO.toml] -o DIR --backend python    # the pythonfmu FMUs instead of the native ones
    gnt-cosim sweep STUDY.toml -o DIR [--scheduler ADDRESS] [--workers N]

Writes ``DIR/results.csv`` (every output of every FMU as ``fmu.output`` columns,
written as it goes), ``DIR/summary.json``, PNG plots, ``DIR/fmus/``, for a route from a GPS track also
``DIR/segments.csv``, ``DIR/route_map.png`` and ``DIR/route/`` (the derived driver and vehicle files),
``DIR/system.ssp`` (SSP 1.0: the FMUs and their connections) and
``DIR/manifest.json`` (the files of the run: a rerun into DIR replaces exactly
those; a DIR holding other files is refused). Exit status of ``run``: 0 done,
2 bad scenario, option or output folder (before anything runs), 3 an FMU
failed (results up to then are kept). Of ``sweep``: 0 at least one point ran,
2 bad study, option or output folder, 3 no point of the study succeeded.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path


def run_scenario(scenario, out_dir, step: float | None = None, coupling: str | None = None,
                 iterations: int | None = None, progress: bool = True, plots: bool = True, fmus: dict | None = None,
                 backend: str | None = None):
    """:func:`cosim.run.run_scenario` (same arguments, same errors), then, when the run completed and
    ``plots``, the standard PNGs in ``out_dir``, added to its manifest; returns the ScenarioRun."""
    from cosim.run import run_scenario as run_only

    run = run_only(scenario, out_dir, step=step, coupling=coupling, iterations=iterations, progress=progress,
                   fmus=fmus, backend=backend)
    if plots and run.result.completed:       # a stopped run has no summary to plot
        from gnt_plots.cosim import write_plots

        run.folder.add(*write_plots(run.results_csv, run.summary, run.scenario, run.out_dir))
        if run.plan is not None:
            from gnt_plots.route import write_route_map

            run.folder.add(write_route_map(run.plan, run.results_csv, run.out_dir))
    return run


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="gnt-cosim", description="Co-simulation of driver, powertrain and GNT.",
                                     epilog="Example: gnt-cosim run -o out/default")
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run a scenario")
    run.add_argument("scenario", nargs="?", default=None, help="scenario TOML (default: the default scenario)")
    run.add_argument("-o", "--output", required=True, metavar="DIR")
    run.add_argument("--step", type=float, default=None, metavar="SECONDS",
                     help="communication step [s] (overrides the scenario; must divide the end time)")
    run.add_argument("--t-end", type=float, default=None, metavar="SECONDS", help="end time [s] (overrides the scenario)")
    run.add_argument("--coupling", choices=("gauss-seidel", "jacobi"), default=None)
    run.add_argument("--iterations", type=int, default=None, help="iterate each step with state rollback (>= 0)")
    run.add_argument("--backend", choices=("native", "python"), default=None,
                     help="how the FMUs are built: native (C binaries, the default) or python (pythonfmu)")
    run.add_argument("--no-plots", action="store_true")
    run.add_argument("--quiet", action="store_true")
    sweep = sub.add_parser("sweep", help="run (or resume) a sizing study")
    sweep.add_argument("study", help="study TOML")
    sweep.add_argument("-o", "--output", required=True, metavar="DIR")
    sweep.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="Dask scheduler address (tcp://host:8786); default: local processes")
    sweep.add_argument("--workers", type=int, default=None, help="local worker processes (default: all cores)")
    sweep.add_argument("--quiet", action="store_true")
    args = parser.parse_args(argv)
    from gnt_kit.result_files import ResultFileError
    from gnt_kit.config_files import ConfigError

    if args.command == "sweep":
        return _sweep(args)

    from cosim.scenario import load_scenario, with_overrides
    from cosim.summary import shown

    try:
        scenario = with_overrides(load_scenario(args.scenario), t_end=args.t_end, step=args.step,
                                  coupling=args.coupling, iterations=args.iterations)
        run = run_scenario(scenario, args.output, progress=not args.quiet, plots=not args.no_plots,
                           backend=args.backend)
    except (ConfigError, ResultFileError, RuntimeError) as exc:
        print(f"gnt-cosim: error: {exc}", file=sys.stderr)
        return 2
    out, result, summary = Path(args.output), run.result, run.summary
    if not result.completed:
        print(f"gnt-cosim: stopped: {result.message}\n(results up to t = {result.t_end:.6g} s are in "
              f"{out / 'results.csv'})", file=sys.stderr)
        return 3
    if not args.quiet:
        print(f"distance {summary['distance_m']:.1f} m, E_batt {summary['E_batt_J']:.0f} J, "
              f"E_regen_batt {summary['E_regen_batt_J']:.0f} J, {shown(summary['Wh_per_km'], '.2f')} Wh/km, "
              f"energy closure {shown(summary['energy_closure_rel_error'], '.2e')}; wrote {out}", file=sys.stderr)
        if "route" in summary:
            from cosim.route_report import route_lines

            print("\n".join(route_lines(summary)), file=sys.stderr)
    for warning in summary["warnings"]:             # also when quiet: the numbers above are in doubt
        print(f"gnt-cosim: warning: {warning}", file=sys.stderr)
    return 0


def run_study(study_path, out_dir, workers: int | None = None, scheduler=None, progress: bool = True,
              report: bool = True, stop_after: int | None = None):
    """:func:`gnt_studies.sweep.run_study`, then (``report``) ``points.csv``, the PNGs and ``report.md``
    in ``out_dir``, added to its manifest; returns the :class:`gnt_studies.sweep.StudyRun`."""
    import time

    from gnt_studies import sweep

    start = time.perf_counter()
    run = sweep.run_study(study_path, out_dir, workers=workers, scheduler=scheduler, progress=progress,
                          stop_after=stop_after)
    if report:
        from gnt_plots.study import write_plots
        from gnt_studies.report import write_report

        out = run.folder.path
        figures = write_plots(run.study, run.rows, out)
        run.folder.add(*write_report(run.study, run.rows, out, figures=[p.name for p in figures]), *figures)
        run.wall_time_s = time.perf_counter() - start
    return run


def _sweep(args) -> int:
    from gnt_kit.result_files import ResultFileError
    from gnt_kit.config_files import ConfigError

    try:
        run = run_study(args.study, args.output, workers=args.workers, scheduler=args.scheduler,
                        progress=not args.quiet)
    except (ConfigError, ResultFileError) as exc:
        print(f"gnt-cosim: error: {exc}", file=sys.stderr)
        return 2
    ok = sum(r["status"] == "ok" for r in run.rows)
    print(f"study: {len(run.rows)} points in the store ({ok} ok), {run.ran} run now, {run.skipped} skipped "
          f"(done before), {run.invalid} invalid; {run.wall_time_s:.0f} s; wrote {args.output}", file=sys.stderr)
    _warn_of_closures(run.rows)
    if ok == 0:
        print("gnt-cosim: error: no point of the study succeeded (see report.md for each point's error)",
              file=sys.stderr)
        return 3
    return 0


def _warn_of_closures(rows) -> None:
    """One line naming the points whose energy closure is beyond cosim.summary.CLOSURE_WARNING."""
    from cosim.summary import CLOSURE_WARNING, closure_in_doubt

    doubtful = [r["id"] for r in rows
                if r["status"] == "ok" and closure_in_doubt(r["kpis"].get("energy_closure_rel_error"))]
    if doubtful:
        print(f"gnt-cosim: warning: {len(doubtful)} points with an energy closure beyond {CLOSURE_WARNING:g} "
              f"(the step does not resolve their powertrain-vehicle coupling; their KPIs are in doubt; "
              f"points.csv, energy_closure_rel_error): {', '.join(map(str, doubtful))}", file=sys.stderr)


if __name__ == "__main__":
    sys.exit(main())
