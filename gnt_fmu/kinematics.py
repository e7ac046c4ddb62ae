"""Kinematics of the generalized N-trailer (GNT) under pure rolling.

Conventions (fixed once, here and in the README):

* Segment 0 is the tractor, 1..N the trailers. ``P_i`` is the axle midpoint of
  segment i, ``t_i = (cos psi_i, sin psi_i)`` its forward axis and
  ``n_i = (-sin psi_i, cos psi_i)`` its left axis; angles counter-clockwise.
* Hitching: ``P_i = P_{i-1} - Lh_i t_{i-1} - L_i t_i`` (eq. 2.25, 2.74).
* Right wheel at ``P_i - b_i n_i``, left wheel at ``P_i + b_i n_i`` (eq. 4.1-4.2);
  body centre of mass at ``P_i + a_i t_i``.
* Joint angle ``beta_i = psi_{i-1} - psi_i``.
* Segment twist ``u_i = (w_i, v_i)``: yaw rate [rad/s] and forward speed of
  ``P_i`` [m/s]. Pure rolling gives the classical GNT recursion
  ``u_i = J_i(beta_i) u_{i-1}`` with
  ``J_i = [[-(Lh_i/L_i) cos beta_i, sin(beta_i)/L_i], [Lh_i sin beta_i, cos beta_i]]``.
* Reduced velocities (the two degrees of freedom) are the tractor wheel spin
  rates ``nu = (omega_r0, omega_l0)``; ``u_0 = K_0 nu`` with
  ``w_0 = r_0 (omega_r0 - omega_l0) / (2 b_0)``, ``v_0 = r_0 (omega_r0 + omega_l0) / 2``.
* Generalized coordinates as eq. 4.32:
  ``q = [x, y, psi_0..psi_N, phi_rN, phi_lN, ..., phi_r0, phi_l0]``.

The recursion gives, per segment, ``u_i = K_i nu`` and the velocity-product
acceleration ``c_i = Kdot_i nu`` so that ``du_i/dt = K_i dnu/dt + c_i``; this is
the null space ``S(q)`` and its ``Sdot nu`` term (eq. 4.69-4.74) in O(N) form.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass
class ChainGeometry:
    """Per-segment geometry as Python lists (fast scalar access in the recursion)."""

    a: list[float]
    b: list[float]
    L: list[float]
    Lh: list[float]
    r: list[float]

    @classmethod
    def from_vehicle(cls, vehicle) -> "ChainGeometry":
        return cls(*(vehicle.column(k).tolist() for k in ("a", "b", "L", "Lh", "r")))

    @property
    def n_segments(self) -> int:
        return len(self.a)


@dataclass
class ChainTwists:
    """Result of the velocity recursion, one entry per segment (Python lists, for speed).

    ``w``, ``v``: yaw rate [rad/s] and forward speed [m/s] of each segment;
    ``k11, k12, k21, k22``: entries of ``K_i`` with ``u_i = K_i nu`` (rows w, v);
    ``cw``, ``cv``: ``c_i = Kdot_i nu`` [rad/s2, m/s2]; ``cos``, ``sin`` of the headings.
    """

    w: list
    v: list
    k11: list
    k12: list
    k21: list
    k22: list
    cw: list
    cv: list
    cos: list
    sin: list

    @property
    def K(self) -> np.ndarray:
        """K_i stacked, shape (N+1, 2, 2)."""
        return np.array([self.k11, self.k12, self.k21, self.k22]).T.reshape(-1, 2, 2)


def joint_angles(psi: np.ndarray) -> np.ndarray:
    """beta_i = psi_{i-1} - psi_i for i = 1..N [rad]."""
    psi = np.asarray(psi, dtype=float)
    return psi[:-1] - psi[1:]


def chain_twists(geometry: ChainGeometry, psi, nu) -> ChainTwists:
    """Velocity recursion along the chain: u_i, K_i and c_i for every segment.

    Cost O(N). ``psi`` are the N+1 headings [rad], ``nu = (omega_r0, omega_l0)``
    [rad/s]. With ``J_i`` of the module docstring,
    ``u_i = J_i u_{i-1}``, ``K_i = J_i K_{i-1}`` and
    ``c_i = J_i c_{i-1} + beta_dot_i (dJ_i/dbeta) u_{i-1}``, ``c_0 = 0``.
    """
    psi = [float(p) for p in psi]
    nu_r, nu_l = float(nu[0]), float(nu[1])
    r0, b0 = geometry.r[0], geometry.b[0]
    k = r0 / (2.0 * b0)
    kw1, kw2, kv1, kv2 = k, -k, 0.5 * r0, 0.5 * r0          # K_0 (eq. 4.7-4.8 solved)
    w_prev = kw1 * nu_r + kw2 * nu_l
    v_prev = kv1 * nu_r + kv2 * nu_l
    cw_prev = cv_prev = 0.0
    out = ChainTwists([w_prev], [v_prev], [kw1], [kw2], [kv1], [kv2], [0.0], [0.0],
                      [math.cos(psi[0])], [math.sin(psi[0])])
    for i in range(1, len(psi)):
        L, Lh = geometry.L[i], geometry.Lh[i]
        beta = psi[i - 1] - psi[i]
        cb, sb = math.cos(beta), math.sin(beta)
        j11, j12, j21, j22 = -(Lh / L) * cb, sb / L, Lh * sb, cb
        wi = j11 * w_prev + j12 * v_prev
        vi = j21 * w_prev + j22 * v_prev
        beta_dot = w_prev - wi
        d11, d12, d21, d22 = (Lh / L) * sb, cb / L, Lh * cb, -sb      # dJ/dbeta
        cw = j11 * cw_prev + j12 * cv_prev + beta_dot * (d11 * w_prev + d12 * v_prev)
        cv = j21 * cw_prev + j22 * cv_prev + beta_dot * (d21 * w_prev + d22 * v_prev)
        kw1, kw2, kv1, kv2 = (j11 * kw1 + j12 * kv1, j11 * kw2 + j12 * kv2,
                              j21 * kw1 + j22 * kv1, j21 * kw2 + j22 * kv2)
        out.w.append(wi)
        out.v.append(vi)
        out.k11.append(kw1)
        out.k12.append(kw2)
        out.k21.append(kv1)
        out.k22.append(kv2)
        out.cw.append(cw)
        out.cv.append(cv)
        out.cos.append(math.cos(psi[i]))
        out.sin.append(math.sin(psi[i]))
        w_prev, v_prev, cw_prev, cv_prev = wi, vi, cw, cv
    return out


@dataclass
class ChainPoints:
    """Axle midpoints, centres of mass and wheel centres [m], as coordinate lists."""

    axle_x: list
    axle_y: list
    com_x: list
    com_y: list
    right_x: list
    right_y: list
    left_x: list
    left_y: list


def chain_points(geometry: ChainGeometry, x: float, y: float, cos: list, sin: list) -> ChainPoints:
    """Points of every segment from the tractor axle (x, y) and the headings' cos/sin (eq. 2.25)."""
    pts = ChainPoints([], [], [], [], [], [], [], [])
    px, py = float(x), float(y)
    for i in range(len(cos)):
        c, s = cos[i], sin[i]
        if i:
            Lh, L = geometry.Lh[i], geometry.L[i]
            px += -Lh * cos[i - 1] - L * c
            py += -Lh * sin[i - 1] - L * s
        a, b = geometry.a[i], geometry.b[i]
        pts.axle_x.append(px)
        pts.axle_y.append(py)
        pts.com_x.append(px + a * c)
        pts.com_y.append(py + a * s)
        pts.right_x.append(px + b * s)        # P - b n, n = (-sin, cos)
        pts.right_y.append(py - b * c)
        pts.left_x.append(px - b * s)
        pts.left_y.append(py + b * c)
    return pts


