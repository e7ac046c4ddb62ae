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
