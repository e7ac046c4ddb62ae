"""Powertrain description: TOML layout, typed records and validation.

Keys carry their unit in the name (``Ra_ohm``, ``La_H``, ``capacity_Ah``); plain
names are dimensionless. Layout::

    mode = "physical"            # physical (motor constants) | map (efficiency map) | lumped (eq. 2.8 / 3.1)
    P_aux_W = 15.0               # constant accessory load on the battery [W]
    [motor]                      # one brushed DC motor per tractor wheel
    Ra_ohm, La_H, kt_Nm_per_A, V_brush_V, I_brush_A, T_coulomb_Nm, b_viscous_Nm_s, w_coulomb_rad_s, I_max_A
    [gearbox]
    ratio, eta_forward, eta_backward
    [chopper]                    # one H-bridge per motor
    R_on_ohm, f_sw_Hz, t_sw_s, duty_max, I_max_A, P_quiescent_W, tau_current_s
    [battery]                    # cell values, the pack is cells_series x cells_parallel
    cells_series, cells_parallel, capacity_Ah, ocv_soc = [...], ocv_V = [...], R0_ohm,
    R1_ohm, C1_F, R2_ohm, C2_F (a second RC pair is optional: R2_ohm = 0), coulombic_efficiency,
    soc_min, soc_max, soc_initial, V_cell_min_V, V_cell_max_V, I_discharge_max_A, I_charge_max_A,
    soc_taper_start              # charge acceptance falls linearly to 0 between this SOC and soc_max
    [map]                        # mode = "map": motor-plus-chopper efficiency at the motor shaft
    speed_rad_s = [...], torque_Nm = [...], efficiency = [[...]]   # rows: speed, columns: torque, signed
    torque_max_Nm = [...]        # envelope |torque| at each |speed| of speed_rad_s (>= 0 entries used)
    base_torque_Nm, base_speed_rad_s   # optional: the grids are normalized (section 2.3.4)
    [lumped]                     # mode = "lumped": the dissertation's chain
    eta_battery, eta_inverter, eta_motor, eta_transmission, eta_regen, torque_max_Nm, power_max_W

Validation lists every problem at once as ``key.path = value: rule``.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gnt_kit.config_files import ConfigError, fmt, number, number_list, read_toml, table, unknown_keys
from gnt_kit.variables import Key

MODES = ("physical", "map", "lumped")


@dataclass(frozen=True)
class Motor:
    Ra_ohm: float            # armature resistance
    La_H: float              # armature inductance
    kt_Nm_per_A: float       # torque constant = back-EMF constant ke [V s/rad] in SI
    V_brush_V: float         # brush drop at large current
    I_brush_A: float         # current over which the brush drop rises (smooth through zero)
    T_coulomb_Nm: float      # Coulomb friction at the motor shaft
    b_viscous_Nm_s: float    # viscous friction [N m s/rad]
    w_coulomb_rad_s: float   # speed over which the Coulomb friction rises (smooth sign)
    I_max_A: float           # motor current limit (thermal / demagnetization)


@dataclass(frozen=True)
class Gearbox:
    ratio: float             # motor speed / wheel speed
    eta_forward: float       # efficiency when the motor drives the wheel
    eta_backward: float      # efficiency when the wheel drives the motor (regeneration)


@dataclass(frozen=True)
class Chopper:
    R_on_ohm: float          # conduction path resistance (two switches of the H-bridge)
    f_sw_Hz: float           # switching frequency
    t_sw_s: float            # switching transition time (on + off); P_sw = V_bus |i| t_sw f_sw
    duty_max: float          # |motor voltage| <= duty_max * V_bus
    I_max_A: float           # chopper current limit
    P_quiescent_W: float     # gate drivers, logic
    tau_current_s: float     # closed-loop current time constant of the torque control


@dataclass(frozen=True)
class Battery:
    cells_series: int
    cells_parallel: int
    capacity_Ah: float       # per cell
    ocv_soc: tuple           # SOC grid [1], increasing
    ocv_V: tuple             # cell open-circuit voltage on the grid [V]
    R0_ohm: float            # cell series resistance
    R1_ohm: float
    C1_F: float
    R2_ohm: float            # 0: one RC pair only
    C2_F: float
    coulombic_efficiency: float
    soc_min: float
    soc_max: float
    soc_initial: float
    V_cell_min_V: float
    V_cell_max_V: float
    I_discharge_max_A: float  # pack
    I_charge_max_A: float     # pack
    soc_taper_start: float

    @property
    def capacity_C(self) -> float:
        """Pack charge capacity [C] (A s)."""
        return self.capacity_Ah * 3600.0 * self.cells_parallel


@dataclass(frozen=True)
class EfficiencyMap:
    speed_rad_s: tuple
    torque_Nm: tuple
    efficiency: tuple        # rows over speed, columns over torque
    torque_max_Nm: tuple
    base_torque_Nm: float = 1.0
    base_speed_rad_s: float = 1.0


@dataclass(frozen=True)
class Lumped:
    eta_battery: float
    eta_inverter: float
    eta_motor: float
    eta_transmission: float
    eta_regen: float
    torque_max_Nm: float     # at the wheel
    power_max_W: float       # per wheel


@dataclass(frozen=True)
class Powertrain:
    mode: str
    P_aux_W: float
    motor: Motor | None
    gearbox: Gearbox
    chopper: Chopper | None
    battery: Battery
    efficiency_map: EfficiencyMap | None = None
    lumped: Lumped | None = None
    name: str = ""


_FRACTION = ("1", "fraction", 1.0)
KEYS = {
    "motor": {"Ra_ohm": Key("Ohm", "> 0", 1e3, "armature resistance"),
              "La_H": Key("H", "> 0", 10.0, "armature inductance"),
              "kt_Nm_per_A": Key("N.m/A", "> 0", 100.0, "torque constant (= back-EMF constant in SI)"),
              "V_brush_V": Key("V", ">= 0", 1e3, "brush voltage drop at large current"),
              "I_brush_A": Key("A", "> 0", 1e5, "current over which the brush drop rises"),
              "T_coulomb_Nm": Key("N.m", ">= 0", 1e4, "Coulomb friction at the motor shaft"),
              "b_viscous_Nm_s": Key("N.m.s/rad", ">= 0", 1e4, "viscous friction at the motor shaft"),
              "w_coulomb_rad_s": Key("rad/s", "> 0", 1e5, "speed over which the Coulomb friction rises"),
              "I_max_A": Key("A", "> 0", 1e5, "motor current limit")},
    "gearbox": {"ratio": Key("1", "> 0", 1e4, "motor speed / wheel speed"),
                "eta_forward": Key(*_FRACTION, "efficiency when the motor drives the wheel"),
                "eta_backward": Key(*_FRACTION, "efficiency when the wheel drives the motor")},
    "chopper": {"R_on_ohm": Key("Ohm", ">= 0", 1e3, "conduction path resistance"),
                "f_sw_Hz": Key("Hz", ">= 0", 1e8, "switching frequency"),
                "t_sw_s": Key("s", ">= 0", 1.0, "switching transition time (on + off)"),
                "duty_max": Key(*_FRACTION, "largest duty cycle, |motor voltage| / bus voltage"),
                "I_max_A": Key("A", "> 0", 1e5, "chopper current limit"),
                "P_quiescent_W": Key("W", ">= 0", 1e6, "gate drivers and logic"),
                "tau_current_s": Key("s", "> 0", 10.0, "closed-loop current time constant")},
    "battery": {"capacity_Ah": Key("A.h", "> 0", 1e5, "cell capacity"),
                "R0_ohm": Key("Ohm", ">= 0", 1e3, "cell series resistance"),
                "R1_ohm": Key("Ohm", ">= 0", 1e3, "cell resistance of the first RC pair"),
                "C1_F": Key("F", "> 0", 1e9, "cell capacitance of the first RC pair"),
                "R2_ohm": Key("Ohm", ">= 0", 1e3, "cell resistance of the second RC pair (0: none)"),
                "C2_F": Key("F", "> 0", 1e9, "cell capacitance of the second RC pair"),
                "coulombic_efficiency": Key(*_FRACTION, "charge stored per charge put in"),
                "soc_min": Key("1", "unit", 1.0, "lowest allowed state of charge"),
                "soc_max": Key("1", "unit", 1.0, "highest allowed state of charge"),
                "soc_initial": Key("1", "unit", 1.0, "state of charge at the start"),
                "V_cell_min_V": Key("V", "> 0", 1e3, "lowest allowed cell voltage"),
                "V_cell_max_V": Key("V", "> 0", 1e3, "highest allowed cell voltage"),
                "I_discharge_max_A": Key("A", "> 0", 1e6, "pack discharge current limit"),
                "I_charge_max_A": Key("A", ">= 0", 1e6, "pack charge current limit"),
                "soc_taper_start": Key("1", "unit", 1.0, "SOC from which the charge acceptance falls to 0")},
    "lumped": {"eta_battery": Key(*_FRACTION, "battery efficiency"),
               "eta_inverter": Key(*_FRACTION, "inverter efficiency"),
               "eta_motor": Key(*_FRACTION, "motor efficiency"),
               "eta_transmission": Key(*_FRACTION, "transmission efficiency"),
               "eta_regen": Key("1", "unit", 1.0, "share of the braking power that reaches the battery"),
               "torque_max_Nm": Key("N.m", "> 0", 1e6, "largest torque at the wheel"),
               "power_max_W": Key("W", "> 0", 1e9, "largest power per wheel")},
}
TOP_KEYS = {"P_aux_W": Key("W", ">= 0", 1e9, "constant accessory load")}
OCV_KEY = Key("V", "> 0", 1e3, "cell open-circuit voltage")          # battery.ocv_V[k]
_DEFAULTS = {"battery": {"R2_ohm": 0.0, "C2_F": 1.0}}


def _checked(problems, path, value, key: Key):
    """``value`` against the key's rule and upper bound; None after appending the problem."""
    rule = {"fraction": "> 0", "unit": ">= 0"}.get(key.rule, key.rule)
    v = number(problems, path, value, rule)
    if v is not None and v > key.max:
        problems.append(f"{path} = {fmt(v)}: must be <= {fmt(key.max)}")
        return None
    return v