def hitch_points(geometry: ChainGeometry, points: ChainPoints, cos: list, sin: list) -> np.ndarray:
    """Hitch points of trailers 1..N, shape (N, 2) [m]: P_{i-1} - Lh_i t_{i-1}."""
    return np.array([(points.axle_x[i - 1] - geometry.Lh[i] * cos[i - 1],
                      points.axle_y[i - 1] - geometry.Lh[i] * sin[i - 1]) for i in range(1, len(cos))])


# ---------------------------------------------------------------------------
# Full-space objects of eq. 4.32-4.70, for checks and inspection (O(N^2) size).
# ---------------------------------------------------------------------------
def n_coordinates(n_segments: int) -> int:
    """nq = 2 + (N+1) headings + 2 (N+1) wheel angles."""
    return 2 + 3 * n_segments


def heading_index(i: int) -> int:
    return 2 + i


def wheel_index(n_segments: int, i: int, side: str) -> int:
    """Index of phi_ri (side 'r') or phi_li ('l') in q, eq. 4.32 order (segment N first)."""
    base = 2 + n_segments + 2 * (n_segments - 1 - i)
    return base + (0 if side == "r" else 1)


def point_jacobian(geometry: ChainGeometry, psi, i: int, along: float, left: float) -> np.ndarray:
    """d p / d q, shape (2, nq), of the point ``P_i + along t_i + left n_i``."""
    n_seg = geometry.n_segments
    jac = np.zeros((2, n_coordinates(n_seg)))
    jac[0, 0] = 1.0
    jac[1, 1] = 1.0
    for j in range(i + 1):
        # P_i = P_0 - sum_{k=1..i} (Lh_k t_{k-1} + L_k t_k); d t_j / d psi_j = n_j
        lever = (geometry.Lh[j + 1] if j + 1 <= i else 0.0) + (geometry.L[j] if j >= 1 else 0.0)
        coef_n, coef_t = -lever, 0.0
        if j == i:
            coef_n += along          # d(along t_i)/dpsi_i = along n_i
            coef_t -= left           # d(left n_i)/dpsi_i = -left t_i
        cj, sj = math.cos(psi[j]), math.sin(psi[j])
        jac[:, heading_index(j)] = coef_n * np.array([-sj, cj]) + coef_t * np.array([cj, sj])
    return jac


