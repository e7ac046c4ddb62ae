"""Scenario variants: a scenario with some keys of its files changed, written out as files.

A change is ``"<part>.<key path>" = value`` with part one of ``files``,
``simulation`` (the scenario itself), ``vehicle``, ``powertrain`` or ``driver``
(the files it names), and a key path as in
:func:`gnt_fmu.validation.set_key_path`, for example::

    {"files.vehicle": "G3T", "vehicle.terrain.slope": [0.01746, 0.0],
     "powertrain.battery.capacity_Ah": 5.0, "simulation.t_end_s": 10.0}

Two derived vehicle keys: ``vehicle.trailers`` (number of trailers: the chain
is cut, or its last trailer repeated, with the initial headings to match) and
``vehicle.payload_kg`` (added to the body mass ``m`` of every trailer).

A change of ``powertrain.gearbox.ratio`` also scales the vehicle's ``tractor.drive_inertia`` (the geared
motor's inertia seen at the wheel, J_rotor G^2) by (G / G_file)^2, G_file the ratio of the powertrain file the
variant starts from, unless the variant sets ``vehicle.tractor.drive_inertia`` itself: the rotor stays, the
gearing that reflects it changes. (Kept at the file's value, a 100:1 variant of the 78.71:1 husky_24V would
carry 0.62 of its rotor's inertia, and against the drive's back-EMF damping at top speed, which grows as G^2,
that left its 10 ms co-simulation step unstable: closure -2.2e-2 to -2.8e-2 on battery_gearing.toml.)

``files.*`` changes apply first (they swap a whole file), then the derived
keys, then the key changes.
The variant's files go to one directory (``scenario.toml`` plus the changed
files), with relative file references inside them made absolute, so the
variant runs from anywhere and can be opened and rerun by hand.
"""
from __future__ import annotations

import copy
from pathlib import Path

import tomli_w

from gnt_kit.config_files import ConfigError, fmt, read_toml, set_key_path
from cosim.scenario import absolute_references, scenario_file

PARTS = ("files", "simulation", "vehicle", "powertrain", "driver")


def write_variant(scenario_path: str | Path, changes: dict, out_dir: str | Path) -> Path:
    """Write the variant of ``scenario_path`` with ``changes`` into ``out_dir``; returns its scenario file.

    A key that is not ``<part>.<path>`` or whose path does not exist in the
    file is a :class:`ConfigError` naming it; the values themselves are
    validated when the variant is loaded (:func:`cosim.scenario.load_scenario`).
    """
    scenario_path = Path(scenario_path).resolve()
    base = scenario_path.parent
    scenario = read_toml(scenario_path, "scenario")
    problems = []
    by_part: dict[str, dict] = {part: {} for part in PARTS}
    for key, value in changes.items():
        part, _, path = key.partition(".")
        if part not in PARTS or not path:
            problems.append(f"{key} = {fmt(value)}: must be '<part>.<key>' with part one of {', '.join(PARTS)}")
            continue
        by_part[part][path] = value
    if problems:
        raise ConfigError(problems, what="scenario variant")
    files = dict(scenario.get("files", {}))
    files.update(by_part["files"])
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    raws = {}
    for kind in ("vehicle", "powertrain", "driver"):
        source = scenario_file(kind, str(files.get(kind, "")), base)
        raws[kind] = read_toml(source, kind)
        absolute_references(kind, raws[kind], source.parent)
    _derived_vehicle_keys(problems, raws["vehicle"], by_part["vehicle"])
    derived = _drive_inertia_follows_the_gearing(raws, by_part)
    written = {}
    for kind, raw in raws.items():
        for path, value in by_part[kind].items():
            _set(problems, raw, kind, path, value)
        target = out / f"{kind}.toml"
        target.write_text(f"# {kind} of a variant of {scenario_path}\n" + tomli_w.dumps(raw))
        written[kind] = target.name
    simulation = copy.deepcopy(scenario.get("simulation", {}))
    for path, value in by_part["simulation"].items():
        _set(problems, simulation, "simulation", path, value, must_exist=False)
    if problems:
        raise ConfigError(problems, what="scenario variant")
    text = tomli_w.dumps({"files": written, "simulation": simulation})
    target = out / "scenario.toml"
    told = ', '.join(f'{k} = {v!r}' for k, v in changes.items())
    followed = ''.join(f"; {k} = {v!r} (follows powertrain.gearbox.ratio)" for k, v in derived.items())
    target.write_text(f"# variant of {scenario_path}: {told}{followed}\n" + text)
    return target


