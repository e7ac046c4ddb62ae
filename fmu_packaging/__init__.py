"""FMU packaging: the recipes of GNTVehicle.fmu, Powertrain.fmu and Driver.fmu, the model-description
writer, the guarded slave base and the three slaves, the native GNTVehicle build (``native_build``,
``native_data``, ``native_toolchain``). The C sources (the shim, the native FMUs) are in ``build/``.

``from fmu_packaging import build_gnt_vehicle`` works; the import is lazy, so an FMU that ships a slave of
this package does not ship the recipes.
"""
from __future__ import annotations

from gnt_kit.lazy_exports import exported

_EXPORTS = {"BuildError": ".recipes", "build_driver": ".recipes", "build_gnt_vehicle": ".recipes",
            "build_powertrain": ".recipes"}
__all__ = sorted(_EXPORTS)

__getattr__ = exported(__name__, _EXPORTS)
