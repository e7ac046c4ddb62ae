"""Key performance indicators of one co-simulation run, for sizing studies (SI units in the names).

From the results file (every output of every FMU), the summary
(:mod:`cosim.summary`), the vehicle and the powertrain of the point:

* energy: ``Wh_per_km``, ``Wh_per_tkm`` (per tonne of vehicle mass and km),
  ``E_batt_J``, ``E_regen_batt_J`` and ``regen_share`` (recovered energy over the
  braking energy available at the wheels: motor braking plus friction brakes),
  ``regen_lost_share_<limit>`` (braking energy lost to each regeneration limit);
* battery: ``P_batt_peak_W``, ``P_batt_rms_W``, ``C_rate_peak`` (peak |current|
  over the pack's capacity in A h), ``SOC_min``, ``SOC_final``;
* traction: ``tau_wheel_peak_Nm`` against ``tau_traction_limit_Nm`` (static
  friction of the base surface times the tractor wheel's static load times r);
* losses: every ``loss_<name>_J`` of the summary;
* ``Wh_per_km`` and ``Wh_per_tkm`` are ``None`` for a run that did not move;
* mission: ``mission_time_s`` (when the driver's cycle ended, else the end
  time), ``speed_rms_error_m_s`` (while the cycle runs), ``completed`` (run
  finished, cycle met within the study's tolerance, SOC window kept).
"""
from __future__ import annotations

import numpy as np

from gnt_fmu.forces import static_axle_loads

REGEN_LIMITS = ("speed_floor", "motor_current", "chopper_current", "charge_limit", "soc_ceiling")


def vehicle_mass(vehicle) -> float:
    """Total mass of bodies and wheels [kg]."""
    return float(sum(s.m + 2.0 * s.m_w for s in vehicle.segments))


def pack_capacity_Ah(powertrain) -> float:
    b = powertrain.battery
    return float(b.capacity_Ah * b.cells_parallel)


def pack_energy_Wh(powertrain) -> float:
    """Nominal pack energy [Wh]: capacity times the OCV averaged over SOC (trapezoidal integral)."""
    b = powertrain.battery
    soc, ocv = np.asarray(b.ocv_soc, float), np.asarray(b.ocv_V, float)
    mean_ocv = float(np.trapezoid(ocv, soc) / (soc[-1] - soc[0]))
    return pack_capacity_Ah(powertrain) * mean_ocv * b.cells_series


def traction_limit(vehicle) -> float:
    """mu_s of the base surface x static tractor wheel load x r [N m]."""
    load = 0.5 * static_axle_loads(vehicle)[0]
    return float(vehicle.terrain.lugre.mu_s * load * vehicle.segments[0].r)


def compute_kpis(results: dict, summary: dict, vehicle, powertrain, speed_tolerance: float,
                 soc_min: float | None) -> dict:
    """All KPIs of one run (see module doc); ``results`` maps column name -> array."""
    t = results["time"]
    mass_t = vehicle_mass(vehicle) / 1000.0
    braking = results["gnt.E_regen"][-1] + results["gnt.E_brake"][-1]
    p_batt = results["powertrain.P_batt"]
    done = results["driver.cycle_done"] > 0.5
    running = ~done
    speed_error = results["driver.v_ref"] - results["gnt.v0"]
    rms_error = float(np.sqrt(np.mean(speed_error[running] ** 2))) if running.any() else 0.0
    soc_floor = powertrain.battery.soc_min if soc_min is None else soc_min
    kpis = {
        "Wh_per_km": summary["Wh_per_km"],
        "Wh_per_tkm": None if summary["Wh_per_km"] is None else summary["Wh_per_km"] / mass_t,
        "E_batt_J": summary["E_batt_J"],
        "E_regen_batt_J": summary["E_regen_batt_J"],
        "regen_share": summary["E_regen_batt_J"] / braking if braking > 0 else 0.0,
        "P_batt_peak_W": float(np.max(np.abs(p_batt))),
        "P_batt_rms_W": float(np.sqrt(np.mean(p_batt ** 2))),
        "C_rate_peak": float(np.max(np.abs(results["powertrain.I_batt"]))) / pack_capacity_Ah(powertrain),
        "SOC_min": float(np.min(results["powertrain.SOC"])),
        "SOC_final": float(results["powertrain.SOC"][-1]),
        "tau_wheel_peak_Nm": float(max(np.max(np.abs(results["powertrain.tau_r0"])),
                                       np.max(np.abs(results["powertrain.tau_l0"])))),
        "tau_traction_limit_Nm": traction_limit(vehicle),
        "mission_time_s": float(t[np.argmax(done)]) if done.any() else float(t[-1]),
        "speed_rms_error_m_s": rms_error,
        "distance_m": summary["distance_m"],
        "energy_closure_rel_error": summary["energy_closure_rel_error"],
        "vehicle_mass_kg": vehicle_mass(vehicle),
        "battery_capacity_Ah": pack_capacity_Ah(powertrain),
        "battery_energy_Wh": pack_energy_Wh(powertrain),
    }
    for limit in REGEN_LIMITS:
        lost = summary["E_lost_regen_limits_J"].get(limit, 0.0)
        kpis[f"regen_lost_share_{limit}"] = lost / braking if braking > 0 else 0.0
    kpis.update({k: v for k, v in summary.items() if k.startswith("loss_")})
    kpis["completed"] = bool(rms_error <= speed_tolerance and kpis["SOC_min"] >= soc_floor
                             and kpis["Wh_per_km"] is not None)       # a design that never moved did not
    return kpis
