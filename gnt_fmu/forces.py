"""Applied forces on the GNT, as local generalized forces per segment.

A force acting on segment i is reported as ``Q_i = (Q_w, Q_v)`` [N m, N]: the
components conjugate to the segment twist ``u_i = (w_i, v_i)``, so its power is
``Q_w w_i + Q_v v_i``. A horizontal force F at ``P_i + s t_i + d n_i`` gives
``Q_i = (F . (s n_i - d t_i), F . t_i)``. The model projects these onto the two
reduced velocities with ``K_i^T`` (Kane's generalized active forces, the O(N)
form of ``S^T Q`` in eq. 4.76).

Signs: every ``P_*`` loss returned here is the power dissipated (>= 0);
``P_grav`` is the power spent against gravity (= dPE/dt, > 0 uphill).
"""
from __future__ import annotations

import numpy as np

from .terrain import cos_slope


def static_axle_loads(vehicle, g: float | None = None) -> np.ndarray:
    """Static vertical load on each axle on flat ground [N], shape (N+1,).

    The chain is statically determinate from the last trailer forward: trailer i
    rests on its axle and on its hitch (L_i ahead of the axle) and carries the
    hitch load F_{i+1} of the next trailer Lh_{i+1} behind its axle, so
    ``F_i = (m_i g a_i - F_{i+1} Lh_{i+1}) / L_i`` and
    ``R_i = (m_i + 2 m_w,i) g + F_{i+1} - F_i``. The tractor's axle carries its
    own weight and the first hitch load (casters or skids of a real tractor are
    not modelled). ``g`` defaults to the vehicle's environment.
    """
    g = vehicle.environment.g if g is None else g
    segs = vehicle.segments
    loads = np.zeros(len(segs))
    hitch_next = 0.0                      # F_{i+1}
    for i in range(len(segs) - 1, -1, -1):
        s = segs[i]
        weight = (s.m + 2.0 * s.m_w) * g
        lh_next = segs[i + 1].Lh if i + 1 < len(segs) else 0.0
        hitch = (s.m * g * s.a - hitch_next * lh_next) / s.L if i > 0 else 0.0
        loads[i] = weight + hitch_next - hitch
        hitch_next = hitch
    return loads


def _local_components(fx, fy, cos_psi, sin_psi):
    """Components of a horizontal force along t_i and n_i."""
    return fx * cos_psi + fy * sin_psi, -fx * sin_psi + fy * cos_psi


def gravity_forces(params, cos_psi, sin_psi, grad_com, grad_right, grad_left):
    """Gravity on body CoMs and on both wheels (eq. 4.44, notes point 5).

    ``grad_*`` are ``(dh/dx, dh/dy)`` arrays at the CoMs and wheel centres.
    Returns ``Q`` of shape (N+1, 2).
    """
    g = params.g
    f_t, f_n = _local_components(-params.m * g * grad_com[0], -params.m * g * grad_com[1], cos_psi, sin_psi)
    fr_t, _ = _local_components(-params.m_w * g * grad_right[0], -params.m_w * g * grad_right[1], cos_psi, sin_psi)
    fl_t, _ = _local_components(-params.m_w * g * grad_left[0], -params.m_w * g * grad_left[1], cos_psi, sin_psi)
    q_w = params.a * f_n + params.b * (fr_t - fl_t)
    q_v = f_t + fr_t + fl_t
    return np.column_stack((q_w, q_v))


def wheel_normal_loads(params, grad_right, grad_left):
    """Normal load of each wheel [N]: half the static axle load times cos(slope)."""
    half = 0.5 * params.axle_loads
    return half * cos_slope(*grad_right), half * cos_slope(*grad_left)


def rolling_resistance(params, w, v, normal_right, normal_left):
    """Rolling resistance at every wheel: ``F = -mu_rr N tanh(v_wheel / v_eps)``.

    The tanh is a smooth sign through zero speed (``model.v_eps_roll``).
    Returns ``(Q, P_roll)`` with ``P_roll >= 0`` the dissipated power [W].
    """
    v_right = v + params.b * w
    v_left = v - params.b * w
    f_right = -params.mu_rr * normal_right * np.tanh(v_right / params.v_eps_roll)
    f_left = -params.mu_rr * normal_left * np.tanh(v_left / params.v_eps_roll)
    q = np.column_stack((params.b * (f_right - f_left), f_right + f_left))
    power = -float(np.dot(f_right, v_right) + np.dot(f_left, v_left))
    return q, power


def aerodynamic_drag(params, w, v):
    """Drag on each body CoM, eq. 4.59-4.62: ``F = -1/2 rho Cd A |V| V``.

    The CoM velocity is ``v_i t_i + a_i w_i n_i``; ``|V| = sqrt(V.V + eps^2)``
    with ``eps = model.v_eps_drag`` (eq. 4.62). Returns ``(Q, P_drag, F_drag)``:
    ``P_drag >= 0`` [W] and the drag force magnitude per body [N].
    """
    vn = params.a * w
    speed = np.sqrt(v * v + vn * vn + params.v_eps_drag ** 2)
    coef = params.drag_coef * speed          # 1/2 rho Cd A |V|
    f_t = -coef * v
    f_n = -coef * vn
    q = np.column_stack((params.a * f_n, f_t))
    power = -float(np.dot(f_t, v) + np.dot(f_n, vn))
    force = coef * np.sqrt(v * v + vn * vn)
    return q, power, force


def brake_torques(tau_brake, omega, omega_eps):
    """Friction-brake torque on each tractor wheel [N m] and its dissipation [W].

    ``tau = -|tau_brake| tanh(omega / omega_eps)``: it always opposes the spin,
    vanishes at standstill, so it can never drive a wheel backwards through zero
    (a smooth Coulomb law; ``model.omega_eps_brake`` sets the width).
    """
    tau_brake = np.abs(np.asarray(tau_brake, dtype=float))
    omega = np.asarray(omega, dtype=float)
    torque = -tau_brake * np.tanh(omega / omega_eps)
    return torque, -float(np.dot(torque, omega))