def _section(problems, raw, name, extra=()):
    data = table(problems, raw, name)
    keys = KEYS[name]
    unknown_keys(problems, f"{name}.", data, (*keys, *extra))
    values = {}
    for key, declared in keys.items():
        if key not in data:
            if key in _DEFAULTS.get(name, {}):
                values[key] = _DEFAULTS[name][key]
                continue
            problems.append(f"{name}.{key}: missing (required)")
            values[key] = None
            continue
        values[key] = _checked(problems, f"{name}.{key}", data[key], declared)
    return data, values


def _battery(problems, raw) -> Battery | None:
    data, values = _section(problems, raw, "battery", ("cells_series", "cells_parallel", "ocv_soc", "ocv_V"))
    for key in ("cells_series", "cells_parallel"):
        value = data.get(key)
        if not isinstance(value, int) or isinstance(value, bool) or value < 1:
            problems.append(f"battery.{key} = {fmt(value)}: must be a whole number >= 1")
        values[key] = value
    soc = number_list(problems, "battery.ocv_soc", data.get("ocv_soc"), None, ">= 0", each="point")
    ocv = number_list(problems, "battery.ocv_V", data.get("ocv_V"), len(soc) if soc else None, "> 0",
                      each="ocv_soc point")
    if ocv is not None:
        ocv = [_checked(problems, f"battery.ocv_V[{k}]", v, OCV_KEY) for k, v in enumerate(ocv)]
        ocv = None if None in ocv else ocv
    if soc is not None and (len(soc) < 2 or np.any(np.diff(soc) <= 0)):
        problems.append(f"battery.ocv_soc = {fmt(soc)}: must be strictly increasing with >= 2 points")
    if ocv is not None and np.any(np.diff(ocv) < 0):
        problems.append(f"battery.ocv_V = {fmt(ocv)}: must not decrease with SOC")
    values["ocv_soc"], values["ocv_V"] = tuple(soc or ()), tuple(ocv or ())
    if None in values.values():
        return None
    if not values["soc_min"] < values["soc_max"]:
        problems.append(f"battery.soc_min = {fmt(values['soc_min'])}: must be < battery.soc_max = "
                        f"{fmt(values['soc_max'])}")
    if not values["soc_min"] <= values["soc_initial"] <= values["soc_max"]:
        problems.append(f"battery.soc_initial = {fmt(values['soc_initial'])}: must lie in [soc_min, soc_max] = "
                        f"[{fmt(values['soc_min'])}, {fmt(values['soc_max'])}]")
    if not values["soc_taper_start"] <= values["soc_max"]:
        problems.append(f"battery.soc_taper_start = {fmt(values['soc_taper_start'])}: must be <= battery.soc_max")
    if not values["V_cell_min_V"] < values["V_cell_max_V"]:
        problems.append(f"battery.V_cell_min_V = {fmt(values['V_cell_min_V'])}: must be < battery.V_cell_max_V")
    if soc and (soc[0] > values["soc_min"] or soc[-1] < values["soc_max"]):
        problems.append(f"battery.ocv_soc = {fmt(soc)}: must cover [soc_min, soc_max]")
    return Battery(**values)


