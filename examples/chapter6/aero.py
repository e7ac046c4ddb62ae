"""Section 6.4: G2T with aerodynamic drag (rho 1 kg/m3, Cd 1.0, A 0.5 m2 per body), 1 N m for 5 s.

Run: python examples/chapter6/aero.py [-o out/chapter6/aero]
Prints the drag force at 5 s (text: about 2.8 N); writes aero.png (total against useful power, drag shaded).
"""
import matplotlib.pyplot as plt

from common import output_dir, run_case, save


def main():
    out = output_dir(default="out/chapter6/aero")
    r, s = run_case("aero.toml", out)
    t, v = r["time"], r["gnt.v0"]
    drag = r["gnt.P_drag"][-1] / v[-1]
    print("section 6.4: G2T, 1 N m per wheel, 5 s from rest, rho 1 kg/m3, Cd 1, A 0.5 m2 per body")
    print(f"  v0(5 s) = {v[-1]:.3f} m/s, drag force {drag:.3f} N (3 x 0.5 x 1 x 1 x 0.5 v^2 = {0.75 * v[-1] ** 2:.3f} N;"
          f" text: about 2.8 N), drag work {s['loss_drag_J']:.2f} J of {s['wheel_work_vehicle_J']:.2f} J at the wheels")
    fig, ax = plt.subplots(figsize=(9, 4))
    ax.plot(t, r["gnt.P_mech"], label="total wheel power")
    ax.plot(t, r["gnt.P_mech"] - r["gnt.P_drag"], label="useful power (minus drag)")
    ax.fill_between(t, r["gnt.P_mech"] - r["gnt.P_drag"], r["gnt.P_mech"], color="red", alpha=0.25,
                    label="aerodynamic loss")
    ax.set(xlabel="time [s]", ylabel="power [W]", title="Section 6.4: G2T, aerodynamic drag")
    ax.grid(alpha=0.3)
    ax.legend()
    save(fig, out / "aero.png")


if __name__ == "__main__":
    main()
