"""One table of every result/FMU output variable: unit and description.

The direct simulation's CSV columns, the plots' labels and (next) the FMU's
model description are all generated from :func:`output_variables`.
"""
from __future__ import annotations

_FIXED = {
    "omega_r0": ("rad/s", "right tractor wheel spin rate"),
    "omega_l0": ("rad/s", "left tractor wheel spin rate"),
    "v0": ("m/s", "tractor forward speed (axle midpoint)"),
    "w0": ("rad/s", "tractor yaw rate"),
    "P_r0": ("W", "drive power into the right tractor wheel, tau_r0*omega_r0 (eq. 5.3)"),
    "P_l0": ("W", "drive power into the left tractor wheel, tau_l0*omega_l0 (eq. 5.3)"),
    "P_mech": ("W", "total drive power P_r0 + P_l0 (eq. 5.5); negative when regenerating"),
    "P_input": ("W", "power delivered by the actuators, sum of max(P_i, 0)"),
    "P_regen": ("W", "regenerative power, -sum of min(P_i, 0) (integrand of eq. 5.8)"),
    "P_drag": ("W", "power dissipated by aerodynamic drag (>= 0)"),
    "P_roll": ("W", "power dissipated by rolling resistance (>= 0)"),
    "P_grav": ("W", "power spent against gravity, dPE/dt (negative downhill)"),
    "P_brake": ("W", "power dissipated by the friction brakes (>= 0)"),
    "P_useful": ("W", "P_mech - P_drag - P_roll - P_grav - P_brake = dKE/dt (eq. 5.9)"),
    "eta": ("1", "instantaneous efficiency P_useful/P_input (eq. 5.10); 0 when P_input ~ 0"),
    "E_mech": ("J", "net drive work, integral of P_mech"),
    "E_regen": ("J", "regenerative energy, eq. 5.8"),
    "E_drag": ("J", "energy dissipated by drag"),
    "E_roll": ("J", "energy dissipated by rolling resistance"),
    "E_brake": ("J", "energy dissipated by the friction brakes"),
    "E_grav": ("J", "work done against gravity (= change of PE at a fixed height field)"),
    "KE": ("J", "kinetic energy of bodies and wheels"),
    "PE": ("J", "gravitational potential energy, sum of m g h"),
}


def output_variables(n_segments: int) -> dict[str, tuple[str, str]]:
    """Name -> (unit, description) for a vehicle with ``n_segments`` = N + 1 bodies, in output order."""
    table = {}
    for i in range(n_segments):
        what = "tractor" if i == 0 else f"trailer {i}"
        table[f"x{i}"] = ("m", f"x of the {what} axle midpoint")
        table[f"y{i}"] = ("m", f"y of the {what} axle midpoint")
        table[f"psi{i}"] = ("rad", f"heading of the {what}")
    for i in range(1, n_segments):
        table[f"beta{i}"] = ("rad", f"joint angle psi{i - 1} - psi{i}")
    table.update(_FIXED)
    return table
