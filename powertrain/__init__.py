"""powertrain: the electric drive of the tractor (two brushed DC motors with gearboxes,
their choppers and one battery pack) as a Python model; Powertrain.fmu packages it.

Data flows one way: :mod:`config` (TOML) -> :mod:`components` (laws) ->
:mod:`control` (allocation per step) -> :mod:`model` (states, stepping, outputs).
The names below import lazily (``from powertrain import load_powertrain``).
"""
from __future__ import annotations

from gnt_kit.lazy_exports import exported

_EXPORTS = {"Powertrain": ".config", "load_powertrain": ".config", "powertrain_from_dict": ".config",
            "PowertrainModel": ".model"}
__all__ = sorted(_EXPORTS)

__getattr__ = exported(__name__, _EXPORTS)
