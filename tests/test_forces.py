"""The static normal loads of the chain (gnt_fmu.forces.static_axle_loads) are proportional to g: the
sign check of the vehicle file calls them per unit g."""
from __future__ import annotations

import numpy as np

from conftest import make_vehicle
from gnt_fmu.forces import static_axle_loads


def test_axle_loads_per_unit_g():
    vehicle = make_vehicle(2, hitch_offsets=[0.2, -0.1])
    loads = static_axle_loads(vehicle)
    np.testing.assert_allclose(static_axle_loads(vehicle, g=1.0), loads / vehicle.environment.g, rtol=1e-14)
    np.testing.assert_allclose(static_axle_loads(vehicle, g=2.0 * vehicle.environment.g), 2.0 * loads, rtol=1e-14)
    weight = sum(s.m + 2 * s.m_w for s in vehicle.segments) * vehicle.environment.g   # vertical balance
    assert np.isclose(loads.sum(), weight, rtol=1e-13)
