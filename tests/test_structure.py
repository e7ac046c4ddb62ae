"""Structural invariants: A S = 0, Mbar = S^T M S symmetric positive definite, and the
numeric O(N) model against the independent sympy derivation (gnt_fmu.symbolic) for N <= 2."""
from __future__ import annotations

import numpy as np
import pytest
import sympy  # noqa: F401  (a test dependency: without it these tests must fail, not skip)

from gnt_fmu.dynamics import full_mass_matrix
from gnt_fmu.forces import static_axle_loads
from gnt_fmu.kinematics import constraint_matrix, null_space
from gnt_fmu.model import GNTModel
from gnt_crosscheck.symbolic import SymbolicGNT

from conftest import make_vehicle

HITCH_MIXES = {0: None, 1: [0.2], 2: [0.0, -0.1], 3: [0.2, 0.0, -0.1], 6: [0.2, 0.0, -0.1, 0.3, 0.0, 0.15]}


def random_state(model, rng, speed=3.0):
    x = model.initial_state()
    x[0:2] = rng.normal(size=2)
    x[model.i_psi] = rng.uniform(-np.pi, np.pi, 1)[0] + np.concatenate(([0.0], np.cumsum(rng.uniform(-1.2, 1.2, model.n_segments - 1))))
    x[model.i_nu] = rng.normal(size=2) * speed
    return x


@pytest.mark.parametrize("n", sorted(HITCH_MIXES))
def test_constraints_hold_on_null_space(n, rng):
    model = GNTModel(make_vehicle(n, hitch_offsets=HITCH_MIXES[n]))
    for _ in range(20):
        psi = random_state(model, rng)[model.i_psi]
        A = constraint_matrix(model.geometry, psi)
        S = null_space(model.geometry, psi)
        assert np.abs(A @ S).max() < 1e-12
        assert np.linalg.matrix_rank(A) == A.shape[1] - 2      # S spans the whole null space


@pytest.mark.parametrize("n", sorted(HITCH_MIXES))
def test_reduced_mass_matrix_is_spd_and_projected(n, rng):
    vehicle = make_vehicle(n, hitch_offsets=HITCH_MIXES[n])
    model = GNTModel(vehicle)
    for _ in range(20):
        x = random_state(model, rng)
        psi = x[model.i_psi]
        M = full_mass_matrix(vehicle, psi)
        assert np.abs(M - M.T).max() < 1e-14
        S = null_space(model.geometry, psi)
        Mbar = model.evaluate(x, np.zeros(6)).Mbar
        assert np.abs(Mbar - Mbar.T).max() < 1e-14
        assert np.linalg.eigvalsh(Mbar).min() > 0
        assert np.abs(S.T @ M @ S - Mbar).max() < 1e-12 * np.abs(Mbar).max()


def independent_axle_loads(vehicle) -> np.ndarray:
    """Static axle loads from the force and moment balances solved as one linear system.

    Unknowns R_0..R_N (axle reactions) and H_1..H_N (upward hitch force on trailer i).
    Trailer i: R_i + H_i - W_i - H_{i+1} = 0 and, about its axle,
    H_i L_i - m_i g a_i + H_{i+1} Lh_{i+1} = 0. Tractor: R_0 - W_0 - H_1 = 0.
    """
    segs, g = vehicle.segments, vehicle.environment.g
    n = len(segs)
    A = np.zeros((2 * n - 1, 2 * n - 1))
    rhs = np.zeros(2 * n - 1)
    R = lambda i: i                      # noqa: E731
    H = lambda i: n - 1 + i              # noqa: E731  (i = 1..N)
    for i, s in enumerate(segs):
        A[i, R(i)] = 1.0
        rhs[i] = (s.m + 2 * s.m_w) * g
        if i > 0:
            A[i, H(i)] = 1.0
            A[n - 1 + i, H(i)] = s.L
            rhs[n - 1 + i] = s.m * g * s.a
        if i + 1 < n:
            A[i, H(i + 1)] = -1.0
            if i > 0:
                A[n - 1 + i, H(i + 1)] = segs[i + 1].Lh
    return np.linalg.solve(A, rhs)[:n]


