"""PNG plots of a co-simulation run (each function returns a Figure; write_plots saves them)."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .simulation import draw_vehicle, finished, shade_regeneration  # noqa: E402
from gnt_fmu.results import read_csv  # noqa: E402

from cosim.summary import shown  # noqa: E402


def plot_path(r, vehicle, route, n_snapshots=10):
    fig, ax = plt.subplots(figsize=(9, 6))
    if route:
        pts = np.asarray(route)
        ax.plot(pts[:, 0], pts[:, 1], "k--", lw=0.8, label="route")
    n = len(vehicle.segments)
    for i in range(n):
        ax.plot(r[f"gnt.x{i}"], r[f"gnt.y{i}"], lw=1, label="tractor" if i == 0 else f"trailer {i}")
    for k in np.linspace(0, len(r["time"]) - 1, n_snapshots).astype(int):
        psi = [r[f"gnt.psi{i}"][k] for i in range(n)]
        draw_vehicle(ax, vehicle, r["gnt.x0"][k], r["gnt.y0"][k], psi, alpha=0.7)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set(xlabel="x [m]", ylabel="y [m]", title="Path (vehicle drawn at equal time intervals)")
    return finished(fig, ax)


def plot_speed(r):
    fig, ax = plt.subplots(figsize=(9, 4))
    ax.plot(r["time"], r["driver.v_ref"], "k--", lw=1, label="cycle v_ref")
    ax.plot(r["time"], r["gnt.v0"], label="tractor v0")
    ax.set(xlabel="time [s]", ylabel="speed [m/s]", title="Speed against the cycle")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def plot_torques(r):
    fig, (a, b) = plt.subplots(2, 1, sharex=True, figsize=(9, 6))
    t = r["time"]
    a.plot(t, r["driver.tau_cmd_r"], ":", label="requested right")
    a.plot(t, r["powertrain.tau_r0"], label="delivered right")
    a.plot(t, r["powertrain.tau_l0"], "--", label="delivered left")
    a.plot(t, -r["powertrain.tau_brake_r0"], label="- friction brake right")
    a.set_ylabel("wheel torque [N m]")
    a.legend(fontsize=8)
    b.plot(t, r["gnt.omega_r0"], label="omega_r0")
    b.plot(t, r["gnt.omega_l0"], "--", label="omega_l0")
    b.set(xlabel="time [s]", ylabel="wheel speed [rad/s]")
    b.legend(fontsize=8)
    for ax in (a, b):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def plot_power(r):
    fig, ax = plt.subplots(figsize=(9, 4))
    t = r["time"]
    ax.plot(t, r["gnt.P_mech"], label="mechanical power at the wheels")
    ax.plot(t, r["powertrain.P_batt"], lw=0.8, label="battery power")
    shade_regeneration(ax, t, r["gnt.P_regen"])
    ax.axhline(0, color="0.5", lw=0.5)
    ax.set(xlabel="time [s]", ylabel="power [W]", title="Power, regenerative intervals shaded")
    return finished(fig, ax)


def plot_battery(r):
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(9, 7))
    for ax, key, label in zip(axes, ("V_batt", "I_batt", "SOC"), ("voltage [V]", "current [A] (+ discharge)",
                                                                    "SOC [1]")):
        ax.plot(r["time"], r[f"powertrain.{key}"])
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    fig.tight_layout()
    return fig


def plot_losses(summary):
    names = [k for k in summary if k.startswith("loss_")]
    fig, ax = plt.subplots(figsize=(7, 5))
    bottom = 0.0
    for name in names:
        ax.bar(["energy"], [summary[name]], bottom=bottom, label=name[5:-2])
        bottom += summary[name]
    ax.bar(["drawn"], [summary["E_batt_J"]], color="k", label="E_batt")
    ax.set(ylabel="energy [J]", title="Loss breakdown against the energy drawn")
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    return fig


def plot_summary(summary, scenario):
    fig = plt.figure(figsize=(8.27, 11.0))
    lines = [f"Scenario: {Path(scenario.name).name}", "",
             f"distance            {summary['distance_m']:10.2f} m",
             f"energy drawn        {summary['E_batt_J']:10.1f} J  ({summary['E_batt_J'] / 3600:.3f} Wh)",
             f"energy recovered    {summary['E_regen_batt_J']:10.1f} J",
             f"consumption         {shown(summary['Wh_per_km'], '10.2f')} Wh/km",
             f"final SOC           {summary['final_SOC']:10.4f}",
             f"energy closure      {shown(summary['energy_closure_rel_error'], '10.2e')} (relative)", "",
             "losses [J]:"]
    lines += [f"  {k[5:-2]:<18}{summary[k]:10.1f}" for k in summary if k.startswith("loss_")]
    lines += ["", "regeneration lost to limits [J]:"]
    lines += [f"  {k:<18}{v:10.3f}" for k, v in summary["E_lost_regen_limits_J"].items()]
    fig.text(0.08, 0.95, "\n".join(lines), family="monospace", va="top", fontsize=11)
    return fig


def write_plots(results_csv: Path, summary: dict, scenario, out_dir: Path) -> list[Path]:
    from gnt_driver.config import load_driver
    from gnt_fmu.config import load_vehicle

    r = read_csv(results_csv)
    vehicle = load_vehicle(scenario.vehicle)
    route = load_driver(scenario.driver).route
    figures = {"path": plot_path(r, vehicle, route), "speed": plot_speed(r), "torques_speeds": plot_torques(r),
               "power": plot_power(r), "battery": plot_battery(r), "losses": plot_losses(summary),
               "summary": plot_summary(summary, scenario)}
    paths = []
    for name, fig in figures.items():
        path = Path(out_dir) / f"{name}.png"
        fig.savefig(path, dpi=100)
        plt.close(fig)
        paths.append(path)
    return paths
