"""Shared by the chapter-6 scripts: run a scenario (or a variant of it) as a co-simulation, read its results."""
from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
HERE = Path(__file__).resolve().parent

import matplotlib  # noqa: E402

matplotlib.use("Agg")

from gnt_cli.gnt_cosim import run_scenario  # noqa: E402
from cosim.scenario import load_scenario  # noqa: E402
from gnt_studies.variants import write_variant  # noqa: E402
from gnt_fmu.results import read_csv  # noqa: E402


def run_case(scenario_name: str, out_dir: Path, changes: dict | None = None, plots: bool = True):
    """Co-simulate ``HERE/scenario_name`` (with ``changes``, see cosim.variants) into ``out_dir``.

    Returns (results columns as arrays, summary dict); the co-simulation's own
    files (results.csv, summary.json, the standard plots of ``gnt-cosim run``)
    go to ``out_dir/cosim``, a variant's files to ``out_dir/scenario``.
    """
    path = HERE / scenario_name
    if changes:
        path = write_variant(path, changes, out_dir / "scenario")
    run = run_scenario(load_scenario(path), out_dir / "cosim", progress=False, plots=plots)
    if not run.result.completed:
        raise SystemExit(f"{scenario_name}: {run.result.message}")
    return read_csv(run.results_csv), run.summary


def output_dir(argv=None, default: str = "out") -> Path:
    import argparse

    parser = argparse.ArgumentParser()
    parser.add_argument("-o", "--output", default=str(ROOT / default), help="output directory")
    return Path(parser.parse_args(argv).output)


def save(fig, path: Path) -> None:
    """Lay out, write the PNG and say where."""
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    print(f"wrote {path.parent}")
