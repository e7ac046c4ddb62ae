"""Section 6.3.2: G2T downhill at tan(1 deg), braking at -2 m/s2 to a stop, regeneration at 30 %.

Run: python examples/chapter6/downhill_braking.py [-o out/chapter6/downhill_braking]
Prints the stopping distance and the energies; writes downhill_braking.png (wheel power, regeneration shaded).
"""
import matplotlib.pyplot as plt
import numpy as np

from common import output_dir, run_case, save


def main():
    out = output_dir(default="out/chapter6/downhill_braking")
    r, s = run_case("downhill_braking.toml", out)
    t = r["time"]
    stop = int(np.argmax(r["gnt.v0"] < 1e-3)) if np.any(r["gnt.v0"] < 1e-3) else len(t) - 1
    braking = -s["wheel_work_vehicle_J"]
    print("section 6.3.2: G2T, downhill tan(1 deg), -2 m/s2 from 6.164 m/s")
    print(f"  stopped after {r['gnt.x0'][stop]:.3f} m at t = {t[stop]:.2f} s (text: about 9.5 m)")
    print(f"  kinetic energy released {-s['delta_KE_J']:.1f} J, potential {-s['delta_PE_J']:.1f} J, "
          f"braking work at the wheels {braking:.1f} J")
    print(f"  recovered into the battery {s['E_regen_batt_J']:.1f} J = {s['E_regen_batt_J'] / braking:.3f} of it "
          f"(eta_regen 0.30); friction brake {s['loss_brake_J']:.3f} J; closure {s['energy_closure_rel_error']:.1e}")
    fig, ax = plt.subplots(figsize=(9, 4))
    ax.plot(t, r["gnt.P_r0"], label="right wheel P = tau omega")
    ax.plot(t, r["gnt.P_l0"], "--", label="left wheel")
    ax.plot(t, -r["powertrain.P_batt"], label="power into the battery")
    ax.fill_between(t, 0, r["gnt.P_mech"], where=r["gnt.P_mech"] < 0, color="green", alpha=0.2,
                    label="regeneration")
    ax.set(xlabel="time [s]", ylabel="power [W]", title="Section 6.3.2: downhill braking, G2T")
    ax.grid(alpha=0.3)
    ax.legend()
    save(fig, out / "downhill_braking.png")


if __name__ == "__main__":
    main()
