"""Declarations every model shares: a file key (unit, rule, bounds, description) and an FMU variable.

A model declares each key of its configuration file once, as a :class:`Key`; its
validation reads the rule, its FMU parameters (unit, min, max, description) and
its documentation read the rest (``Key.variable``). Inputs and outputs are
declared as :class:`Variable` directly.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Variable:
    """A scalar variable: SI unit (FMI spelling), description, physical bounds.

    ``depends_on`` (outputs only): the inputs with direct feedthrough, for the
    model description's output dependencies; states depend on no input directly.
    """

    name: str
    unit: str
    description: str
    min: float | None = None
    max: float | None = None
    depends_on: tuple[str, ...] = ()


@dataclass(frozen=True)
class Key:
    """One scalar key of a configuration file: SI unit (FMI spelling), rule, bounds, description.

    ``rule``: what validation enforces, 'finite', '> 0', '>= 0', 'fraction'
    (0 < x <= 1) or 'unit' (0 <= x <= 1); ``min``/``max``: the physical bounds
    an FMU parameter set beyond is an input error (``max`` is enforced by
    validation where the model says so); ``field``: the attribute of the
    model's record the key fills, where its name differs from the key's.
    """

    unit: str
    rule: str
    max: float
    description: str
    min: float | None = 0.0
    field: str = ""

    def variable(self, path: str, description: str | None = None) -> Variable:
        """The FMU parameter of this key at ``path`` (e.g. ``segment[2].m``)."""
        return Variable(path, self.unit, self.description if description is None else description,
                        min=self.min, max=self.max)


# The embedded integrator's tolerances, parameters of every FMU that integrates (GNTVehicle, Powertrain).
INTEGRATOR = {"rtol": Key("1", "> 0", 1.0, "relative tolerance of the integration"),
              "atol": Key("1", "> 0", 1e3, "absolute tolerance of the integration")}


def integrator_parameters(method: str) -> list[Variable]:
    """``integrator.rtol`` and ``integrator.atol`` of an FMU whose solver is ``method`` (for the description)."""
    rtol, atol = INTEGRATOR["rtol"], INTEGRATOR["atol"]
    return [rtol.variable("integrator.rtol", f"{rtol.description} ({method}; the master's tolerance is used "
                                             "when it is tighter)"),
            atol.variable("integrator.atol")]
