"""powertrain: the electric drive of the tractor (two brushed DC motors with gearboxes,
their choppers and one battery pack) as a Python model and as Powertrain.fmu.

Data flows one way: :mod:`config` (TOML) -> :mod:`components` (laws) ->
:mod:`control` (allocation per step) -> :mod:`model` (states, stepping, outputs).
"""
from .config import Powertrain, load_powertrain, powertrain_from_dict
from .model import PowertrainModel

__all__ = ["Powertrain", "PowertrainModel", "load_powertrain", "powertrain_from_dict"]
