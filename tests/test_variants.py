"""Scenario variants (gnt_studies/variants.py): the geared motor's inertia follows a change of the gear ratio."""
from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

from gnt_studies.variants import write_variant

BASE = Path(__file__).resolve().parents[1] / "examples" / "studies" / "short_mission.toml"
# the base's files: the skid-steer husky_G2T (tractor.drive_inertia 0.37 kg m2, its rotor through 78.71:1) on
# husky_24V (gearbox.ratio 78.71)
INERTIA_FILE, RATIO_FILE = 0.37, 78.71


def variant(tmp_path, changes) -> tuple[float, float, str]:
    """(the variant's tractor.drive_inertia [kg m2], gearbox.ratio, first line of its scenario.toml)."""
    scenario = write_variant(BASE, changes, tmp_path)
    vehicle = tomllib.loads((tmp_path / "vehicle.toml").read_text())
    powertrain = tomllib.loads((tmp_path / "powertrain.toml").read_text())
    return vehicle["tractor"]["drive_inertia"], powertrain["gearbox"]["ratio"], scenario.read_text().splitlines()[0]


def test_the_drive_inertia_scales_as_the_square_of_the_gear_ratio(tmp_path):
    inertia, ratio, header = variant(tmp_path, {"powertrain.gearbox.ratio": 100.0})
    assert ratio == 100.0
    assert inertia == pytest.approx(INERTIA_FILE * (100.0 / RATIO_FILE) ** 2, rel=1e-15)      # 0.5972 kg m2
    assert f"vehicle.tractor.drive_inertia = {inertia!r} (follows powertrain.gearbox.ratio)" in header
    inertia, _, _ = variant(tmp_path, {"powertrain.gearbox.ratio": 60.0})
    assert inertia == pytest.approx(INERTIA_FILE * (60.0 / RATIO_FILE) ** 2, rel=1e-15) and inertia < INERTIA_FILE


def test_the_files_ratio_or_an_explicit_inertia_leaves_it_as_given(tmp_path):
    inertia, _, header = variant(tmp_path / "same", {"powertrain.gearbox.ratio": RATIO_FILE})
    assert inertia == INERTIA_FILE and "follows" not in header
    inertia, ratio, header = variant(tmp_path / "explicit", {"powertrain.gearbox.ratio": 100.0,
                                                             "vehicle.tractor.drive_inertia": 0.5})
    assert (inertia, ratio) == (0.5, 100.0) and "follows" not in header
    inertia, _, _ = variant(tmp_path / "other", {"powertrain.battery.cells_parallel": 8})
    assert inertia == INERTIA_FILE
