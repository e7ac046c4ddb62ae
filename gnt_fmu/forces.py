"""Applied forces on the GNT, as local generalized forces of one segment.

A force acting on segment i is reported as ``(Q_w, Q_v)`` [N m, N]: the
components conjugate to the segment twist ``u_i = (w_i, v_i)``, so its power is
``Q_w w_i + Q_v v_i``. A horizontal force F at ``P_i + s t_i + d n_i`` gives
``(F . (s n_i - d t_i), F . t_i)``. :mod:`gnt_fmu.dynamics` projects these onto
the two reduced velocities with ``K_i^T`` (Kane's generalized active forces,
the O(N) form of ``S^T Q`` in eq. 4.76).

The functions work on one segment's scalars (the model loops over segments
once per right-hand side). Signs: every loss power returned here is the power
dissipated (>= 0).
"""
from __future__ import annotations

import math

import numpy as np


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


def gravity(m, m_w, a, b, g, cos, sin, grad_com, grad_right, grad_left):
    """Gravity on the body CoM and both wheel centres (eq. 4.44, notes point 5).

    ``grad_*`` are ``(dh/dx, dh/dy)`` at the points; the force on mass m is
    ``-m g grad h``. Returns ``(Q_w, Q_v)``.
    """
    fx, fy = -m * g * grad_com[0], -m * g * grad_com[1]
    f_t, f_n = fx * cos + fy * sin, -fx * sin + fy * cos
    fr_t = -m_w * g * (grad_right[0] * cos + grad_right[1] * sin)
    fl_t = -m_w * g * (grad_left[0] * cos + grad_left[1] * sin)
    return a * f_n + b * (fr_t - fl_t), f_t + fr_t + fl_t


def rolling_resistance(mu_right, mu_left, normal_right, normal_left, b, w, v, v_eps):
    """Rolling resistance at both wheels: ``F = -mu_rr N tanh(v_wheel / v_eps)``, each wheel
    with the coefficient of the terrain under it.

    ``N`` [N] is the wheel's normal load (half the static axle load times
    cos(slope) at the wheel); the tanh is a smooth sign through zero speed
    (``model.v_eps_roll``). Returns ``(Q_w, Q_v, P_roll)`` with ``P_roll >= 0`` [W].
    """
    v_right, v_left = v + b * w, v - b * w
    f_right = -mu_right * normal_right * math.tanh(v_right / v_eps)
    f_left = -mu_left * normal_left * math.tanh(v_left / v_eps)
    return b * (f_right - f_left), f_right + f_left, -(f_right * v_right + f_left * v_left)


def aerodynamic_drag(drag_coef, a, w, v, v_eps):
    """Drag on the body CoM, eq. 4.59-4.62: ``F = -1/2 rho Cd A |V| V``.

    The CoM velocity is ``v t_i + a w n_i``; ``|V| = sqrt(V.V + eps^2)`` (eq.
    4.62, ``eps = model.v_eps_drag``); ``drag_coef = 1/2 rho Cd A`` [kg/m].
    Returns ``(Q_w, Q_v, P_drag, |F|)``.
    """
    vn = a * w
    speed_sq = v * v + vn * vn
    coef = drag_coef * math.sqrt(speed_sq + v_eps * v_eps)
    return -a * coef * vn, -coef * v, coef * speed_sq, coef * math.sqrt(speed_sq)


def brake_torque(tau_brake, omega, omega_eps):
    """Friction-brake torque on one tractor wheel [N m] and its dissipation [W].

    ``tau_brake`` is the magnitude (>= 0, checked by :func:`gnt_fmu.model.check_inputs`).
    ``tau = -|tau_brake| tanh(omega / omega_eps)``: it always opposes the spin and
    vanishes at standstill, so it can never drive a wheel backwards through zero
    (a smooth Coulomb law; ``model.omega_eps_brake`` sets the width).
    """
    torque = -abs(tau_brake) * math.tanh(omega / omega_eps)
    return torque, -torque * omega
