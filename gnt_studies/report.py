"""Outputs of a sizing study that are not drawn: the table of points, the ranking and a Markdown report.

* ``points.csv``: one row per point: id, status, error, every factor, every KPI;
* ``report.md``: counts, the ranking of the feasible designs (lowest Wh/km
  first), the sensitivity of Wh/km to each factor (standardized regression
  coefficient on the feasible points: the change of Wh/km for one standard
  deviation of the factor), the invalid or failed points, and the names of
  the figures written beside it.

The figures (``pareto.png``, ``heatmap_<kpi>.png``, ``sensitivity.png``,
``soc_best.png``) are drawn by :mod:`gnt_plots.study` from the same
:func:`ranking`; ``gnt-cosim sweep`` writes both.
"""
from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np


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


@dataclass
class Ranking:
    """What the report and the figures are drawn from."""

    ok: list            # points that ran and moved (they have a Wh/km)
    factors: list       # the factors the design varies
    feasible: list      # ok points that met the cycle and kept the SOC window, lowest Wh/km first
    sensitivity: dict   # factor -> change of Wh/km per standard deviation (empty: not enough points)


def ranking(rows) -> Ranking:
    ok = [r for r in rows if r["status"] == "ok" and r["kpis"]["Wh_per_km"] is not None]   # moved: has Wh/km
    factors = _varied(rows, _factor_keys(rows))
    feasible = sorted((r for r in ok if r["kpis"]["completed"]), key=lambda r: r["kpis"]["Wh_per_km"])
    return Ranking(ok=ok, factors=factors, feasible=feasible, sensitivity=sensitivities(ok, factors) if ok else {})


def write_report(study, rows, out_dir: Path, figures=()) -> list[Path]:
    """Write points.csv and report.md into ``out_dir``; ``figures``: the names of the figures written
    beside them (listed in the report). Returns the files written."""
    out_dir = Path(out_dir)
    write_table(rows, out_dir / "points.csv")
    ranked = ranking(rows)
    factors, feasible, sens = ranked.factors, ranked.feasible, ranked.sensitivity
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
    return [out_dir / "points.csv", path]
