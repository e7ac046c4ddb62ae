"""The one writer of every FMU's modelDescription.xml (both backends, Co-Simulation and Model Exchange).

The variables of an FMU (name, value reference, type, causality, variability,
initial, start) are its slave's, as registered by the slave class; units,
bounds, descriptions and output dependencies come from the variable table
(:mod:`gnt_kit.variables` declarations). :func:`describe` writes the whole
description from those two, so the pythonfmu build and a native build of the
same file give the same variables; a native FMU adds the ``<ModelExchange>``
element with its continuous states and their derivatives. ``fmpy.validation``
finds no problem in either.
"""
from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, replace

# base-unit exponents of every unit the variable table uses
BASE_UNITS = {
    "1": {},
    "s": {"s": 1},
    "m": {"m": 1},
    "m2": {"m": 2},
    "rad": {"rad": 1},
    "rad/s": {"rad": 1, "s": -1},
    "rad/s2": {"rad": 1, "s": -2},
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
    "1/s": {"s": -1},                                     # the native Powertrain's state derivatives
    "A/s": {"A": 1, "s": -1},
    "V/s": {"kg": 1, "m": 2, "s": -4, "A": -1},
}


def _unit_definitions(units: set[str]) -> ET.Element:
    node = ET.Element("UnitDefinitions")
    for unit in sorted(units):
        element = ET.SubElement(node, "Unit", name=unit)
        ET.SubElement(element, "BaseUnit", {k: str(v) for k, v in BASE_UNITS[unit].items()})
    return node


def _fmt(value: float) -> str:
    return repr(float(value))


@dataclass(frozen=True)
class Scalar:
    """One ScalarVariable as the slave registers it (``start``: the attribute's text, None for none;
    ``derivative``: for a state derivative, the 1-based index of its state)."""

    name: str
    vr: int
    type: str                     # "Real", "Integer" or "Boolean"
    causality: str
    variability: str
    initial: str | None = None
    start: str | None = None
    description: str = ""
    derivative: int | None = None


@dataclass(frozen=True)
class ModelExchange:
    """What a native FMU's ``<ModelExchange>`` declares: its continuous states (in state-vector order,
    as Scalars of causality local), their derivatives, the number of event indicators."""

    states: tuple
    derivatives: tuple
    event_indicators: int = 0
    directional_derivatives: bool = False


def start_text(value: float) -> str:
    """pythonfmu's text of a Real start value (``f"{value:.16g}"``), so both backends write the same."""
    return f"{float(value):.16g}"


def slave_scalars(inputs=(), outputs=(), booleans=(), integers=(), parameters=(), start=None) -> list[Scalar]:
    """The variables of a project FMU in value-reference order: what
    :meth:`fmu_packaging.slave_base.ProjectSlave._register_all` registers and the native builds declare (the
    one definition of the order). ``inputs``, ``outputs``, ``parameters``: Variables (an output may be a
    name); ``booleans``, ``integers``: (name, text) outputs; ``start(name)``: a parameter's start value."""
    scalars = [Scalar(v.name, vr, "Real", "input", "continuous", None, start_text(0.0), v.description)
               for vr, v in enumerate(inputs)]
    for v in outputs:
        scalars.append(Scalar(v if isinstance(v, str) else v.name, len(scalars), "Real", "output", "continuous",
                              "calculated"))
    for kind, named in (("Boolean", booleans), ("Integer", integers)):
        scalars += [Scalar(name, len(scalars) + k, kind, "output", "discrete", "calculated")
                    for k, (name, _) in enumerate(named)]
    for var in parameters:
        scalars.append(Scalar(var.name, len(scalars), "Real", "parameter", "fixed", "exact",
                              start_text(start(var.name)), var.description))
    return scalars


def scalars_from_xml(xml_text: bytes) -> list[Scalar]:
    """The ScalarVariables of a model description (pythonfmu's, before :func:`describe` completes it)."""
    out = []
    for sv in ET.fromstring(xml_text).find("ModelVariables").findall("ScalarVariable"):
        typed = next(iter(sv))
        variability = sv.get("variability")
        if typed.tag in ("Integer", "Boolean") and variability == "continuous":
            variability = "discrete"              # pythonfmu writes 'continuous', illegal for them
        out.append(Scalar(sv.get("name"), int(sv.get("valueReference")), typed.tag, sv.get("causality"),
                          variability, sv.get("initial"), typed.get("start"), sv.get("description") or ""))
    return out


