"""PNG figures of a sizing study (each plot function returns a Figure; write_plots saves them).

* ``pareto.png``: energy per km against battery energy, feasible designs
  marked and the Pareto front (lowest Wh/km for no more battery) drawn;
* ``heatmap_<kpi>.png``: Wh/km and recovered share over the first two factors
  (grid designs varying two factors or more);
* ``sensitivity.png``: how much each factor moves Wh/km (standardized
  regression coefficient on the feasible points: the change of Wh/km for one
  standard deviation of the factor);
* ``soc_best.png``: SOC against time of the best feasible designs.

The data (which points ran, are feasible, the sensitivities, the Pareto front)
come from :mod:`gnt_studies.report`, which writes ``points.csv`` and ``report.md``.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from gnt_fmu.results import read_csv  # noqa: E402
from gnt_studies.report import pareto_front, ranking  # noqa: E402


def plot_pareto(ok_rows):
    fig, ax = plt.subplots(figsize=(7, 5))
    x = np.array([r["kpis"]["battery_energy_Wh"] for r in ok_rows])
    y = np.array([r["kpis"]["Wh_per_km"] for r in ok_rows])
    feasible = np.array([r["kpis"]["completed"] for r in ok_rows], dtype=bool)
    ax.scatter(x[~feasible], y[~feasible], marker="x", color="tab:red", label="infeasible")
    ax.scatter(x[feasible], y[feasible], color="tab:green", label="feasible")
    if feasible.any():
        idx = np.flatnonzero(feasible)
        front = idx[pareto_front(x[idx], y[idx])]
        ax.plot(x[front], y[front], "k--", lw=1, label="Pareto front (feasible)")
    ax.set(xlabel="battery energy [Wh]", ylabel="energy drawn [Wh/km]", title="Energy per km against battery size")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    return fig


def _label(value) -> str:
    return f"{value:g}" if isinstance(value, (int, float)) and not isinstance(value, bool) else str(value)


def _sort_key(label: str):
    try:
        return (0, float(label), label)
    except ValueError:
        return (1, 0.0, label)


def plot_heatmap(ok_rows, fx, fy, kpi, others: bool = False):
    """``kpi`` over factors fx and fy; with more factors varied, each cell is the mean over the others."""
    key = lambda v: _label(v)                      # noqa: E731 - values may be strings or lists
    xs = sorted({key(r["changes"].get(fx)) for r in ok_rows}, key=_sort_key)
    ys = sorted({key(r["changes"].get(fy)) for r in ok_rows}, key=_sort_key)
    cells = {}
    for r in ok_rows:
        cells.setdefault((ys.index(key(r["changes"].get(fy))), xs.index(key(r["changes"].get(fx)))), []).append(
            r["kpis"][kpi])
    grid = np.full((len(ys), len(xs)), np.nan)
    for (i, j), values in cells.items():
        grid[i, j] = float(np.mean(values))
    fig, ax = plt.subplots(figsize=(7, 5))
    image = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis")
    ax.set_xticks(range(len(xs)), xs)
    ax.set_yticks(range(len(ys)), ys)
    for (i, j), value in np.ndenumerate(grid):
        if np.isfinite(value):
            ax.text(j, i, f"{value:.3g}", ha="center", va="center", color="w", fontsize=8)
    fig.colorbar(image, ax=ax, label=kpi + (" (mean over the other factors)" if others else ""))
    ax.set(xlabel=fx, ylabel=fy, title=f"{kpi} over {fx} and {fy}")
    fig.tight_layout()
    return fig


def plot_sensitivity(sens):
    fig, ax = plt.subplots(figsize=(7, 0.6 * len(sens) + 2))
    names = sorted(sens, key=lambda k: abs(sens[k]))
    ax.barh(names, [sens[n] for n in names], color=["tab:red" if sens[n] > 0 else "tab:blue" for n in names])
    ax.set(xlabel="change of Wh/km per standard deviation of the factor", title="Sensitivity of energy per km")
    ax.grid(alpha=0.3, axis="x")
    fig.tight_layout()
    return fig


def plot_soc(best_rows, out_dir: Path):
    fig, ax = plt.subplots(figsize=(8, 4))
    for rank, row in enumerate(best_rows, 1):
        path = out_dir / "points" / row["id"] / "results.csv"
        try:
            r = read_csv(path)
        except (OSError, StopIteration, ValueError):
            continue                                   # no results kept for this point
        ax.plot(r["time"], r["powertrain.SOC"], label=f"#{rank} {row['id']} ({row['kpis']['Wh_per_km']:.2f} Wh/km)")
    ax.set(xlabel="time [s]", ylabel="SOC [1]", title="State of charge of the best feasible designs")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def study_figures(study, rows, out_dir: Path, n_best: int = 5) -> dict:
    """File name -> Figure of every figure the study's rows allow (none when no point ran)."""
    ranked = ranking(rows)
    ok, factors = ranked.ok, ranked.factors
    figures = {}
    if ok:
        figures["pareto.png"] = plot_pareto(ok)
        if ranked.sensitivity:
            figures["sensitivity.png"] = plot_sensitivity(ranked.sensitivity)
        if len(factors) >= 2 and study.design == "grid":
            for kpi in ("Wh_per_km", "regen_share"):
                figures[f"heatmap_{kpi}.png"] = plot_heatmap(ok, factors[0], factors[1], kpi,
                                                             others=len(factors) > 2)
        if ranked.feasible:
            figures["soc_best.png"] = plot_soc(ranked.feasible[:n_best], Path(out_dir))
    return figures


def write_plots(study, rows, out_dir: Path, n_best: int = 5) -> list[Path]:
    """Draw and save the study's figures into ``out_dir``; returns the files written, in report order."""
    out_dir = Path(out_dir)
    paths = []
    for name, fig in study_figures(study, rows, out_dir, n_best).items():
        fig.savefig(out_dir / name, dpi=110)
        plt.close(fig)
        paths.append(out_dir / name)
    return paths
