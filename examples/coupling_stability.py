"""Why the explicit coupling is stable, measured (prints numbers; not a test).

The only fast loop that crosses an FMU boundary is wheel speed -> powertrain ->
wheel torque. Under current (torque) control the motor is a torque source:
dtau/domega = 0. At the duty limit (top speed) and near the regeneration
floor the back-EMF sets the current, and the drive acts as a damper on the
wheel, tau = tau0 - c omega, with c = eta G^2 kt^2 / Ra at the duty limit. The
stiff electrical dynamics (La / Ra = 0.8 ms, current loop 1 ms) stay inside the
powertrain FMU, which integrates them with LSODA; the boundary only carries the
mechanical mode with rate c / J, J an eigenvalue of the wheel-space mass
matrix Mbar. With a = c h / J, Gauss-Seidel with the wheel speed extrapolated to
mid-step gives omega_{k+1} = omega_k - a (1.5 omega_k - 0.5 omega_{k-1}), stable
for a < 1; without the extrapolation the limit is a < 2 (Jacobi: a < 1, and
oscillating above a = 1/4).

Part 1 measures c on the powertrain model and J on the vehicle model and
predicts the step limits; part 2 runs the default vehicle and powertrain at
full throttle (at the duty limit, where c is largest) at growing steps and
prints how far the wheel speed swings from step to step at the end.

Run:  python examples/coupling_stability.py [--t-end 10] [--steps 0.01 0.02 0.04 0.05]
"""
from __future__ import annotations

import argparse
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from cosim import master  # noqa: E402
from cosim.scenario import SCENARIO_DIR, load_scenario  # noqa: E402
from gnt_studies.variants import write_variant  # noqa: E402
from gnt_fmu import GNTModel, load_vehicle  # noqa: E402
from gnt_fmu.results import read_csv  # noqa: E402
from powertrain import load_powertrain  # noqa: E402
from powertrain.model import PowertrainModel  # noqa: E402

OPERATING_POINTS = (   # (wheel speed [rad/s], requested wheel torque [N m], what)
    (3.0, 10.0, "current control, driving"), (6.0, -10.0, "current control, braking"),
    (6.5, 30.0, "duty limit (top speed)"), (7.0, 20.0, "duty limit, above it"),
    (0.2, -5.0, "regeneration floor"))


def wheel_damping(powertrain, omega, tau_cmd, h=0.01, d=1e-3):
    """-dtau_wheel/domega [N m s/rad] of the powertrain after settling at (omega, tau_cmd)."""
    taus = []
    for w in (omega - d, omega + d):
        model = PowertrainModel(powertrain)
        for _ in range(20):
            model.step(h, (w, w), (tau_cmd, tau_cmd))
        taus.append(model.outputs()["tau_r0"])
    return -(taus[1] - taus[0]) / (2 * d)


def part1(scenario):
    pt = load_powertrain(scenario.powertrain)
    vehicle = GNTModel(load_vehicle(scenario.vehicle))
    mbar = vehicle.evaluate(vehicle.initial_state(), np.zeros(6)).Mbar
    j_modes = np.linalg.eigvalsh(mbar)
    print("1. damping of the drive on the wheel, and the wheel-space inertia")
    print(f"   Mbar eigenvalues (differential, common mode): {j_modes[0]:.3f}, {j_modes[1]:.3f} kg m2")
    c_max = 0.0
    for omega, tau, what in OPERATING_POINTS:
        c = wheel_damping(pt, omega, tau)
        c_max = max(c_max, c)
        print(f"   omega {omega:4.1f} rad/s, request {tau:6.1f} N m ({what:26}): c = {c:7.3f} N m s/rad")
    m, g = pt.motor, pt.gearbox
    print(f"   duty limit by hand: eta G^2 kt^2 / Ra = {g.eta_forward * (g.ratio * m.kt_Nm_per_A) ** 2 / m.Ra_ohm:.2f}"
          " N m s/rad (the measured value also has the brush drop and the friction)")
    rate = c_max / j_modes[0]
    print(f"   fastest coupled mode c / J = {rate:.1f} 1/s; predicted step limits: Gauss-Seidel with mid-step "
          f"extrapolation h < {1e3 / rate:.0f} ms, without it h < {2e3 / rate:.0f} ms, Jacobi h < {1e3 / rate:.0f} ms")


FULL_THROTTLE = """# open loop: 40 N m per wheel, more than the drive gives at top speed, so that it runs at the duty limit
[torque]
time_s = [0.0, 100.0]
right_Nm = [40.0, 40.0]
left_Nm = [40.0, 40.0]
"""


def part2(scenario_path, t_end, steps):
    """Full throttle on the default vehicle and powertrain: the drive sits at the duty limit (c > 0)."""
    print(f"2. full throttle (40 N m requested per wheel) for {t_end:g} s: the drive runs at the duty limit")
    with tempfile.TemporaryDirectory() as tmp:
        driver = Path(tmp) / "full_throttle.toml"
        driver.write_text(FULL_THROTTLE)
        variant = write_variant(scenario_path, {"files.driver": str(driver), "simulation.t_end_s": t_end},
                                Path(tmp) / "variant")
        scenario = load_scenario(variant)
        pt = load_powertrain(scenario.powertrain)
        vehicle = GNTModel(load_vehicle(scenario.vehicle))
        j_common = float(np.linalg.eigvalsh(vehicle.evaluate(vehicle.initial_state(), np.zeros(6)).Mbar)[1])
        c = wheel_damping(pt, 7.0, 40.0)
        print(f"   equal torques excite the common mode: J = {j_common:.3f} kg m2, c = {c:.2f} N m s/rad, predicted "
              f"limit a = 1 at h = {1e3 * j_common / c:.0f} ms")
        print(f"   {'step':>6} {'a = c h / J':>11} {'v0 end [m/s]':>12} {'omega_r0 swing, last 2 s [rad/s]':>33}"
              "   (a stable run still creeps up ~5e-4)")
        fmus = master.build_fmus(scenario, Path(tmp) / "fmus")
        for h in steps:
            sc = replace(scenario, output_interval=h)
            result = master.run(sc, fmus, Path(tmp) / "r.csv", progress=False, step=h)
            if not result.completed:
                print(f"   {h * 1e3:4g} ms {c * h / j_common:11.2f}  failed at t = {result.t_end:.3g} s: "
                      f"{result.message[:90]}")
                continue
            r = read_csv(Path(tmp) / "r.csv")
            last = r["time"] >= t_end - 2.0
            swing = float(np.ptp(r["gnt.omega_r0"][last]))
            print(f"   {h * 1e3:4g} ms {c * h / j_common:11.2f} {r['gnt.v0'][-1]:12.4f} {swing:33.2e}")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--t-end", type=float, default=10.0, help="length of the full-throttle run [s]")
    parser.add_argument("--steps", type=float, nargs="+", default=[0.01, 0.02, 0.04, 0.045, 0.05, 0.08])
    args = parser.parse_args(argv)
    sys.stdout.reconfigure(line_buffering=True)
    part1(load_scenario())
    part2(SCENARIO_DIR / "default.toml", args.t_end, args.steps)


if __name__ == "__main__":
    main()
