"""Energy summary of a co-simulation run (``summary.json``; its key names are a contract).

``energy_closure_rel_error``: energy drawn from the battery minus (work against
drag, rolling resistance and gravity + change of kinetic energy + every
electrical and mechanical loss + friction-brake heat + stored electrical
energy; with the LuGre vehicle also tyre-slip losses, ``loss_slip_J``, and the
bristles' stored energy; with a skid-steer tractor also the lateral sliding of its wheels,
``loss_skid_J``), relative to the energy drawn. Gravity and kinetic energy come from
the vehicle, the electrical side from the powertrain; what is left is the
co-simulation's coupling error.

Quantities that are undefined for a run are ``None`` (JSON ``null``):
``Wh_per_km`` of a run that did not move, the closure of a run that drew no
energy.

``warnings``: what the run's numbers say against trusting it, as sentences (empty when none): an energy
closure beyond :data:`CLOSURE_WARNING`.
"""
from __future__ import annotations

# |energy closure| [1] beyond which a run's step does not resolve the powertrain-vehicle coupling. The
# example scenarios close to 1e-5 at 10 ms. A drive held at its chopper's voltage limit (the design's top
# speed) turns its wheel's speed into torque at about k^2 G^2 / R_a (50 N m s/rad on husky_24V at gear 95),
# too stiff for a 10 ms Gauss-Seidel step against the LuGre wheels: the torque then alternates between two
# values step by step (+5.9 and -1.75 N m) and the closure is -2.2e-2, E_batt 3.3 % high (the skid-steer
# husky at gear 95 with 30 kg on short_mission.toml, 20 s); iterated steps or a 5 ms step close it to 1.4e-5.
CLOSURE_WARNING = 1e-3

LOSSES = {   # summary key -> result column
    "loss_motor_J": "powertrain.E_loss_motor", "loss_chopper_J": "powertrain.E_loss_chopper",
    "loss_gear_J": "powertrain.E_loss_gear", "loss_battery_J": "powertrain.E_loss_batt",
    "loss_aux_J": "powertrain.E_aux", "loss_drag_J": "gnt.E_drag", "loss_rolling_J": "gnt.E_roll",
    "loss_brake_J": "gnt.E_brake",
}


def summarize(final: dict, initial: dict) -> dict:
    e_batt = final["powertrain.E_batt"]
    distance = final["driver.distance"]
    d_ke = final["gnt.KE"] - initial.get("gnt.KE", 0.0)
    d_pe = final["gnt.PE"] - initial.get("gnt.PE", 0.0)
    losses = {key: final[column] for key, column in LOSSES.items()}
    stored = final["powertrain.E_stored"]
    if "gnt.E_slip" in final:                     # the LuGre vehicle: tyre slip, bristle energy
        losses["loss_slip_J"] = final["gnt.E_slip"]
        stored += final["gnt.E_bristle"]
    if "gnt.E_skid" in final:                     # the skid-steer tractor: its wheels' lateral sliding
        losses["loss_skid_J"] = final["gnt.E_skid"]
    accounted = sum(losses.values()) + d_ke + d_pe + stored
    out = {
        "E_batt_J": e_batt,
        "E_regen_batt_J": final["powertrain.E_regen_batt"],
        "distance_m": distance,
        "Wh_per_km": (e_batt / 3600.0) / (distance / 1000.0) if distance > 0 else None,
        "energy_closure_rel_error": (e_batt - accounted) / e_batt if e_batt else None,
        "delta_KE_J": d_ke,
        "delta_PE_J": d_pe,
        "E_stored_J": final["powertrain.E_stored"],
        "wheel_work_powertrain_J": final["powertrain.E_wheel"],
        "wheel_work_vehicle_J": final["gnt.E_mech"],
        "final_SOC": final["powertrain.SOC"],
        "E_lost_regen_limits_J": {k.split("E_lost_")[1]: v for k, v in final.items() if "E_lost_" in k},
    }
    out.update(losses)
    out["warnings"] = closure_warnings(out)
    return out


def closure_in_doubt(closure: float | None) -> bool:
    """Whether an energy closure [1] (None: the run drew no energy) is beyond :data:`CLOSURE_WARNING`."""
    return closure is not None and abs(closure) > CLOSURE_WARNING


def closure_warnings(summary: dict) -> list[str]:
    """The sentence for an energy closure beyond :data:`CLOSURE_WARNING` (a list: empty, or that one)."""
    closure = summary["energy_closure_rel_error"]
    if not closure_in_doubt(closure):
        return []
    return [f"energy closure {closure:.2e} is beyond {CLOSURE_WARNING:g}: the communication step does not resolve "
            f"the coupling of powertrain and vehicle (wheel work: powertrain {summary['wheel_work_powertrain_J']:.1f} J,"
            f" vehicle {summary['wheel_work_vehicle_J']:.1f} J; a drive at its voltage limit, cause code 13, "
            f"alternating with 6, is the known case); iterate the steps (simulation.iterations = 3, FMPy master) "
            f"or shorten simulation.step_s"]


def shown(value, spec: str) -> str:
    """A summary value formatted with ``spec``, or 'n/a' where it is undefined (None)."""
    return "n/a" if value is None else format(value, spec)