def _map(problems, raw) -> EfficiencyMap | None:
    data = table(problems, raw, "map")
    unknown_keys(problems, "map.", data, ("speed_rad_s", "torque_Nm", "efficiency", "torque_max_Nm",
                                         "base_torque_Nm", "base_speed_rad_s"))
    speed = number_list(problems, "map.speed_rad_s", data.get("speed_rad_s"), None, "finite", each="point")
    torque = number_list(problems, "map.torque_Nm", data.get("torque_Nm"), None, "finite", each="point")
    for name, grid in (("speed_rad_s", speed), ("torque_Nm", torque)):
        if grid is not None and (len(grid) < 2 or np.any(np.diff(grid) <= 0)):
            problems.append(f"map.{name} = {fmt(grid)}: must be strictly increasing with >= 2 points")
    rows = data.get("efficiency")
    eff = None
    if speed and torque:
        if not isinstance(rows, list) or len(rows) != len(speed):
            problems.append(f"map.efficiency: must be {len(speed)} rows (one per speed) of {len(torque)} values")
        else:
            eff = [number_list(problems, f"map.efficiency[{k}]", row, len(torque), ">= 0", each="torque point")
                   for k, row in enumerate(rows)]
            for k, row in enumerate(eff):
                if row is not None and max(row) > 1:
                    problems.append(f"map.efficiency[{k}] = {fmt(row)}: values must be <= 1")
    envelope = number_list(problems, "map.torque_max_Nm", data.get("torque_max_Nm"), len(speed) if speed else None,
                           ">= 0", each="speed point")
    base_t = number(problems, "map.base_torque_Nm", data.get("base_torque_Nm", 1.0), "> 0")
    base_w = number(problems, "map.base_speed_rad_s", data.get("base_speed_rad_s", 1.0), "> 0")
    if None in (speed, torque, envelope, base_t, base_w) or eff is None or any(r is None for r in eff):
        return None
    return EfficiencyMap(tuple(speed), tuple(torque), tuple(tuple(r) for r in eff), tuple(envelope), base_t, base_w)