def varied_vehicle(n):
    """Every segment different (a, b, r, L, Lh, masses), with drag, rolling resistance and slope."""
    from conftest import vehicle_dict
    from gnt_fmu.config import vehicle_from_dict

    raw = vehicle_dict(n, mu_rr=[0.02, 0.03, 0.015][: n + 1], slope=(0.03, -0.02), Cd=1.0, A=0.5)
    for i, seg in enumerate(raw["segment"]):
        seg.update(a=[0.05, -0.04, 0.1][i], b=[0.24, 0.3, 0.2][i], r=[0.095, 0.12, 0.08][i],
                   m=[16.0, 22.0, 9.0][i], I=[0.537, 0.9, 0.3][i], m_w=[0.5, 0.8, 0.3][i],
                   I_w=[0.0023, 0.006, 0.001][i], Cd=[1.0, 0.6, 0.4][i], A=[0.5, 0.3, 0.2][i])
        if i:
            seg.update(L=[0.25, 0.5][i - 1], Lh=[0.2, -0.1][i - 1])
    return vehicle_from_dict(raw)


@pytest.fixture(scope="module")
def symbolic_pairs():
    pairs = []
    vehicles = [make_vehicle(0, mu_rr=0.02, slope=(0.03, -0.02), Cd=1.0, A=0.5),
                make_vehicle(1, mu_rr=0.02, slope=(0.03, -0.02), Cd=1.0, A=0.5, hitch_offsets=[0.0]),
                varied_vehicle(1), varied_vehicle(2)]
    for vehicle in vehicles:
        slope_cos = 1.0 / np.sqrt(1 + 0.03 ** 2 + 0.02 ** 2)
        loads = independent_axle_loads(vehicle)
        assert np.allclose(loads, static_axle_loads(vehicle), rtol=1e-12)
        sym = SymbolicGNT(vehicle.segments, g=vehicle.environment.g, rho_air=vehicle.environment.rho_air,
                          slope=vehicle.terrain.slope, mu_rr=vehicle.terrain.mu_rr,
                          wheel_normal_loads=0.5 * loads * slope_cos,
                          eps_drag=vehicle.options.v_eps_drag, eps_roll=vehicle.options.v_eps_roll)
        pairs.append((GNTModel(vehicle), sym))
    return pairs


def test_numeric_matches_symbolic(symbolic_pairs, rng):
    """Full M(q), Mbar, Cbar and the whole right-hand side agree with the sympy derivation."""
    for model, sym in symbolic_pairs:
        for _ in range(10):
            x = random_state(model, rng)
            q, nu = x[:model.i_nu.start], x[model.i_nu]
            assert np.abs(sym.mass_matrix(q) - full_mass_matrix(model.vehicle, x[model.i_psi])).max() < 1e-12
            Mbar_s, Cbar_s = sym.reduced(q, nu)
            ev = model.evaluate(x, np.array([0.3, -0.2, 0, 0, 0, 0]))
            assert np.abs(Mbar_s - ev.Mbar).max() < 1e-12
            assert np.abs(Cbar_s - ev.Cbar).max() < 1e-12 * max(1.0, np.abs(Cbar_s).max())
            xdot_s = sym.rhs(0.0, x[:model.i_nu.stop], 0.3, -0.2)
            xdot_n = model.rhs(0.0, x, np.array([0.3, -0.2, 0, 0, 0, 0]))[:model.i_nu.stop]
            assert np.abs(xdot_s - xdot_n).max() < 1e-11 * max(1.0, np.abs(xdot_s).max())


def test_coriolis_term_of_offset_com_is_present():
    """Unicycle with a != 0: Cbar = K0^T (m a w v, -m a w^2) (the notes' trap), not zero."""
    model = GNTModel(make_vehicle(0))
    x = model.initial_state()
    x[model.i_nu] = (3.0, 1.0)
    ev = model.evaluate(x, np.zeros(6))
    w, v = ev.twists.w[0], ev.twists.v[0]
    m_a = 16.0 * 0.05
    K0 = ev.twists.K[0]
    assert np.allclose(ev.Cbar, K0.T @ np.array([m_a * w * v, -m_a * w * w]), rtol=1e-14)
    assert np.abs(ev.Cbar).max() > 0.01
