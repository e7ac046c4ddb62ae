"""Plots of a simulation result. Every function returns a matplotlib Figure
(never shows it); :func:`write_plots` saves the standard set as PNG files."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")   # library plots are files; no display needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Polygon  # noqa: E402

from gnt_fmu.kinematics import ChainGeometry, chain_points, hitch_points  # noqa: E402

COLORS = plt.rcParams["axes.prop_cycle"].by_key()["color"]


def finished(fig, ax):
    """The common end of a one-axes figure: legend, light grid, tight layout."""
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def _segment_outline(P, psi, seg):
    """Chassis rectangle of one segment: from 0.6 b behind the axle to 0.6 b ahead of the CoM."""
    t = np.array([np.cos(psi), np.sin(psi)])
    n = np.array([-t[1], t[0]])
    back, front = -0.6 * seg.b, max(seg.a, 0.0) + 0.6 * seg.b
    half = 0.7 * seg.b
    return np.array([P + back * t - half * n, P + front * t - half * n,
                     P + front * t + half * n, P + back * t + half * n])


def draw_vehicle(ax, vehicle, x: float, y: float, psi, alpha: float = 1.0, label: bool = False):
    """Draw the whole chain at pose (x, y, psi): chassis, wheels, drawbars, hitches, CoMs."""
    geometry = ChainGeometry.from_vehicle(vehicle)
    psi = np.asarray(psi, float)
    cos, sin = np.cos(psi).tolist(), np.sin(psi).tolist()
    pts = chain_points(geometry, x, y, cos, sin)
    axles = np.column_stack((pts.axle_x, pts.axle_y))
    com = np.column_stack((pts.com_x, pts.com_y))
    right = np.column_stack((pts.right_x, pts.right_y))
    left = np.column_stack((pts.left_x, pts.left_y))
    hitches = hitch_points(geometry, pts, cos, sin)
    for i, seg in enumerate(vehicle.segments):
        color = COLORS[i % len(COLORS)]
        ax.add_patch(Polygon(_segment_outline(axles[i], psi[i], seg), closed=True, fill=False,
                             edgecolor=color, alpha=alpha, lw=1.2))
        t = np.array([np.cos(psi[i]), np.sin(psi[i])])
        for wheel in (right[i], left[i]):
            ends = np.array([wheel - seg.r * t, wheel + seg.r * t])
            ax.plot(ends[:, 0], ends[:, 1], color="k", lw=3.5, alpha=alpha, solid_capstyle="butt")
        ax.plot([right[i, 0], left[i, 0]], [right[i, 1], left[i, 1]], color=color, lw=0.8, alpha=alpha)
        ax.plot(*com[i], "o", color=color, ms=3, alpha=alpha,
                label=("tractor" if i == 0 else f"trailer {i}") if label else None)
        if i > 0:
            h = hitches[i - 1]
            ax.plot([axles[i, 0], h[0]], [axles[i, 1], h[1]], color=color, lw=1.5, alpha=alpha)
            ax.plot([axles[i - 1, 0], h[0]], [axles[i - 1, 1], h[1]], color="0.4", lw=1.0, alpha=alpha)
            ax.plot(*h, "o", mfc="white", mec="k", ms=4, alpha=alpha)
    return axles


def _psi_matrix(result, n_segments):
    return np.column_stack([result[f"psi{i}"] for i in range(n_segments)])


def plot_trajectory(result, vehicle, n_snapshots: int = 8):
    """Paths of every axle midpoint, with the vehicle drawn at ``n_snapshots`` instants."""
    n = len(vehicle.segments)
    fig, ax = plt.subplots(figsize=(8, 6))
    for i in range(n):
        ax.plot(result[f"x{i}"], result[f"y{i}"], color=COLORS[i % len(COLORS)], lw=1,
                label="tractor axle" if i == 0 else f"trailer {i} axle")
    psi = _psi_matrix(result, n)
    for k in np.linspace(0, len(result.time) - 1, n_snapshots).astype(int):
        draw_vehicle(ax, vehicle, result["x0"][k], result["y0"][k], psi[k], alpha=0.35 + 0.65 * k / max(len(result.time) - 1, 1))
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("Trajectory (vehicle drawn at equal time intervals)")
    ax.legend(loc="best", fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def plot_torques_speeds(result):
    """Drive and brake torques; wheel spin rates and the tractor's speed."""
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    t = result.time
    ax1.plot(t, result["tau_r0"], label="tau_r0 (drive, right)")
    ax1.plot(t, result["tau_l0"], "--", label="tau_l0 (drive, left)")
    if np.any(result["tau_brake_r0"]) or np.any(result["tau_brake_l0"]):
        ax1.plot(t, result["tau_brake_r0"], label="tau_brake_r0")
        ax1.plot(t, result["tau_brake_l0"], "--", label="tau_brake_l0")
    ax1.set_ylabel("torque [N m]")
    ax1.legend(fontsize=8)
    ax2.plot(t, result["omega_r0"], label="omega_r0")
    ax2.plot(t, result["omega_l0"], "--", label="omega_l0")
    ax2.set_ylabel("wheel speed [rad/s]")
    ax3 = ax2.twinx()
    ax3.plot(t, result["v0"], color="k", lw=0.8, label="v0")
    ax3.set_ylabel("v0 [m/s]")
    ax2.legend(loc="upper left", fontsize=8)
    ax3.legend(loc="lower right", fontsize=8)
    ax2.set_xlabel("time [s]")
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def shade_regeneration(ax, t, regen_power, label="regeneration"):
    """Shade the time intervals where the regenerative power is positive."""
    active = np.asarray(regen_power) > 0
    if active.any():
        ax.fill_between(t, 0, 1, where=active, color="tab:green", alpha=0.15,
                        transform=ax.get_xaxis_transform(), label=label, step="mid")