def powertrain_from_dict(raw: dict, name: str = "") -> Powertrain:
    """Validate a parsed powertrain description; raise ConfigError listing every problem."""
    problems: list[str] = []
    unknown_keys(problems, "", raw, ("mode", "P_aux_W", "motor", "gearbox", "chopper", "battery", "map", "lumped"))
    mode = raw.get("mode", "physical")
    if mode not in MODES:
        problems.append(f"mode = {fmt(mode)}: must be one of {', '.join(MODES)}")
        mode = "physical"
    aux = _checked(problems, "P_aux_W", raw.get("P_aux_W", 0.0), TOP_KEYS["P_aux_W"])
    _, gear = _section(problems, raw, "gearbox")
    battery = _battery(problems, raw)
    motor = chopper = emap = lumped = None
    if mode == "physical":
        _, m = _section(problems, raw, "motor")
        _, c = _section(problems, raw, "chopper")
        motor = Motor(**m) if None not in m.values() else None
        chopper = Chopper(**c) if None not in c.values() else None
    elif mode == "map":
        emap = _map(problems, raw)
    else:
        _, values = _section(problems, raw, "lumped")
        lumped = Lumped(**values) if None not in values.values() else None
    if problems:
        raise ConfigError(problems, source=name or None, what="powertrain description")
    return Powertrain(mode=mode, P_aux_W=aux, motor=motor, gearbox=Gearbox(**gear), chopper=chopper,
                      battery=battery, efficiency_map=emap, lumped=lumped, name=name)


PRESET_DIR = Path(__file__).with_name("presets")


def load_powertrain(path: str | Path) -> Powertrain:
    """Read and validate a powertrain TOML file, or a preset by name (``husky_24V``, ``hauler_48V_LFP``)."""
    path = Path(path)
    if not path.is_file() and path.suffix == "":       # a preset name (even if a folder has that name)
        candidate = PRESET_DIR / f"{path}.toml"
        if not candidate.is_file():
            names = sorted(p.stem for p in PRESET_DIR.glob("*.toml"))
            raise ConfigError([f"preset {str(path)!r}: not found (available: {', '.join(names)})"],
                              what="powertrain description")
        path = candidate
    return powertrain_from_dict(read_toml(path, "powertrain"), name=str(path))