def describe(scalars, variables: dict, *, model_identifier: str, guid: str, description: str,
             generation_tool: str, generated: str, default_experiment: dict, needs_execution_tool: bool,
             model_exchange: ModelExchange | None = None) -> bytes:
    """The whole modelDescription.xml.

    ``scalars``: the FMU's variables in value-reference order (:class:`Scalar`);
    ``variables``: name -> :class:`gnt_kit.variables.Variable` for every Real
    (units, bounds, dependencies) and the descriptions of the others;
    ``default_experiment``: startTime, stopTime, stepSize, tolerance.
    """
    scalars = [_completed(sc, variables) for sc in scalars]
    states = list(model_exchange.states) if model_exchange else []
    derivatives = list(model_exchange.derivatives) if model_exchange else []
    everything = scalars + states + derivatives
    index_of = {sc.name: k + 1 for k, sc in enumerate(everything)}
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "2.0", "modelName": model_identifier, "guid": guid, "description": description,
        "author": "gnt-fmu", "generationTool": generation_tool, "generationDateAndTime": generated,
        # names such as segment[0].m follow the vehicle file's key paths (0-based): declare them flat, so
        # importers do not read them as 1-based arrays or buses
        "variableNamingConvention": "flat",
        "numberOfEventIndicators": str(model_exchange.event_indicators if model_exchange else 0)})
    common = {"modelIdentifier": model_identifier, "needsExecutionTool": _bool(needs_execution_tool),
              "canBeInstantiatedOnlyOncePerProcess": "false", "canNotUseMemoryManagementFunctions": "true",
              "canGetAndSetFMUstate": "true", "canSerializeFMUstate": "true",
              "providesDirectionalDerivative": _bool(bool(model_exchange and
                                                          model_exchange.directional_derivatives))}
    if model_exchange:
        ET.SubElement(root, "ModelExchange", {**common, "completedIntegratorStepNotNeeded": "true"})
    ET.SubElement(root, "CoSimulation", {**common, "canHandleVariableCommunicationStepSize": "true",
                                         "canInterpolateInputs": "false", "maxOutputDerivativeOrder": "0"})
    units = {variables[sc.name].unit for sc in everything if sc.type == "Real" and sc.name in variables}
    root.append(_unit_definitions(units))
    categories = ET.SubElement(root, "LogCategories")
    for name, text in LOG_CATEGORIES:
        ET.SubElement(categories, "Category", name=name, description=text)
    ET.SubElement(root, "DefaultExperiment", {k: _number_text(v) for k, v in default_experiment.items()})
    model_variables = ET.SubElement(root, "ModelVariables")
    for sc in everything:
        model_variables.append(_scalar_element(sc, variables.get(sc.name)))
    structure = ET.SubElement(root, "ModelStructure")
    outputs = [sc for sc in scalars if sc.causality == "output"]
    node = ET.SubElement(structure, "Outputs")
    for sc in outputs:
        deps = " ".join(str(index_of[name]) for name in variables[sc.name].depends_on) \
            if sc.name in variables else ""
        ET.SubElement(node, "Unknown", index=str(index_of[sc.name]), dependencies=deps)
    if derivatives:
        node = ET.SubElement(structure, "Derivatives")
        for sc in derivatives:
            ET.SubElement(node, "Unknown", index=str(index_of[sc.name]))
    node = ET.SubElement(structure, "InitialUnknowns")       # FMI 2.0 section 2.2.8: in index order
    calculated_states = [sc for sc in states if sc.initial in ("approx", "calculated")]
    for sc in sorted(outputs + calculated_states + derivatives, key=lambda sc: index_of[sc.name]):
        ET.SubElement(node, "Unknown", index=str(index_of[sc.name]))
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


LOG_CATEGORIES = (("logStatusWarning", "Log messages with fmi2Warning status."),
                  ("logStatusDiscard", "Log messages with fmi2Discard status."),
                  ("logStatusError", "Log messages with fmi2Error status."),
                  ("logStatusFatal", "Log messages with fmi2Fatal status."),
                  ("logAll", "Log all messages."))


def _bool(value: bool) -> str:
    return "true" if value else "false"


def _number_text(value) -> str:
    return repr(float(value)) if isinstance(value, float) else str(value)


def _completed(sc: Scalar, variables: dict) -> Scalar:
    var = variables.get(sc.name)
    return replace(sc, description=sc.description or (var.description if var else ""))


def _scalar_element(sc: Scalar, var) -> ET.Element:
    attributes = {"name": sc.name, "valueReference": str(sc.vr)}
    if sc.description:
        attributes["description"] = sc.description
    attributes.update(causality=sc.causality, variability=sc.variability)
    if sc.initial:
        attributes["initial"] = sc.initial
    element = ET.Element("ScalarVariable", attributes)
    typed = {} if sc.start is None else {"start": sc.start}
    if sc.type == "Real":
        if sc.derivative is not None:
            typed["derivative"] = str(sc.derivative)
        if var is not None:
            typed["unit"] = var.unit
            if var.min is not None:
                typed["min"] = _fmt(var.min)
            if var.max is not None:
                typed["max"] = _fmt(var.max)
    ET.SubElement(element, sc.type, typed)
    return element
