"""Self-consistency tests of the symbolic GNT derivation (gnt_fmu.symbolic)."""

from __future__ import annotations

import os
import sys

import numpy as np
import pytest
from scipy.integrate import solve_ivp

sys.path.insert(0, os.path.abspath(os.path.join(os.path.dirname(__file__), os.pardir)))

from gnt_crosscheck.symbolic import SymbolicGNT  # noqa: E402

# Table 6.1 parameters (identical for every segment)
TABLE_6_1 = dict(a=0.05, b=0.24, L=0.25, Lh=0.20, m=16.0, I=0.537, r=0.095,
                 m_w=0.5, I_w=0.0023, Cd=0.0, A=0.0)


class Seg:
    """Attribute-style segment (the API must accept objects and dicts)."""

    def __init__(self, **kw):
        self.__dict__.update(kw)


def table_segments(N):
    return [dict(TABLE_6_1) for _ in range(N + 1)]


def mixed_segments():
    """Tractor + on-axle trailer (Lh = 0) + trailer hitched ahead of the axle (Lh < 0)."""
    segs = [Seg(**TABLE_6_1), Seg(**{**TABLE_6_1, "Lh": 0.0, "L": 0.4, "a": -0.03}),
            dict(TABLE_6_1, Lh=-0.1, L=0.3, m=9.0, I=0.2, b=0.2, r=0.08)]
    return segs


_CACHE = {}


def model(key):
    if key not in _CACHE:
        if key == "mixed":
            _CACHE[key] = SymbolicGNT(mixed_segments())
        else:
            _CACHE[key] = SymbolicGNT(table_segments(key))
    return _CACHE[key]


CASES = [0, 1, 2, "mixed"]


def random_q(m, rng):
    return rng.uniform(-np.pi, np.pi, m.nq)


@pytest.mark.parametrize("key", CASES)
def test_dimensions(key):
    m = model(key)
    N = m.N
    assert m.nq == 3 + N + 2 * (N + 1)
    q = np.zeros(m.nq)
    assert m.mass_matrix(q).shape == (m.nq, m.nq)
    assert m.coriolis(q, np.ones(m.nq)).shape == (m.nq,)
    assert m.constraint_matrix(q).shape == (3 * (N + 1), m.nq)
    assert m.null_space(q).shape == (m.nq, 2)
    Mb, Cb = m.reduced(q, [1.0, 2.0])
    assert Mb.shape == (2, 2) and Cb.shape == (2,)
    assert m.rhs(0.0, np.zeros(m.nq + 2), 0.0, 0.0).shape == (m.nq + 2,)
    assert m.derivation_time_s > 0.0


@pytest.mark.parametrize("key", CASES)
def test_mass_matrix_spd(key):
    m = model(key)
    rng = np.random.default_rng(1)
    for _ in range(5):
        M = m.mass_matrix(random_q(m, rng))
        np.testing.assert_allclose(M, M.T, rtol=0, atol=1e-13)
        assert np.linalg.eigvalsh(M).min() > 1e-4


@pytest.mark.parametrize("key", CASES)
def test_null_space_annihilates_constraints(key):
    m = model(key)
    rng = np.random.default_rng(2)
    for _ in range(10):
        q = random_q(m, rng)
        A, S = m.constraint_matrix(q), m.null_space(q)
        assert np.max(np.abs(A @ S)) < 1e-12
        # S has full column rank and A has full row rank: S spans the null space
        assert np.linalg.matrix_rank(S) == 2
        assert np.linalg.matrix_rank(A) == m.nq - 2


@pytest.mark.parametrize("key", [0, 1])
def test_null_space_symbolic(key):
    assert model(key).check_null_space_symbolic()


@pytest.mark.parametrize("key", CASES)
def test_bbar_identity(key):
    np.testing.assert_array_equal(model(key).Bbar, np.eye(2))


def test_unicycle_mass_matrix_hand_derived():
    """N = 0: M for a != 0 (eq. 4.15 plus the m a couplings it omits)."""
    p = TABLE_6_1
    m = model(0)
    psi = 0.7
    q = np.array([1.3, -0.4, psi, 0.2, -1.1])
    M = m.mass_matrix(q)
    mt = p["m"] + 2 * p["m_w"]
    E = np.zeros((5, 5))
    E[0, 0] = E[1, 1] = mt
    E[0, 2] = E[2, 0] = -p["m"] * p["a"] * np.sin(psi)
    E[1, 2] = E[2, 1] = p["m"] * p["a"] * np.cos(psi)
    E[2, 2] = p["I"] + p["m"] * p["a"] ** 2 + 2 * p["m_w"] * p["b"] ** 2
    E[3, 3] = E[4, 4] = p["I_w"]
    np.testing.assert_allclose(M, E, rtol=0, atol=1e-13)


