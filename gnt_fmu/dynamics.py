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

from dataclasses import dataclass

import numpy as np

from . import forces
from .kinematics import ChainGeometry, n_coordinates, point_jacobian, heading_index, wheel_index


def segment_inertias(vehicle) -> tuple[np.ndarray, np.ndarray]:
    """(Mw, Mv): yaw [kg m2] and forward [kg] inertia of each segment in its twist."""
    a, b, m, inertia, r, m_w, i_w = (vehicle.column(k) for k in ("a", "b", "m", "I", "r", "m_w", "I_w"))
    wheel = m_w + i_w / r ** 2
    return inertia + m * a ** 2 + 2.0 * b ** 2 * wheel, m + 2.0 * wheel


@dataclass
class ReducedEquations:
    """Terms of eq. 4.78 at one state, and the powers found on the way.

    ``Mbar`` (2, 2) [kg m2]; ``Cbar``, ``Gbar``, ``Qbar`` (2,) [N m] on the
    left-hand side; ``p_grav`` (= Gbar . nu), ``p_roll``, ``p_drag`` [W].
    """

    m11: float
    m12: float
    m22: float
    Cbar: tuple
    Gbar: tuple
    Qbar: tuple
    p_grav: float
    p_roll: float
    p_drag: float

    @property
    def Mbar(self) -> np.ndarray:
        return np.array(((self.m11, self.m12), (self.m12, self.m22)))


def reduced_equations(params, tw, grads, mus, applied=None) -> ReducedEquations:
    """Assemble eq. 4.78 in one pass over the segments (Kane's method, see module doc).

    ``params``: :class:`gnt_fmu.model.ModelParameters`; ``tw``:
    :class:`gnt_fmu.kinematics.ChainTwists`; ``grads``: per segment the height
    gradients at the CoM, right and left wheel and the wheels' cos(slope), see
    :meth:`gnt_fmu.terrain.HeightField.segment_gradients`; ``mus``: per segment the
    rolling-resistance coefficients under the right and left wheel; ``applied``:
    optional per segment ``(Q_w, Q_v)`` of further applied forces (the tyre
    forces of the slip model), entering ``Qbar`` with a minus sign.
    """
    m11 = m12 = m22 = 0.0
    c1 = c2 = g1 = g2 = q1 = q2 = 0.0
    p_grav = p_roll = p_drag = 0.0
    g, v_eps_roll, v_eps_drag = params.g, params.v_eps_roll, params.v_eps_drag
    for i in range(len(tw.w)):
        w, v = tw.w[i], tw.v[i]
        k11, k12, k21, k22 = tw.k11[i], tw.k12[i], tw.k21[i], tw.k22[i]
        mw, mv, m_a, a, b = params.Mw[i], params.Mv[i], params.m_a[i], params.a[i], params.b[i]
        # inertia: diag(Mw, Mv) c_i + h_i, h_i = (m a w v, -m a w^2)
        iw = mw * tw.cw[i] + m_a * w * v
        iv = mv * tw.cv[i] - m_a * w * w
        grad_com, grad_r, grad_l, cos_r, cos_l = grads[i]
        half_load = params.half_axle_loads[i]
        gw, gv = forces.gravity(params.m[i], params.m_w[i], a, b, g, tw.cos[i], tw.sin[i],
                                grad_com, grad_r, grad_l)
        mu_r, mu_l = mus[i]
        rw, rv, pr = forces.rolling_resistance(mu_r, mu_l, half_load * cos_r, half_load * cos_l, b, w, v,
                                               v_eps_roll)
        dw, dv, pd, _ = forces.aerodynamic_drag(params.drag_coef[i], a, w, v, v_eps_drag)
        # projection with K_i^T (eq. 4.74-4.77 in O(N) form)
        m11 += k11 * mw * k11 + k21 * mv * k21
        m12 += k11 * mw * k12 + k21 * mv * k22
        m22 += k12 * mw * k12 + k22 * mv * k22
        c1 += k11 * iw + k21 * iv
        c2 += k12 * iw + k22 * iv
        g1 -= k11 * gw + k21 * gv
        g2 -= k12 * gw + k22 * gv
        fw, fv = rw + dw, rv + dv
        if applied is not None:
            fw, fv = fw + applied[i][0], fv + applied[i][1]
        q1 -= k11 * fw + k21 * fv
        q2 -= k12 * fw + k22 * fv
        p_grav -= gw * w + gv * v
        p_roll += pr
        p_drag += pd
    return ReducedEquations(m11=m11, m12=m12, m22=m22, Cbar=(c1, c2), Gbar=(g1, g2), Qbar=(q1, q2), p_grav=p_grav,
                            p_roll=p_roll, p_drag=p_drag)


def kinetic_energy(tw, Mw, Mv) -> float:
    """T = 1/2 sum (Mw w^2 + Mv v^2) [J] (eq. 4.34 on the constraint manifold)."""
    return 0.5 * sum(mw * w * w + mv * v * v for mw, mv, w, v in zip(Mw, Mv, tw.w, tw.v))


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
