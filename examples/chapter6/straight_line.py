"""Section 6.2: straight line, 0.1 N m on both wheels for 25 s, G1T / G2T / G3T, as co-simulations.

Run: python examples/chapter6/straight_line.py [-o out/chapter6/straight_line]
Writes each configuration's results and plots, and straight_line.png (speed, displacement, wheel power).
"""
import matplotlib.pyplot as plt

from common import output_dir, run_case, save

R, MV = 0.095, 16.0 + 2 * 0.5 + 2 * 0.0023 / 0.095 ** 2     # forward inertia of one segment [kg]


def main():
    out = output_dir(default="out/chapter6/straight_line")
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    print("section 6.2: 0.1 N m on both wheels, 25 s, flat, pure rolling")
    print(f"  {'config':6} {'v(25 s) [m/s]':>13} {'closed form':>11} {'x(25 s) [m]':>11} {'P_wheel(25 s) [W]':>17} "
          f"{'|w_r - w_l| max':>15}")
    for n in (1, 2, 3):
        r, summary = run_case("straight_line.toml", out / f"G{n}T", {"files.vehicle": f"G{n}T"})
        t = r["time"]
        v_exact = (2 * 0.1 / R) * t[-1] / ((n + 1) * MV)
        diff = abs(r["gnt.omega_r0"] - r["gnt.omega_l0"]).max()
        print(f"  G{n}T   {r['gnt.v0'][-1]:13.5f} {v_exact:11.5f} {r['gnt.x0'][-1]:11.3f} "
              f"{r['gnt.P_mech'][-1]:17.4f} {diff:15.2e}")
        axes[0].plot(t, r["gnt.v0"], label=f"G{n}T")
        axes[1].plot(t, r["gnt.x0"], label=f"G{n}T")
        axes[2].plot(t, r["gnt.P_r0"], label=f"G{n}T right")
        axes[2].plot(t, r["gnt.P_l0"], "--", label=f"G{n}T left")
    for ax, label in zip(axes, ("tractor speed v0 [m/s]", "displacement x0 [m]", "wheel power P [W]")):
        ax.set(xlabel="time [s]", ylabel=label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Section 6.2: 0.1 N m per wheel; speed grows linearly (no steady state without resistance)")
    save(fig, out / "straight_line.png")


if __name__ == "__main__":
    main()
