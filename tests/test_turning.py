"""Turning manoeuvres against an independent derivation (sympy, gnt_fmu.symbolic), and the
steady behaviour the m*a*w^2 / m*a*v*w terms produce (notes, "A trap")."""
from __future__ import annotations

import numpy as np
import pytest
import sympy  # noqa: F401  (a test dependency: without it these tests must fail, not skip)
from scipy.integrate import solve_ivp

from gnt_fmu.integration import Tolerances
from gnt_fmu.simulation import simulate
from gnt_crosscheck.symbolic import SymbolicGNT

from conftest import make_vehicle


@pytest.mark.parametrize("n", [0, 1, 2])
def test_differential_torque_turn_matches_symbolic_model(n):
    vehicle = make_vehicle(n, hitch_offsets=[0.2, -0.1][:n] or None)
    sym = SymbolicGNT(vehicle.segments, g=vehicle.environment.g)
    res = simulate(vehicle, 0.10, 0.11, t_end=25.0, dt_out=0.5, tolerances=Tolerances(rtol=1e-11, atol=1e-12))
    state0 = np.zeros(sym.nq + 2)
    sol = solve_ivp(lambda t, s: sym.rhs(t, s, 0.10, 0.11), (0, 25.0), state0, method="DOP853",
                    rtol=1e-11, atol=1e-12, t_eval=res.time)
    assert np.abs(sol.y[0] - res["x0"]).max() < 1e-7
    assert np.abs(sol.y[1] - res["y0"]).max() < 1e-7
    for i in range(n + 1):
        assert np.abs(sol.y[2 + i] - res[f"psi{i}"]).max() < 1e-7
    assert np.abs(res["psi0"][-1]) > 0.5          # it really turned (to the right: tau_l > tau_r)
    assert res["y0"][-1] < -0.5


def test_unicycle_yaw_rate_follows_offset_com_balance():
    """Tractor alone, CoM ahead of the axle: with a torque difference the yaw rate does not grow
    without bound but tends to Gamma / (m a v) (yaw balance I w' + m a v w = Gamma)."""
    vehicle = make_vehicle(0)
    res = simulate(vehicle, 0.11, 0.10, t_end=60.0, dt_out=1.0)
    gamma = (0.11 - 0.10) * 0.24 / 0.095          # yaw moment of the torque difference [N m]
    m_a = 16.0 * 0.05
    w, v = res["w0"], res["v0"]
    late = res.time > 30
    assert np.allclose(w[late], gamma / (m_a * v[late]), rtol=0.02)
    assert w[-1] < 0.5 * w[res.time == 5][0]       # decays as speed grows
