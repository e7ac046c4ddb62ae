"""Post-processing of the modelDescription.xml that pythonfmu writes.

pythonfmu 0.7 cannot write units, min/max, UnitDefinitions, InitialUnknowns,
output dependencies or a discrete Integer; this module adds them from the
variable table (:mod:`gnt_fmu.variables`) so that ``fmpy.validation`` finds no
problem and importers see units and direct-feedthrough information.
"""
from __future__ import annotations

import xml.etree.ElementTree as ET

# base-unit exponents of every unit the variable table uses
BASE_UNITS = {
    "1": {},
    "s": {"s": 1},
    "m": {"m": 1},
    "m2": {"m": 2},
    "rad": {"rad": 1},
    "rad/s": {"rad": 1, "s": -1},
    "m/s": {"m": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2},
    "kg": {"kg": 1},
    "kg.m2": {"kg": 1, "m": 2},
    "kg/m3": {"kg": 1, "m": -3},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "W": {"kg": 1, "m": 2, "s": -3},
    "J": {"kg": 1, "m": 2, "s": -2},
    "V": {"kg": 1, "m": 2, "s": -3, "A": -1},
    "A": {"A": 1},
    "A.h": {"A": 1, "s": 1, "factor": 3600},
    "Ohm": {"kg": 1, "m": 2, "s": -3, "A": -2},
    "H": {"kg": 1, "m": 2, "s": -2, "A": -2},
    "F": {"kg": -1, "m": -2, "s": 4, "A": 2},
    "Hz": {"s": -1},
    "N.m/A": {"kg": 1, "m": 2, "s": -2, "A": -1},
    "N.m.s/rad": {"kg": 1, "m": 2, "s": -1, "rad": -1},
    "N": {"kg": 1, "m": 1, "s": -2},
    "N.s/m": {"kg": 1, "s": -1},
    "1/m": {"m": -1},
    "s/m": {"s": 1, "m": -1},
    "N/m": {"kg": 1, "s": -2},
}


def _unit_definitions(units: set[str]) -> ET.Element:
    node = ET.Element("UnitDefinitions")
    for unit in sorted(units):
        element = ET.SubElement(node, "Unit", name=unit)
        ET.SubElement(element, "BaseUnit", {k: str(v) for k, v in BASE_UNITS[unit].items()})
    return node


def _fmt(value: float) -> str:
    return repr(float(value))


def rewrite(xml_text: bytes, variables: dict, generation_tool: str, description: str) -> bytes:
    """Return the completed model description.

    ``variables``: name -> :class:`gnt_fmu.variables.Variable` for every Real
    (inputs, outputs, parameters and the local ``time``).
    """
    root = ET.fromstring(xml_text)
    root.set("generationTool", generation_tool)
    # names such as segment[0].m follow the vehicle file's key paths (0-based): declare them flat, so
    # importers do not read them as 1-based arrays or buses
    root.set("variableNamingConvention", "flat")
    root.set("description", description)
    cosim = root.find("CoSimulation")
    cosim.set("canHandleVariableCommunicationStepSize", "true")
    cosim.set("canGetAndSetFMUstate", "true")
    cosim.set("canSerializeFMUstate", "true")
    cosim.set("providesDirectionalDerivative", "false")
    cosim.set("canInterpolateInputs", "false")
    cosim.set("maxOutputDerivativeOrder", "0")

    scalars = root.find("ModelVariables").findall("ScalarVariable")
    index_of = {sv.get("name"): k + 1 for k, sv in enumerate(scalars)}
    used_units = set()
    for sv in scalars:
        if sv.find("Integer") is not None or sv.find("Boolean") is not None:
            if sv.get("variability") == "continuous":
                sv.set("variability", "discrete")   # pythonfmu writes 'continuous', illegal for them
            if not sv.get("description") and sv.get("name") in variables:
                sv.set("description", variables[sv.get("name")].description)
            continue
        real = sv.find("Real")
        var = variables[sv.get("name")]
        if not sv.get("description") and var.description:
            sv.set("description", var.description)
        real.set("unit", var.unit)
        used_units.add(var.unit)
        if var.min is not None:
            real.set("min", _fmt(var.min))
        if var.max is not None:
            real.set("max", _fmt(var.max))
    position = list(root).index(cosim) + 1
    root.insert(position, _unit_definitions(used_units))

    structure = root.find("ModelStructure")
    for child in list(structure):
        structure.remove(child)
    outputs = ET.SubElement(structure, "Outputs")
    initial = ET.SubElement(structure, "InitialUnknowns")
    for sv in scalars:
        if sv.get("causality") != "output":
            continue
        var = variables[sv.get("name")]
        deps = " ".join(str(index_of[name]) for name in var.depends_on)
        ET.SubElement(outputs, "Unknown", index=str(index_of[sv.get("name")]), dependencies=deps)
        ET.SubElement(initial, "Unknown", index=str(index_of[sv.get("name")]))
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)
