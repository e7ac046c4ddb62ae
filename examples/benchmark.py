"""Benchmark of the GNT mechanics (prints numbers; not a test).

1. Right-hand-side cost for N = 0, 1, 3, 10, 30, 50 trailers.
2. Wall time and real-time factor of a 60 s G3T scenario (torques, slope,
   rolling resistance and drag), with the O(N) model.
3. The same scenario with the dissertation's symbolic approach (sympy
   derivation plus lambdify, N <= 3), measured in the same run:
   (a) as the text does it: parameters kept as symbols (section 6.5.2) and the
       full-space M, C, S, Sdot, Q projected at run time (eq. 4.81-4.83);
   (b) faster variants that insert the parameter values before deriving, with
       the projection at run time or done symbolically before lambdify.

4. The same G3T vehicle for 60 s through GNTVehicle.fmu in FMPy (a hand-written
   FMU2Slave loop: setReal, doStep, getReal of every output) at 10 ms and 1 ms
   communication steps, against the direct simulation sampling every output at
   the same interval, in the same run. Constant torques, so that the FMU's
   integrator runs on across communication points as the direct one does; one
   more line shows inputs that change at every step.
5. The same G3T scenario with LuGre slip against pure rolling: wall time and
   final-position error at several tolerances (compare equal errors).

Run:  python examples/benchmark.py  [--quick] [--skip-symbolic]
Machines here are shared and noisy: compare ratios from one run. Integration
times are the best of 3 runs (both models); a derivation is timed once.
"""
from __future__ import annotations

import argparse
import math
import sys
import time
import timeit
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from gnt_fmu.config import vehicle_from_dict  # noqa: E402
from gnt_fmu.forces import static_axle_loads  # noqa: E402
from gnt_fmu.integration import Tolerances, advance  # noqa: E402
from gnt_fmu.model import GNTModel  # noqa: E402

TABLE_6_1 = dict(a=0.05, b=0.24, L=0.25, Lh=0.20, m=16.0, I=0.537, r=0.095, m_w=0.5, I_w=0.0023, Cd=1.0, A=0.5)
SLOPE = math.tan(math.radians(1.0))
RTOL, ATOL = 1e-8, 1e-9
T_END = 60.0


def scenario_vehicle(n_trailers: int):
    """Table 6.1 segments with drag, rolling resistance 0.015 and a 1-degree slope."""
    segments = [dict(TABLE_6_1, **({"L": 0.0, "Lh": 0.0} if i == 0 else {})) for i in range(n_trailers + 1)]
    return vehicle_from_dict({
        "environment": {"g": 9.81, "rho_air": 1.2},
        "terrain": {"mu_rr": 0.015, "slope": [SLOPE, 0.0]},
        "initial": {"psi": [0.0] * (n_trailers + 1)},
        "segment": segments,
    })


def tau_r(t):
    return 2.0 + 0.4 * math.sin(0.5 * t)


def tau_l(t):
    return 2.0 - 0.4 * math.sin(0.5 * t)


def inputs(t):
    return np.array([tau_r(t), tau_l(t), 0.0, 0.0, 0.0, 0.0])


def rhs_costs(ns, repeat):
    print("1. right-hand-side evaluation time (min of repeats)")
    print(f"   {'N':>3} {'us/call':>9} {'us/segment':>11}")
    costs = {}
    for n in ns:
        model = GNTModel(scenario_vehicle(n))
        x = model.initial_state()
        x[model.i_nu] = (12.0, 10.0)
        x[model.i_psi] = np.linspace(0.0, 0.2, n + 1)
        u = inputs(1.0)
        per_call = min(timeit.repeat(lambda: model.rhs(0.0, x, u), number=repeat, repeat=5)) / repeat
        costs[n] = per_call
        print(f"   {n:>3} {per_call * 1e6:9.1f} {per_call * 1e6 / (n + 1):11.2f}")
    n_lo, n_hi = min(n for n in ns if n >= 10), max(ns)
    print(f"   cost ratio N={n_hi} / N={n_lo}: {costs[n_hi] / costs[n_lo]:.2f} "
          f"(segment ratio {(n_hi + 1) / (n_lo + 1):.2f}; linear growth if not larger)")
    return costs


def best_of(repeats, run):
    """Shortest wall time of ``repeats`` calls of ``run()`` and its last result."""
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        result = run()
        best = min(best, time.perf_counter() - start)
    return best, result


def run_numeric(n, tolerances, repeats=3):
    model = GNTModel(scenario_vehicle(n))
    wall, seg = best_of(repeats, lambda: advance(model, model.initial_state(), 0.0, T_END, inputs, tolerances))
    return wall, seg.n_rhs, seg.x[-1][:model.i_nu.stop]