def plot_power(result):
    """Wheel and total drive power (eq. 5.3-5.5), regenerative intervals shaded."""
    fig, ax = plt.subplots(figsize=(8, 4.5))
    t = result.time
    ax.plot(t, result["P_r0"], label="P_r0")
    ax.plot(t, result["P_l0"], "--", label="P_l0")
    ax.plot(t, result["P_mech"], "k", lw=1.2, label="P_mech")
    ax.plot(t, result["P_useful"], color="tab:purple", lw=0.8, label="P_useful (= dKE/dt)")
    shade_regeneration(ax, t, result["P_regen"])
    ax.axhline(0, color="0.5", lw=0.5)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("power [W]")
    ax.set_title(f"Drive power; E_mech = {result['E_mech'][-1]:.4g} J, E_regen = {result['E_regen'][-1]:.4g} J")
    return finished(fig, ax)


def plot_losses(result):
    """Stacked dissipated powers over time and the energy balance at the end."""
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.5), gridspec_kw={"width_ratios": [2, 1]})
    t = result.time
    losses = ["P_roll", "P_drag", "P_brake"]
    ax1.stackplot(t, *[result[n] for n in losses], labels=losses, alpha=0.8)
    ax1.plot(t, result["P_grav"], "k--", lw=0.8, label="P_grav (against gravity)")
    ax1.set_xlabel("time [s]")
    ax1.set_ylabel("power [W]")
    ax1.legend(fontsize=8)
    ax1.grid(alpha=0.3)
    names = ["E_mech", "E_roll", "E_drag", "E_brake", "E_grav", "dKE"]
    values = [result["E_mech"][-1], result["E_roll"][-1], result["E_drag"][-1], result["E_brake"][-1],
              result["E_grav"][-1], result["KE"][-1] - result["KE"][0]]
    ax2.bar(names, values, color=["k", *COLORS[:3], "0.5", "tab:purple"])
    ax2.set_ylabel("energy [J]")
    ax2.set_title("work in = losses + dPE + dKE", fontsize=9)
    ax2.tick_params(axis="x", rotation=45)
    ax2.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    return fig


def write_plots(result, vehicle, stem: str | Path) -> list[Path]:
    """Save the standard plots as ``<stem>_<name>.png``; returns the paths."""
    stem = Path(stem)
    figures = {
        "trajectory": plot_trajectory(result, vehicle),
        "torques_speeds": plot_torques_speeds(result),
        "power": plot_power(result),
        "losses": plot_losses(result),
    }
    paths = []
    for name, fig in figures.items():
        path = stem.with_name(f"{stem.name}_{name}.png")
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)
    return paths
