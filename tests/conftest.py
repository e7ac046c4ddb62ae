"""Shared helpers: vehicle descriptions written as the TOML layout users write."""
from __future__ import annotations

import copy

import numpy as np
import pytest

from gnt_fmu.config import vehicle_from_dict

TABLE_6_1 = dict(a=0.05, b=0.24, L=0.25, Lh=0.20, m=16.0, I=0.537, r=0.095, m_w=0.5, I_w=0.0023, Cd=0.0, A=0.0)


def vehicle_dict(n_trailers: int, hitch_offsets=None, mu_rr=0.0, slope=(0.0, 0.0), Cd=0.0, A=0.0,
                 rho_air=1.2, g=9.81, psi=None, omega=(0.0, 0.0), model=None, **segment_overrides):
    """A raw vehicle description: Table 6.1 segments, optional per-trailer Lh list."""
    segments = []
    for i in range(n_trailers + 1):
        seg = dict(TABLE_6_1, Cd=Cd, A=A, **segment_overrides)
        if i == 0:
            seg.update(L=0.0, Lh=0.0)
        elif hitch_offsets is not None:
            seg["Lh"] = hitch_offsets[i - 1]
        segments.append(seg)
    raw = {
        "environment": {"g": g, "rho_air": rho_air},
        "terrain": {"mu_rr": mu_rr, "slope": list(slope)},
        "initial": {"x": 0.0, "y": 0.0, "psi": list(psi if psi is not None else [0.0] * (n_trailers + 1)),
                    "omega_r0": omega[0], "omega_l0": omega[1]},
        "segment": segments,
    }
    if model:
        raw["model"] = model
    return raw


def make_vehicle(n_trailers: int, **kwargs):
    return vehicle_from_dict(copy.deepcopy(vehicle_dict(n_trailers, **kwargs)))


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)



# ------------------------------------------------------------------ FMUs, built once per test run
FMU_FIXTURES = ("fmus", "pt_fmus", "driver_fmu", "lugre_fmu", "native_fmu", "native_pt_fmu")


def pytest_collection_modifyitems(items):
    """Mark every test that uses a built FMU ``fmu`` (the mutation run deselects them: an FMU carries
    its own copy of the sources)."""
    for item in items:
        if any(name in getattr(item, "fixturenames", ()) for name in FMU_FIXTURES):
            item.add_marker(pytest.mark.fmu)
@pytest.fixture(scope="session")
def fmus(tmp_path_factory):
    """GNTVehicle.fmu of G1T and G2T, the pythonfmu backend, built with the contract command."""
    from fmu_helpers import build_with_cli

    return build_with_cli(tmp_path_factory, "gnt_cli.gnt_fmu", ("G1T", "G2T"), "GNTVehicle.fmu",
                          extra=("--backend", "python"))


@pytest.fixture(scope="session")
def pt_fmus(tmp_path_factory):
    """Powertrain.fmu of husky_24V and lumped_chain, the pythonfmu backend, built with the contract command."""
    from fmu_helpers import build_with_cli

    return build_with_cli(tmp_path_factory, "gnt_cli.powertrain_fmu", ("husky_24V", "lumped_chain"), "Powertrain.fmu",
                          extra=("--backend", "python"))


@pytest.fixture(scope="session")
def driver_fmu(tmp_path_factory):
    """Driver.fmu of the default scenario's driver, the pythonfmu backend (the native one: test_native_driver.py)."""
    from cosim.scenario import load_scenario
    from fmu_packaging.recipes import build_driver

    return build_driver(load_scenario().driver, tmp_path_factory.mktemp("driver"), backend="python")


@pytest.fixture(scope="session")
def lugre_fmu(tmp_path_factory):
    """GNTVehicle.fmu (pythonfmu backend) of a G2T with LuGre slip on pavement (mu_rr 0.01)."""
    from gnt_fmu import load_vehicle
    from gnt_fmu.config import vehicle_to_dict, vehicle_toml
    from fmu_packaging.recipes import build_gnt_vehicle

    raw = vehicle_to_dict(load_vehicle("G2T"))
    raw["model"]["friction_model"] = "lugre"
    raw["terrain"].pop("lugre")
    raw["terrain"].update(surface="pavement", mu_rr=0.01)
    out = tmp_path_factory.mktemp("lugre")
    path = out / "g2t_lugre.toml"
    path.write_text(vehicle_toml(raw))
    return build_gnt_vehicle(path, out / "fmu", backend="python")


@pytest.fixture(scope="session")
def native_fmu(tmp_path_factory):
    """The native GNTVehicle.fmu of a vehicle file or preset, built once per test session:
    ``native_fmu("G2T")`` (both binaries, linux64 and win64, from the C sources in build/native/)."""
    from pathlib import Path

    from fmu_packaging.recipes import build_gnt_vehicle

    built = {}

    def build(vehicle) -> Path:
        key = str(vehicle)
        if key not in built:
            built[key] = build_gnt_vehicle(vehicle, tmp_path_factory.mktemp(f"native_{Path(key).stem}"))
        return built[key]

    return build


@pytest.fixture(scope="session")
def native_driver_fmu(tmp_path_factory):
    """The native Driver.fmu of the default scenario's driver (linux64 and win64), built once per test session."""
    from cosim.scenario import load_scenario
    from fmu_packaging.native_driver import build_native_driver

    return build_native_driver(load_scenario().driver, tmp_path_factory.mktemp("native_driver"))


@pytest.fixture(scope="session")
def native_pt_fmu(tmp_path_factory):
    """The native Powertrain.fmu of husky_24V (linux64 and win64), built once per test session."""
    from fmu_packaging.native_powertrain import build_native_powertrain

    return build_native_powertrain("husky_24V", tmp_path_factory.mktemp("native_powertrain"))