def test_unicycle_a_zero_diagonal():
    """With a = 0 the x, y entries are m + 2 m_w and there are no x/y-psi couplings."""
    m0 = SymbolicGNT([dict(TABLE_6_1, a=0.0)])
    M = m0.mass_matrix(np.array([0.0, 0.0, 1.1, 0.0, 0.0]))
    mt = TABLE_6_1["m"] + 2 * TABLE_6_1["m_w"]
    assert M[0, 0] == pytest.approx(mt, abs=1e-13)
    assert M[1, 1] == pytest.approx(mt, abs=1e-13)
    assert abs(M[0, 2]) < 1e-14 and abs(M[1, 2]) < 1e-14 and abs(M[0, 1]) < 1e-14


def test_unicycle_reduced_hand_derived():
    """N = 0 reduced dynamics vs. the classical result in (v, w):
    m_t vdot - m a w^2 = F,  I_t wdot + m a v w = Gamma."""
    p = TABLE_6_1
    m = model(0)
    r, b, a = p["r"], p["b"], p["a"]
    G = np.array([[r / 2, r / 2], [r / (2 * b), -r / (2 * b)]])  # (v, w) = G (omega_r, omega_l)
    mt = p["m"] + 2 * p["m_w"]
    It = p["I"] + p["m"] * a ** 2 + 2 * p["m_w"] * b ** 2
    om = np.array([3.0, 2.0])
    vv, ww = G @ om
    Mb, Cb = m.reduced(np.array([0.3, 0.1, 0.9, 0.0, 0.0]), om)
    np.testing.assert_allclose(Mb, G.T @ np.diag([mt, It]) @ G + p["I_w"] * np.eye(2), atol=1e-13)
    np.testing.assert_allclose(Cb, G.T @ np.array([-p["m"] * a * ww ** 2, p["m"] * a * vv * ww]),
                               atol=1e-13)


@pytest.mark.parametrize("key", [1, "mixed"])
def test_coriolis_against_finite_differences(key):
    """C = Mdot qdot - 1/2 d/dq (qdot^T M qdot), evaluated by central differences."""
    m = model(key)
    rng = np.random.default_rng(3)
    q, qd = random_q(m, rng), rng.normal(size=m.nq)
    h = 1e-6
    Mdot = (m.mass_matrix(q + h * qd) - m.mass_matrix(q - h * qd)) / (2 * h)
    grad = np.array([(qd @ m.mass_matrix(q + h * e) @ qd - qd @ m.mass_matrix(q - h * e) @ qd) / (2 * h)
                     for e in np.eye(m.nq)])
    C_fd = Mdot @ qd - 0.5 * grad
    np.testing.assert_allclose(m.coriolis(q, qd), C_fd, rtol=0, atol=1e-7 * (1 + np.abs(C_fd).max()))


@pytest.mark.parametrize("key", [1, "mixed"])
def test_projection_matches_lagrange_multipliers(key):
    """Reduced acceleration equals the full-space solution with constraint forces A^T lambda."""
    m = model(key)
    rng = np.random.default_rng(4)
    q, v = random_q(m, rng), np.array([2.5, -1.0])
    tau = np.array([0.7, -0.3])
    S = m.null_space(q)
    qd = S @ v
    M, C, A = m.mass_matrix(q), m.coriolis(q, qd), m.constraint_matrix(q)
    h = 1e-6
    Adot = (m.constraint_matrix(q + h * qd) - m.constraint_matrix(q - h * qd)) / (2 * h)
    B = np.zeros((m.nq, 2))
    B[m.idx_phi_r[0], 0] = B[m.idx_phi_l[0], 1] = 1.0
    nc = A.shape[0]
    K = np.block([[M, -A.T], [A, np.zeros((nc, nc))]])
    sol = np.linalg.solve(K, np.concatenate([B @ tau - C, -Adot @ qd]))
    qdd_full = sol[: m.nq]
    xdot = m.rhs(0.0, np.concatenate([q, v]), *tau)
    np.testing.assert_allclose(xdot[: m.nq], qd, atol=1e-13)
    vdot = xdot[m.nq:]
    qdd_red = S @ vdot + m.null_space_dot(q, v) @ v
    np.testing.assert_allclose(qdd_red, qdd_full, rtol=0, atol=1e-6 * (1 + np.abs(qdd_full).max()))


