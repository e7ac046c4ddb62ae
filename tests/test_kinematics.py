"""The simulated motion reproduces the classical N-trailer kinematics u_i = J_i(beta_i) u_{i-1}
(notes), checked from the sampled trajectory alone (finite differences of positions and headings)."""
from __future__ import annotations

import numpy as np

from gnt_fmu.integration import Tolerances
from gnt_fmu.simulation import simulate

from conftest import make_vehicle


def test_trailers_follow_classical_gnt_kinematics():
    hitches = [0.2, 0.0, -0.1]          # off-axle behind, on-axle, off-axle in front
    vehicle = make_vehicle(3, hitch_offsets=hitches, mu_rr=0.02)
    dt = 1e-3
    res = simulate(vehicle, "0.6 + 0.2*np.sin(0.5*t)", "0.6 - 0.2*np.sin(0.5*t)", t_end=12.0, dt_out=dt,
                   tolerances=Tolerances(rtol=1e-11, atol=1e-12))
    assert res.completed
    n = 4
    L, Lh = [0.25] * n, [0.0] + hitches
    psi = np.column_stack([res[f"psi{i}"] for i in range(n)])
    P = np.stack([np.column_stack((res[f"x{i}"], res[f"y{i}"])) for i in range(n)], axis=1)
    # central differences (error ~ dt^2 * third derivative)
    w = (psi[2:] - psi[:-2]) / (2 * dt)
    Pdot = (P[2:] - P[:-2]) / (2 * dt)
    t_hat = np.stack((np.cos(psi[1:-1]), np.sin(psi[1:-1])), axis=-1)
    n_hat = np.stack((-np.sin(psi[1:-1]), np.cos(psi[1:-1])), axis=-1)
    v = np.einsum("kid,kid->ki", Pdot, t_hat)
    lateral = np.einsum("kid,kid->ki", Pdot, n_hat)
    assert np.abs(lateral).max() < 1e-5 * np.abs(v).max()            # no side slip at any axle
    assert np.abs(w[:, 0] - res["w0"][1:-1]).max() < 1e-5
    beta = psi[1:-1, :-1] - psi[1:-1, 1:]
    for i in range(1, n):
        cb, sb = np.cos(beta[:, i - 1]), np.sin(beta[:, i - 1])
        w_expected = -(Lh[i] / L[i]) * cb * w[:, i - 1] + sb / L[i] * v[:, i - 1]
        v_expected = Lh[i] * sb * w[:, i - 1] + cb * v[:, i - 1]
        assert np.abs(w[:, i] - w_expected).max() < 1e-5
        assert np.abs(v[:, i] - v_expected).max() < 1e-5
    # the manoeuvre really articulates every joint
    assert np.abs(beta).max(axis=0).min() > 0.05


def test_hitch_points_coincide():
    """The hitch of trailer i, reached from either body, is one point (holonomic, to round-off)."""
    vehicle = make_vehicle(2, hitch_offsets=[0.2, -0.1])
    res = simulate(vehicle, 0.7, 0.5, t_end=5.0, dt_out=0.1)
    for i, (L, Lh) in enumerate(((0.25, 0.2), (0.25, -0.1)), start=1):
        from_front = np.column_stack((res[f"x{i-1}"] - Lh * np.cos(res[f"psi{i-1}"]),
                                      res[f"y{i-1}"] - Lh * np.sin(res[f"psi{i-1}"])))
        from_back = np.column_stack((res[f"x{i}"] + L * np.cos(res[f"psi{i}"]),
                                     res[f"y{i}"] + L * np.sin(res[f"psi{i}"])))
        assert np.abs(from_front - from_back).max() < 1e-12
