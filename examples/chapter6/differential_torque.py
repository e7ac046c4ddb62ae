"""Section 6.2.4 (b): G3T with 0.10 N m right and 0.11 N m left for 25 s, against 0.1 / 0.1 N m.

Run: python examples/chapter6/differential_torque.py [-o out/chapter6/differential_torque]
Prints the trajectory deviation and the displacement difference; writes differential_torque.png.
With pure rolling the extra left torque turns the chain to the right. The
text's comparison with LuGre friction is run too: the same case with
friction_model = "lugre" on the dissertation's Table 6.2 surface.
"""
import math

import matplotlib.pyplot as plt
import numpy as np

from common import output_dir, run_case, save


def main():
    out = output_dir(default="out/chapter6/differential_torque")
    diff, _ = run_case("differential_torque.toml", out / "differential")
    straight, _ = run_case("differential_torque.toml", out / "symmetric", {"files.driver": "torque_0.1Nm.toml"})
    lugre, _ = run_case("differential_torque.toml", out / "lugre",
                        {"vehicle.model.friction_model": "lugre", "vehicle.terrain.surface": "dissertation_table_6_2"})

    def path_length(r):
        return float(np.sum(np.hypot(np.diff(r["gnt.x0"]), np.diff(r["gnt.y0"]))))

    lateral = diff["gnt.y0"][-1]
    heading = math.degrees(diff["gnt.psi0"][-1])
    print("section 6.2.4 (b): G3T, 0.10 N m right / 0.11 N m left, 25 s, pure rolling")
    print(f"  lateral deviation y0(25 s) = {lateral:.3f} m, heading psi0(25 s) = {heading:.2f} deg, "
          f"articulation beta1..3 = " + ", ".join(f"{math.degrees(diff[f'gnt.beta{i}'][-1]):.2f}" for i in (1, 2, 3))
          + " deg")
    print(f"  path length {path_length(diff):.3f} m against {path_length(straight):.3f} m with 0.1 / 0.1 N m "
          f"(x0: {diff['gnt.x0'][-1]:.3f} m against {straight['gnt.x0'][-1]:.3f} m)")
    deviation = np.hypot(lugre["gnt.x0"] - diff["gnt.x0"], lugre["gnt.y0"] - diff["gnt.y0"]).max()
    print(f"  with LuGre (Table 6.2): largest deviation from the pure-rolling path {deviation:.2e} m, path "
          f"length {path_length(lugre):.6f} m against {path_length(diff):.6f} m, largest |slip ratio| of a "
          f"tractor wheel above 0.05 m/s {np.abs(lugre['gnt.slip_r0'][lugre['gnt.v0'] > 0.05]).max():.1e}")
    fig, ax = plt.subplots(figsize=(9, 5))
    for r, label in ((straight, "0.10 / 0.10 N m"), (diff, "0.10 / 0.11 N m")):
        for i in range(4):
            ax.plot(r[f"gnt.x{i}"], r[f"gnt.y{i}"], lw=1.5 if i == 0 else 0.8,
                    label=f"{label}: " + ("tractor" if i == 0 else f"trailer {i}"))
    ax.set(xlabel="x [m]", ylabel="y [m]", title="Section 6.2.4 (b): G3T paths, 25 s (pure rolling)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    save(fig, out / "differential_torque.png")


if __name__ == "__main__":
    main()
