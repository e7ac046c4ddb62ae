"""Draw the vehicle geometry and sign conventions (docs/geometry.png, used by the README).

Run:  python examples/geometry_figure.py [-o docs/geometry.png]
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import matplotlib.pyplot as plt  # noqa: E402

from gnt_fmu.config import vehicle_from_dict  # noqa: E402
from gnt_fmu.kinematics import ChainGeometry, chain_points, hitch_points  # noqa: E402
from gnt_plots.simulation import draw_vehicle  # noqa: E402


def geometry_vehicle():
    seg = dict(a=0.12, b=0.24, L=0.55, Lh=0.20, m=16.0, I=0.5, r=0.095, m_w=0.5, I_w=0.0023)
    return vehicle_from_dict({"segment": [dict(seg, L=0.0, Lh=0.0), seg, dict(seg, Lh=0.0)],
                              "initial": {"psi": [0.5, 0.15, -0.15]}})


def arrow(ax, start, vec, text, color="k", offset=(0.0, 0.0)):
    ax.annotate("", xy=start + vec, xytext=start, arrowprops=dict(arrowstyle="->", color=color, lw=1.3))
    ax.text(*(start + vec + np.asarray(offset)), text, color=color, fontsize=10)


def dimension(ax, p, q, text, normal, color="tab:red"):
    p, q, normal = map(np.asarray, (p, q, normal))
    a, b = p + normal, q + normal
    ax.annotate("", xy=b, xytext=a, arrowprops=dict(arrowstyle="<->", color=color, lw=0.9))
    ax.plot([p[0], a[0]], [p[1], a[1]], color=color, lw=0.4)
    ax.plot([q[0], b[0]], [q[1], b[1]], color=color, lw=0.4)
    ax.text(*((a + b) / 2 + 0.6 * normal), text, color=color, fontsize=10, ha="center", va="center")


def draw(path: Path) -> Path:
    vehicle = geometry_vehicle()
    psi = np.array(vehicle.initial.psi)
    geometry = ChainGeometry.from_vehicle(vehicle)
    cos, sin = np.cos(psi).tolist(), np.sin(psi).tolist()
    pts = chain_points(geometry, 0.0, 0.0, cos, sin)
    hitches = hitch_points(geometry, pts, cos, sin)
    fig, ax = plt.subplots(figsize=(10, 6.5))
    draw_vehicle(ax, vehicle, 0.0, 0.0, psi)
    P = np.column_stack((pts.axle_x, pts.axle_y))
    t = np.column_stack((cos, sin))
    n = np.column_stack((-t[:, 1], t[:, 0]))
    arrow(ax, P[0], 0.32 * t[0], r"$t_0$ (forward)", color="tab:blue", offset=(0.01, -0.02))
    arrow(ax, P[0], 0.32 * n[0], r"$n_0$ (left)", color="tab:blue", offset=(-0.12, 0.02))
    ax.plot(*P.T, "k+", ms=10)
    for i in range(3):
        ax.text(*(P[i] + np.array([0.03, -0.09])), f"$P_{i}$", fontsize=11)
    ax.text(pts.right_x[0] + 0.03, pts.right_y[0] - 0.08, "right wheel\n$P_0 - b_0 n_0$", fontsize=8)
    ax.text(pts.left_x[0] - 0.33, pts.left_y[0] - 0.02, "left wheel\n$P_0 + b_0 n_0$", fontsize=8)
    ax.text(pts.com_x[0] + 0.02, pts.com_y[0] - 0.05, "CoM\n$P_0 + a_0 t_0$", fontsize=8)
    dimension(ax, P[0], P[0] + 0.12 * t[0], "$a_0$", 0.12 * n[0] * -1)
    dimension(ax, P[0], np.array([pts.right_x[0], pts.right_y[0]]), "$b_0$", 0.1 * t[0] * -1 - 0.0)
    dimension(ax, P[0], hitches[0], r"$L_{h1}$", -0.12 * n[0])
    dimension(ax, hitches[0], P[1], "$L_1$", -0.12 * n[1])
    dimension(ax, hitches[1], P[2], r"$L_2$ ($L_{h2} = 0$: on-axle)", -0.14 * n[2])
    # heading and joint angle
    ax.plot([P[1, 0], P[1, 0] + 0.5], [P[1, 1], P[1, 1]], "k:", lw=0.8)
    ax.annotate("", xy=P[1] + 0.4 * t[1], xytext=P[1] + np.array([0.4, 0.0]),
                arrowprops=dict(arrowstyle="->", connectionstyle="arc3,rad=0.3", lw=0.9))
    ax.text(*(P[1] + np.array([0.42, 0.02])), r"$\psi_1$", fontsize=11)
    ext = hitches[0] + 0.45 * t[1]
    ax.plot([hitches[0, 0], ext[0]], [hitches[0, 1], ext[1]], "k:", lw=0.8)
    ax.annotate("", xy=hitches[0] + 0.3 * t[0], xytext=hitches[0] + 0.3 * t[1],
                arrowprops=dict(arrowstyle="->", connectionstyle="arc3,rad=0.3", lw=0.9))
    ax.text(*(hitches[0] + 0.3 * t[0] + np.array([-0.12, 0.05])), r"$\beta_1 = \psi_0 - \psi_1$", fontsize=10)
    ax.text(0.02, 0.02,
            "Angles counter-clockwise from x. Positive drive torque and wheel speed move the vehicle forward.\n"
            "P_i = P_{i-1} - Lh_i t_{i-1} - L_i t_i;  Lh > 0 hitch behind the axle, 0 on it, < 0 ahead of it.\n"
            "P_* are powers into the wheels: > 0 motoring, < 0 regenerating. Losses are >= 0.",
            transform=ax.transAxes, fontsize=8, va="bottom",
            bbox=dict(facecolor="white", edgecolor="0.7", alpha=0.9))
    ax.set_aspect("equal")
    ax.set_xlim(min(pts.axle_x) - 0.35, max(pts.axle_x) + 0.55)
    ax.set_ylim(min(pts.axle_y) - 0.45, max(pts.axle_y) + 0.5)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("GNT geometry and sign conventions (tractor + 2 trailers: off-axle, then on-axle hitch)")
    ax.grid(alpha=0.25)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("-o", "--output", default=str(Path(__file__).resolve().parents[1] / "docs" / "geometry.png"))
    print(draw(Path(parser.parse_args().output)))