def run_symbolic(n, full_space: bool, symbolic_parameters: bool = False):
    from gnt_crosscheck.symbolic import SymbolicGNT

    vehicle = scenario_vehicle(n)
    start = time.perf_counter()
    loads = 0.5 * static_axle_loads(vehicle) / math.sqrt(1 + SLOPE ** 2)
    sym = SymbolicGNT(vehicle.segments, g=9.81, rho_air=1.2, slope=(SLOPE, 0.0), mu_rr=vehicle.terrain.mu_rr,
                      wheel_normal_loads=loads, eps_drag=vehicle.options.v_eps_drag,
                      eps_roll=vehicle.options.v_eps_roll, symbolic_parameters=symbolic_parameters)
    derive = time.perf_counter() - start
    rhs = sym.rhs_full_space if full_space else sym.rhs
    state0 = np.zeros(sym.nq + 2)
    integrate, sol = best_of(3, lambda: solve_ivp(lambda t, s: rhs(t, s, tau_r(t), tau_l(t)), (0.0, T_END), state0,
                                                  method="DOP853", rtol=RTOL, atol=ATOL, t_eval=[T_END]))
    return derive, integrate, sol.nfev, sol.y[:, -1]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="fewer repetitions")
    parser.add_argument("--skip-symbolic", action="store_true", help="skip part 3 (sympy)")
    args = parser.parse_args(argv)
    repeat = 200 if args.quick else 1000

    rhs_costs([0, 1, 3, 10, 30, 50], repeat)

    tol = Tolerances(rtol=RTOL, atol=ATOL, method="DOP853")
    print(f"\n2. {T_END:g} s G3T scenario (slope tan 1 deg, mu_rr 0.015, drag Cd 1 A 0.5), DOP853 rtol {RTOL:g}")
    wall, nfev, x_num = run_numeric(3, tol)
    _, _, x_ref = run_numeric(3, Tolerances(rtol=1e-12, atol=1e-13), repeats=1)
    err_num = np.abs(x_num - x_ref).max()
    print(f"   O(N) model: wall {wall:.3f} s, real-time factor {T_END / wall:.0f}x, {nfev} RHS calls, "
          f"max state error vs rtol 1e-12 reference {err_num:.2e}")

    if not args.skip_symbolic:
        symbolic_section(tol)
    fmu_section()
    lugre_section()


def symbolic_section(tol):
    print("\n3. symbolic approach (sympy derivation + lambdify), same scenario and tolerance, N <= 3")
    cases = (("(a) as in the text: symbolic parameters (6.5.2), full-space M, C, S, Sdot, Q "
              "projected each call (eq. 4.81-4.83)", True, True),
             ("(b1) numeric parameters, full-space projection each call", True, False),
             ("(b2) numeric parameters, projection done symbolically before lambdify", False, False))
    for label, full, symbolic_parameters in cases:
        print(f"   {label}")
        print(f"   {'N':>3} {'derive [s]':>10} {'integrate [s]':>13} {'us/call':>8} {'total [s]':>9} "
              f"{'O(N) [s]':>8} {'speed-up':>8} {'integration only':>16} {'max err':>8} {'O(N) err':>8}")
        for n in (0, 1, 2, 3):
            wall, _, x_num = run_numeric(n, tol)
            _, _, x_ref = run_numeric(n, Tolerances(rtol=1e-12, atol=1e-13), repeats=1)
            derive, integrate, nfev_s, state = run_symbolic(n, full, symbolic_parameters)
            total = derive + integrate
            print(f"   {n:>3} {derive:10.2f} {integrate:13.2f} {integrate / nfev_s * 1e6:8.0f} {total:9.2f} "
                  f"{wall:8.3f} {total / wall:7.0f}x {integrate / wall:15.1f}x "
                  f"{np.abs(state - x_ref).max():8.1e} {np.abs(x_num - x_ref).max():8.1e}")


FMU_TORQUES = (2.0, 1.9)          # N m, constant: right, left


