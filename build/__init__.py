"""FMU build recipes of gnt-fmu (importable as ``gnt_fmu_build``).

``build_gnt_vehicle(vehicle_file, out_dir)`` builds ``GNTVehicle.fmu``; the
command ``gnt-fmu build VEHICLE.toml -o DIR`` calls it.
"""
from .gnt_vehicle import build_gnt_vehicle

__all__ = ["build_gnt_vehicle"]