def _simulate(m, v0, T=10.0):
    x0 = np.concatenate([np.zeros(m.nq), v0])
    return solve_ivp(m.rhs, (0.0, T), x0, args=(0.0, 0.0), method="DOP853",
                     rtol=1e-10, atol=1e-12, dense_output=False)


def test_energy_conservation_g1t():
    """G1T, no torque, no forces, turning start: kinetic energy is conserved."""
    m = model(1)
    sol = _simulate(m, np.array([3.0, 2.0]))
    assert sol.success
    nq = m.nq
    E = np.array([m.kinetic_energy(x[:nq], x[nq:]) for x in sol.y.T])
    assert np.max(np.abs(E / E[0] - 1.0)) < 1e-8
    # it really turned (the trailer swung around), so Coriolis terms mattered
    assert abs(sol.y[m.idx_psi[0], -1]) > 1.0
    assert np.ptp(sol.y[m.nq]) > 1e-3  # wheel rates are not constant


def test_energy_conservation_on_slope_with_potential():
    """Mixed GNT on a slope, no dissipation: T + V is conserved."""
    m = SymbolicGNT(mixed_segments(), slope=(0.08, -0.05))
    sol = _simulate(m, np.array([2.0, 1.0]), T=3.0)
    nq = m.nq
    E = np.array([m.kinetic_energy(x[:nq], x[nq:]) + m.potential_energy(x[:nq]) for x in sol.y.T])
    T0 = m.kinetic_energy(sol.y[:nq, 0], sol.y[nq:, 0])
    assert np.max(np.abs(E - E[0])) / T0 < 1e-8
    assert np.ptp([m.potential_energy(x[:nq]) for x in sol.y.T]) > 1e-2 * T0


def test_dissipation_drag_and_rolling():
    """Drag and rolling resistance only remove energy; their power is -v.F."""
    segs = [dict(TABLE_6_1, Cd=0.9, A=0.2) for _ in range(2)]
    m = SymbolicGNT(segs, mu_rr=[0.05, 0.03], wheel_normal_loads=[80.0, 60.0])
    rng = np.random.default_rng(5)
    for _ in range(5):
        q, v = random_q(m, rng), rng.normal(scale=5.0, size=2)
        Qb = m.reduced_forces(q, v)
        assert Qb @ v < 0.0
    # straight line, tractor only: hand-computed resistance at the wheel rates
    m0 = SymbolicGNT([dict(TABLE_6_1, Cd=0.9, A=0.2)], rho_air=1.2, mu_rr=[0.05],
                     wheel_normal_loads=[80.0], eps_drag=0.0, eps_roll=1e-9)
    om = 10.0
    speed = om * TABLE_6_1["r"]
    F = -0.5 * 1.2 * 0.9 * 0.2 * speed ** 2 - 2 * 0.05 * 80.0
    Qb = m0.reduced_forces(np.zeros(m0.nq), [om, om])
    # F acts at speed = r omega, split evenly between the wheels: Qbar_k = F r / 2
    np.testing.assert_allclose(Qb, [F * TABLE_6_1["r"] / 2] * 2, rtol=1e-12)


def test_gravity_force_is_minus_gradient():
    m = SymbolicGNT(table_segments(1), slope=(0.1, 0.05))
    rng = np.random.default_rng(6)
    q = random_q(m, rng)
    h = 1e-6
    grad = np.array([(m.potential_energy(q + h * e) - m.potential_energy(q - h * e)) / (2 * h)
                     for e in np.eye(m.nq)])
    np.testing.assert_allclose(m.generalized_forces(q, np.zeros(m.nq)), -grad, atol=1e-6)
    mtot = sum(TABLE_6_1["m"] + 2 * TABLE_6_1["m_w"] for _ in range(2))
    Q = m.generalized_forces(q, np.zeros(m.nq))
    assert Q[0] == pytest.approx(-mtot * 9.81 * 0.1, rel=1e-12)
    assert Q[1] == pytest.approx(-mtot * 9.81 * 0.05, rel=1e-12)
