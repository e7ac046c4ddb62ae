"""Reduced nonholonomic dynamics of the GNT (eq. 4.78) in O(N).

.. math::

    \\bar M(q) \\dot\\nu + \\bar C(q, \\nu) + \\bar G(q) + \\bar Q(q, \\nu) = \\bar B \\tau

with ``nu = (omega_r0, omega_l0)``. Instead of assembling the full ``M(q)`` and
the null space ``S(q)`` (size growing with N), each segment's inertia is written
in its own twist ``u_i = (w_i, v_i)``:

* kinetic energy ``T_i = 1/2 (Mw_i w_i^2 + Mv_i v_i^2)`` with
  ``Mw_i = I_i + m_i a_i^2 + 2 b_i^2 (m_w,i + I_w,i / r_i^2)`` and
  ``Mv_i = m_i + 2 m_w,i + 2 I_w,i / r_i^2``;
* generalized inertia force ``Mseg_i du_i/dt + h_i`` with the gyroscopic term
  ``h_i = (m_i a_i w_i v_i, -m_i a_i w_i^2)``: the CoM ahead of the axle feels a
  centripetal acceleration ``-a w^2`` along ``t_i`` and a Coriolis-like ``w v``
  along ``n_i``. These terms do no net work; a derivation that substitutes the
  constraints into ``T`` before differentiating drops them (notes, "A trap").

Kane's method (constraints applied after differentiation) then gives, with
``du_i/dt = K_i dnu/dt + c_i`` from :func:`gnt_fmu.kinematics.chain_twists`:

* ``Mbar = sum_i K_i^T diag(Mw_i, Mv_i) K_i``               (= S^T M S, eq. 4.75)
* ``Cbar = sum_i K_i^T (diag(Mw_i, Mv_i) c_i + h_i)``       (= S^T (C + M Sdot nu), eq. 4.74)
* applied forces ``sum_i K_i^T Q_i``                         (= S^T Q, eq. 4.76)
* ``Bbar = I``: the drive torques act on the reduced coordinates themselves.

The wheels' yaw inertia about the vertical axis is taken as part of ``I_i``.
"""
from __future__ import annotations

import numpy as np

from .kinematics import ChainGeometry, n_coordinates, point_jacobian, heading_index, wheel_index


def segment_inertias(vehicle) -> tuple[np.ndarray, np.ndarray]:
    """(Mw, Mv): yaw [kg m2] and forward [kg] inertia of each segment in its twist."""
    a, b, m, inertia, r, m_w, i_w = (vehicle.column(k) for k in ("a", "b", "m", "I", "r", "m_w", "I_w"))
    wheel = m_w + i_w / r ** 2
    return inertia + m * a ** 2 + 2.0 * b ** 2 * wheel, m + 2.0 * wheel


def gyroscopic_terms(m_a: np.ndarray, w: np.ndarray, v: np.ndarray) -> np.ndarray:
    """h_i = (m a w v, -m a w^2) per segment, shape (N+1, 2)."""
    return np.column_stack((m_a * w * v, -m_a * w * w))


def reduced_mass_matrix(K: np.ndarray, Mw: np.ndarray, Mv: np.ndarray) -> np.ndarray:
    """Mbar (2, 2) [kg m2] = sum K_i^T diag(Mw_i, Mv_i) K_i (eq. 4.75)."""
    return np.einsum("ki,k,kj->ij", K[:, 0, :], Mw, K[:, 0, :]) + \
        np.einsum("ki,k,kj->ij", K[:, 1, :], Mv, K[:, 1, :])


def project(K: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """sum_i K_i^T Q_i: local generalized forces (N+1, 2) onto the reduced coordinates."""
    return np.einsum("kji,kj->i", K, Q)


def reduced_bias(K, c, Mw, Mv, h) -> np.ndarray:
    """Cbar (2,) [N m] = sum K_i^T (diag(Mw, Mv) c_i + h_i) (eq. 4.74)."""
    return project(K, np.column_stack((Mw * c[:, 0], Mv * c[:, 1])) + h)


def kinetic_energy(w, v, Mw, Mv) -> float:
    """T = 1/2 sum (Mw w^2 + Mv v^2) [J] (eq. 4.34 on the constraint manifold)."""
    return 0.5 * float(np.dot(Mw, w * w) + np.dot(Mv, v * v))


def full_mass_matrix(vehicle, psi) -> np.ndarray:
    """M(q) of eq. 4.43, shape (nq, nq), assembled from point Jacobians.

    For checks and inspection (S^T M S must equal :func:`reduced_mass_matrix`);
    not used by the simulation.
    """
    geometry = ChainGeometry.from_vehicle(vehicle)
    n_seg = geometry.n_segments
    M = np.zeros((n_coordinates(n_seg), n_coordinates(n_seg)))
    for i, s in enumerate(vehicle.segments):
        com = point_jacobian(geometry, psi, i, s.a, 0.0)
        M += s.m * com.T @ com
        M[heading_index(i), heading_index(i)] += s.I
        for side, left in (("r", -s.b), ("l", s.b)):
            wheel = point_jacobian(geometry, psi, i, 0.0, left)
            M += s.m_w * wheel.T @ wheel
            k = wheel_index(n_seg, i, side)
            M[k, k] += s.I_w
    return M
