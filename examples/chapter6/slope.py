"""Section 6.3: 1 N m on both wheels for 10 s on tan(1 deg) up and down, and flat, G1T / G2T / G3T.

Run: python examples/chapter6/slope.py [-o out/chapter6/slope]
Prints displacements, the gravity force and the traction force; writes slope.png.
"""
import math

import matplotlib.pyplot as plt

from common import output_dir, run_case, save

SLOPE = math.tan(math.radians(1.0))
WEIGHT = (16.0 + 2 * 0.5) * 9.81                     # one Table 6.1 segment [N]


def main():
    out = output_dir(default="out/chapter6/slope")
    fig, axes = plt.subplots(1, 3, figsize=(14, 4), sharey=True)
    print("section 6.3: 1 N m on both wheels, 10 s; traction force 2 x 1 N m / 0.095 m = 21.05 N")
    print(f"  {'config':6} {'gravity [N]':>11} {'x up [m]':>9} {'x flat [m]':>10} {'x down [m]':>10} "
          f"{'E_grav up [J]':>13} {'E_grav down [J]':>15}")
    for ax, n in zip(axes, (1, 2, 3)):
        x_end, e_grav = {}, {}
        for name, sign in (("up", 1), ("flat", 0), ("down", -1)):
            changes = {"files.vehicle": f"G{n}T", "vehicle.terrain.slope": [sign * SLOPE, 0.0]}
            r, _ = run_case("slope.toml", out / f"G{n}T_{name}", changes, plots=False)
            x_end[name], e_grav[name] = r["gnt.x0"][-1], r["gnt.E_grav"][-1]
            ax.plot(r["time"], r["gnt.x0"], label=name)
        print(f"  G{n}T   {(n + 1) * WEIGHT * SLOPE:11.3f} {x_end['up']:9.3f} {x_end['flat']:10.3f} "
              f"{x_end['down']:10.3f} {e_grav['up']:13.3f} {e_grav['down']:15.3f}")
        ax.set(xlabel="time [s]", title=f"G{n}T")
        ax.grid(alpha=0.3)
        ax.legend()
    axes[0].set_ylabel("displacement x0 [m]")
    fig.suptitle("Section 6.3: 1 N m per wheel on tan(1 deg) uphill, flat and downhill")
    save(fig, out / "slope.png")


if __name__ == "__main__":
    main()
