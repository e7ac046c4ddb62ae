"""gnt_fmu: exact nonholonomic dynamics of a differential-drive tractor pulling N trailers.

Mechanics (kinematics, dynamics, forces, terrain, slip, power) and their
integration (:mod:`integration`, :mod:`simulation`). Data flows one way:
:mod:`config` (vehicle file) -> :mod:`model` (rhs) -> :mod:`simulation`
(integration, results) -> :mod:`results`.

The names below import lazily (``from gnt_fmu import load_vehicle``), so that
importing one module of the package loads only what that module needs.
"""
from __future__ import annotations

from gnt_kit.lazy_exports import exported

_EXPORTS = {"ConfigError": ".config", "Vehicle": ".config", "load_vehicle": ".config",
            "preset_path": ".config", "vehicle_from_dict": ".config", "GNTModel": ".model",
            "INPUT_NAMES": ".model", "ENERGY_NAMES": ".model", "SlipGNTModel": ".slip", "model_for": ".slip"}
__all__ = sorted(_EXPORTS)
__version__ = "0.1.0"

__getattr__ = exported(__name__, _EXPORTS)
