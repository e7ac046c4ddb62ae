"""gnt_fmu: exact nonholonomic dynamics of a differential-drive tractor pulling N trailers.

Data flows one way: :mod:`config` (vehicle file) -> :mod:`model` (rhs) ->
:mod:`simulation` (integration, results) -> :mod:`results` / :mod:`plots`.
"""
from .config import ConfigError, Vehicle, load_vehicle, preset_path, vehicle_from_dict
from .model import ENERGY_NAMES, INPUT_NAMES, GNTModel
from .slip import SlipGNTModel, model_for

__all__ = ["ConfigError", "Vehicle", "load_vehicle", "preset_path", "vehicle_from_dict",
           "GNTModel", "SlipGNTModel", "model_for", "INPUT_NAMES", "ENERGY_NAMES"]
__version__ = "0.1.0"