def constraint_matrix(geometry: ChainGeometry, psi) -> np.ndarray:
    """A(q) of eq. 4.68, with the lateral constraint at the axle (notes, point 2).

    Rows per segment: lateral ``n_i . dP_i/dt = 0``, right and left rolling
    ``t_i . dp_wheel/dt - r_i dphi/dt = 0``; shape (3 (N+1), nq).
    """
    n_seg = geometry.n_segments
    rows = []
    for i in range(n_seg):
        t = np.array([math.cos(psi[i]), math.sin(psi[i])])
        n = np.array([-t[1], t[0]])
        rows.append(n @ point_jacobian(geometry, psi, i, 0.0, 0.0))
        for side, left in (("r", -geometry.b[i]), ("l", geometry.b[i])):
            row = t @ point_jacobian(geometry, psi, i, 0.0, left)
            row[wheel_index(n_seg, i, side)] -= geometry.r[i]
            rows.append(row)
    return np.array(rows)


def null_space(geometry: ChainGeometry, psi) -> np.ndarray:
    """S(q) with qdot = S(q) nu, shape (nq, 2), from the recursion (eq. 4.69)."""
    n_seg = geometry.n_segments
    K = chain_twists(geometry, psi, (0.0, 0.0)).K
    S = np.zeros((n_coordinates(n_seg), 2))
    S[0] = math.cos(psi[0]) * K[0, 1]
    S[1] = math.sin(psi[0]) * K[0, 1]
    for i in range(n_seg):
        b, r = geometry.b[i], geometry.r[i]
        S[heading_index(i)] = K[i, 0]
        S[wheel_index(n_seg, i, "r")] = (K[i, 1] + b * K[i, 0]) / r
        S[wheel_index(n_seg, i, "l")] = (K[i, 1] - b * K[i, 0]) / r
    return S