def _set(problems: list, raw: dict, kind: str, path: str, value, must_exist: bool = True) -> None:
    from gnt_kit.config_files import get_key_path

    try:
        if "[" not in path:       # tables and keys may be new: loading the variant rejects unknown keys
            node = raw
            for part in path.split(".")[:-1]:
                node = node.setdefault(part, {})
        elif must_exist:
            get_key_path(raw, path)
        set_key_path(raw, path, value)
    except (KeyError, IndexError, ValueError, TypeError):
        problems.append(f"{kind}.{path} = {fmt(value)}: no such key in the {kind} file")


DERIVED_VEHICLE_KEYS = ("trailers", "payload_kg")


def _drive_inertia_follows_the_gearing(raws: dict, by_part: dict) -> dict:
    """Scale the vehicle's ``tractor.drive_inertia`` by (G / G_file)^2 for a change of the gear ratio G (see
    the module's text): the scaled value goes into the key changes ``by_part["vehicle"]`` and is returned as
    ``{"vehicle.tractor.drive_inertia": value}`` for the variant's header ({} when nothing follows). Values
    that are not positive numbers are left to the variant's loading to report."""
    if "gearbox.ratio" not in by_part["powertrain"] or "tractor.drive_inertia" in by_part["vehicle"]:
        return {}
    ratio, inertia = by_part["powertrain"]["gearbox.ratio"], raws["vehicle"].get("tractor", {}).get("drive_inertia")
    ratio_file = raws["powertrain"].get("gearbox", {}).get("ratio")
    if not all(_positive_number(v) for v in (ratio, inertia, ratio_file)) or ratio == ratio_file:
        return {}
    scaled = float(inertia) * (float(ratio) / float(ratio_file)) ** 2
    by_part["vehicle"]["tractor.drive_inertia"] = scaled
    return {"vehicle.tractor.drive_inertia": scaled}


def _positive_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and value > 0


def _derived_vehicle_keys(problems: list, raw: dict, changes: dict) -> None:
    """Apply (and remove from ``changes``) ``trailers`` and ``payload_kg``."""
    segments = raw.get("segment", [])
    if "trailers" in changes:
        n = changes.pop("trailers")
        if not isinstance(n, int) or isinstance(n, bool) or n < 0 or (n > 0 and len(segments) < 2):
            problems.append(f"vehicle.trailers = {fmt(n)}: must be a whole number >= 0 (and > 0 only for a "
                            "vehicle file with at least one trailer to repeat)")
        else:
            segments = [dict(seg) for seg in segments[:n + 1]]
            while len(segments) < n + 1:
                segments.append(dict(segments[-1]))
            raw["segment"] = segments
            initial = raw.setdefault("initial", {})
            if isinstance(initial.get("psi"), list):
                psi = initial["psi"][:n + 1]
                initial["psi"] = psi + [psi[-1]] * (n + 1 - len(psi))
            if isinstance(initial.get("beta"), list):       # the psi0 + beta form: new joints straight
                beta = initial["beta"][:n]
                initial["beta"] = beta + [0.0] * (n - len(beta))
            if isinstance(raw.get("terrain", {}).get("mu_rr"), list):
                mu = raw["terrain"]["mu_rr"][:n + 1]
                raw["terrain"]["mu_rr"] = mu + [mu[-1]] * (n + 1 - len(mu))
    if "payload_kg" in changes:
        payload = changes.pop("payload_kg")
        if not isinstance(payload, (int, float)) or isinstance(payload, bool) or payload < 0:
            problems.append(f"vehicle.payload_kg = {fmt(payload)}: must be a number >= 0 (kg per trailer)")
        else:
            for k, seg in enumerate(raw.get("segment", [])[1:], start=1):
                if isinstance(seg.get("m"), (int, float)) and not isinstance(seg.get("m"), bool):
                    seg["m"] = float(seg["m"]) + float(payload)
                else:
                    problems.append(f"vehicle.payload_kg = {fmt(payload)}: segment[{k}].m = {fmt(seg.get('m'))} "
                                    "is not a number to add the payload to")
