"""Outputs of a sizing study: the table of points, plots and a Markdown report that ranks designs.

* ``points.csv``: one row per point: id, status, error, every factor, every KPI;
* ``pareto.png``: energy per km against battery energy, feasible designs
  marked and the Pareto front (lowest Wh/km for no more battery) drawn;
* ``heatmap_<kpi>.png``: Wh/km and recovered share over the first two factors;
* ``sensitivity.png``: how much each factor moves Wh/km (standardized
  regression coefficient on the feasible points: the change of Wh/km for one
  standard deviation of the factor);
* ``soc_best.png``: SOC against time of the best feasible designs;
* ``report.md``: counts, the ranking and the invalid or failed points.
"""
from __future__ import annotations

import csv
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from gnt_fmu.results import read_csv  # noqa: E402


def _factor_keys(rows) -> list[str]:
    keys = []
    for row in rows:
        keys += [k for k in row["changes"] if k not in keys]
    return keys


def _varied(rows, keys) -> list[str]:
    return [k for k in keys if len({str(r["changes"].get(k)) for r in rows}) > 1]


def one_line(text: str) -> str:
    return " ".join(part.strip() for part in (text or "").splitlines() if part.strip())


def write_table(rows, path: Path) -> Path:
    factors = _factor_keys(rows)
    kpi_names = []
    for row in rows:
        kpi_names += [k for k in row["kpis"] if k not in kpi_names]
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["id", "status", "error", *factors, *kpi_names])
        for row in rows:
            writer.writerow([row["id"], row["status"], one_line(row["error"]),
                             *[row["changes"].get(k, "") for k in factors], *[row["kpis"].get(k, "") for k in kpi_names]])
    return path


def pareto_front(xs, ys) -> list[int]:
    """Indices of the points no other point beats in both x and y (lower is better), by x."""
    order = np.argsort(xs)
    front, best = [], np.inf
    for i in order:
        if ys[i] < best:
            front.append(int(i))
            best = ys[i]
    return front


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


def _sort_key(label: str):
    try:
        return (0, float(label), label)
    except ValueError:
        return (1, 0.0, label)


def sensitivities(rows, factors, kpi="Wh_per_km") -> dict[str, float]:
    """Standardized regression coefficients of ``kpi`` on the numeric factors [kpi units per std],
    fitted on the feasible points with a finite ``kpi``."""
    ok_rows = [r for r in rows if r["kpis"].get("completed") and np.isfinite(r["kpis"].get(kpi, np.nan))]
    numeric = [f for f in factors if all(isinstance(r["changes"].get(f), (int, float)) for r in ok_rows)]
    if not numeric or len(ok_rows) < len(numeric) + 1:
        return {}
    X = np.array([[float(r["changes"][f]) for f in numeric] for r in ok_rows])
    std = X.std(axis=0)
    keep = std > 0
    if not keep.any():
        return {}
    Z = (X[:, keep] - X[:, keep].mean(axis=0)) / std[keep]
    y = np.array([r["kpis"][kpi] for r in ok_rows])
    coef, *_ = np.linalg.lstsq(np.column_stack([np.ones(len(y)), Z]), y, rcond=None)
    return dict(zip([f for f, k in zip(numeric, keep) if k], coef[1:].tolist()))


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


def write_report(study, rows, out_dir: Path, n_best: int = 5) -> list[Path]:
    """Write points.csv, the figures and report.md into ``out_dir``; returns the files written."""
    out_dir = Path(out_dir)
    write_table(rows, out_dir / "points.csv")
    ok = [r for r in rows if r["status"] == "ok" and r["kpis"]["Wh_per_km"] is not None]   # moved: has Wh/km
    factors = _varied(rows, _factor_keys(rows))
    feasible = sorted((r for r in ok if r["kpis"]["completed"]), key=lambda r: r["kpis"]["Wh_per_km"])
    figures = {}
    if ok:
        figures["pareto.png"] = plot_pareto(ok)
        sens = sensitivities(ok, factors)
        if sens:
            figures["sensitivity.png"] = plot_sensitivity(sens)
        if len(factors) >= 2 and study.design == "grid":
            for kpi in ("Wh_per_km", "regen_share"):
                figures[f"heatmap_{kpi}.png"] = plot_heatmap(ok, factors[0], factors[1], kpi,
                                                             others=len(factors) > 2)
        if feasible:
            figures["soc_best.png"] = plot_soc(feasible[:n_best], out_dir)
    for name, fig in figures.items():
        fig.savefig(out_dir / name, dpi=110)
        plt.close(fig)
    lines = [f"# Sizing study {Path(study.path).name}", "",
             f"Base scenario `{study.base}`, design `{study.design}`, {len(rows)} points: {sum(r['status'] == 'ok' for r in rows)} ran, "
             f"{len(feasible)} feasible (cycle met within {study.speed_rms_error:g} m/s RMS and the SOC window "
             f"kept), {sum(r['status'] == 'failed' for r in rows)} failed, "
             f"{sum(r['status'] == 'invalid' for r in rows)} invalid.", "",
             "## Ranking (feasible designs, lowest energy per km first)", ""]
    cols = ["Wh_per_km", "Wh_per_tkm", "regen_share", "P_batt_peak_W", "C_rate_peak", "SOC_min",
            "battery_energy_Wh"]
    lines.append("| rank | id | " + " | ".join(factors) + " | " + " | ".join(cols) + " |")
    lines.append("|" + "---|" * (2 + len(factors) + len(cols)))
    for rank, r in enumerate(feasible, 1):
        lines.append(f"| {rank} | {r['id']} | " + " | ".join(str(r['changes'].get(f, '(base)')) for f in factors) + " | "
                     + " | ".join(f"{r['kpis'][c]:.4g}" for c in cols) + " |")
    if ok:
        sens = sensitivities(ok, factors)
        if sens:
            lines += ["", "## Sensitivity of Wh/km (per standard deviation of each factor)", ""]
            lines += [f"- `{k}`: {v:+.4g} Wh/km" for k, v in sorted(sens.items(), key=lambda kv: -abs(kv[1]))]
    bad = [r for r in rows if r["status"] != "ok"]
    if bad:
        lines += ["", "## Points that did not run", ""]
        lines += [f"- {r['id']} ({r['status']}), {r['changes']}: {one_line(r['error'])}"
                  for r in bad]
    lines += ["", "Files: `points.csv`, `results.sqlite`, " + ", ".join(f"`{n}`" for n in figures) + "."]
    path = out_dir / "report.md"
    path.write_text("\n".join(lines) + "\n")
    return [out_dir / "points.csv", *(out_dir / name for name in figures), path]