def fmu_run(fmu_path, step, torques=lambda t: FMU_TORQUES):
    """60 s through the FMU with FMPy's low-level API; returns (wall time, final outputs)."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(fmu_path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    outputs = [vr[v.name] for v in md.modelVariables if v.causality == "output"]
    inputs = [vr["tau_r0"], vr["tau_l0"]]
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu_path)), modelIdentifier="GNTVehicle",
                    instanceName="bench")
    fmu.instantiate()
    fmu.setupExperiment(tolerance=RTOL, startTime=0.0)
    fmu.enterInitializationMode()
    fmu.setReal([vr["integrator.atol"]], [ATOL])
    fmu.exitInitializationMode()
    n = int(round(T_END / step))
    start = time.perf_counter()
    values = fmu.getReal(outputs)
    for k in range(n):
        t = k * step
        fmu.setReal(inputs, list(torques(t)))
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=step)
        values = fmu.getReal(outputs)
    wall = time.perf_counter() - start
    fmu.terminate()
    fmu.freeInstance()
    return wall, dict(zip([v.name for v in md.modelVariables if v.causality == "output"], values))


def fmu_section():
    import tempfile

    from gnt_fmu.config import vehicle_to_dict, vehicle_toml
    from gnt_fmu.simulation import simulate
    from fmu_packaging import build_gnt_vehicle

    print(f"\n4. {T_END:g} s G3T through GNTVehicle.fmu in FMPy vs the direct simulation "
          f"(outputs sampled at the communication step, torques {FMU_TORQUES} N m)")
    vehicle = scenario_vehicle(3)
    with tempfile.TemporaryDirectory() as tmp:
        spec = Path(tmp) / "g3t_benchmark.toml"
        spec.write_text(vehicle_toml(vehicle_to_dict(vehicle)))
        fmu_path = build_gnt_vehicle(spec, tmp)
        print(f"   {'step':>6} {'direct [s]':>10} {'FMU [s]':>8} {'overhead':>9} {'max rel. diff':>13}")
        for step in (0.01, 0.001):
            direct_wall, direct = best_of(2, lambda: simulate(vehicle, *FMU_TORQUES, t_end=T_END, dt_out=step,
                                                               tolerances=Tolerances(rtol=RTOL, atol=ATOL)))
            fmu_wall, out = best_of(2, lambda: fmu_run(fmu_path, step))
            fmu_wall = out[0] if isinstance(out, tuple) else fmu_wall
            final = out[1]
            diff = max(abs(final[k] - direct[k][-1]) / max(abs(direct[k][-1]), 1e-9) for k in ("x0", "y0", "psi0",
                                                                                                "omega_r0", "E_mech"))
            print(f"   {step * 1e3:4g} ms {direct_wall:10.3f} {fmu_wall:8.3f} {100 * (fmu_wall / direct_wall - 1):8.0f}% "
                  f"{diff:13.1e}")
        changing = lambda t: (2.0 + 0.4 * math.sin(0.5 * t), 2.0 - 0.4 * math.sin(0.5 * t))  # noqa: E731
        wall, _ = fmu_run(fmu_path, 0.01, changing)
        print(f"   inputs changing at every 10 ms step (the integrator restarts at each): FMU {wall:.3f} s")


def lugre_section():
    """The same 60 s G3T with LuGre slip on pavement against pure rolling, at equal accuracy."""
    from dataclasses import replace

    from gnt_fmu.config import vehicle_to_dict
    from gnt_fmu.slip import SlipGNTModel

    print(f"\n5. {T_END:g} s G3T with LuGre slip (pavement preset, friction_model = lugre) against pure rolling; "
          "error = final position against a tight reference of the same model")
    vehicle = scenario_vehicle(3)
    raw = vehicle_to_dict(vehicle)
    raw["model"]["friction_model"] = "lugre"
    raw["terrain"].pop("lugre")
    raw["terrain"]["surface"] = "pavement"
    models = {"rolling": (GNTModel(vehicle), "DOP853", Tolerances(rtol=1e-12, atol=1e-13), (1e-4, 1e-5, 1e-6, 1e-8)),
              "lugre": (SlipGNTModel(vehicle_from_dict(raw)), "LSODA",
                        Tolerances(rtol=1e-11, atol=1e-12, method="LSODA"), (1e-7, 1e-8, 1e-9))}
    print(f"   {'model':8} {'method':6} {'rtol':>6} {'wall [s]':>8} {'RHS calls':>9} {'position error [m]':>18}")
    for name, (model, method, ref_tol, rtols) in models.items():
        ref = advance(model, model.initial_state(), 0.0, T_END, inputs, ref_tol).x[-1]
        for rtol in rtols:
            tol = replace(ref_tol, rtol=rtol, atol=rtol / 10)
            wall, seg = best_of(5, lambda: advance(model, model.initial_state(), 0.0, T_END, inputs, tol))
            error = math.hypot(seg.x[-1][0] - ref[0], seg.x[-1][1] - ref[1])
            print(f"   {name:8} {method:6} {rtol:6.0e} {wall:8.3f} {seg.n_rhs:9d} {error:18.1e}")


if __name__ == "__main__":
    main()
