"""Symbolic (sympy) derivation of the generalized N-trailer (GNT) dynamics.

This module re-derives the equations of motion of a differential-drive
tractor pulling ``N`` passive, on-axle or off-axle hitched trailers with the
*symbolic* approach of the dissertation (chapter 4): the full Lagrangian in
generalized coordinates, the mass matrix as the Hessian of the kinetic
energy, the Coriolis/centrifugal vector from Christoffel symbols, the
constraint matrix ``A(q)``, an analytic null space ``S(q)`` and the projection
of the full equations onto the reduced velocities (the tractor wheel spin
rates).  Every expression is turned into a numpy function with
:func:`sympy.lambdify` (common sub-expression elimination enabled).

It serves two purposes:

1. an independent, test-time cross-check of the numeric O(N) model, and
2. the "sympy derivation plus lambdify" benchmark (``N <= 3``); the cost of
   the derivation is stored in :attr:`SymbolicGNT.derivation_time_s`.

The derivation follows the text with two corrections:

* **Coriolis vector (eq. 4.47).**  The text's eq. 4.47 also sums the
  Christoffel terms over the free index ``i``.  Here the correct form of
  eq. 4.45/4.46 is used,
  ``C_i = sum_jk Gamma_ijk qdot_j qdot_k`` with
  ``Gamma_ijk = 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i)``.
* **Lateral no-slip constraint (eq. 4.64).**  The text imposes zero lateral
  velocity at the body centre of mass.  The wheels sit on the axle, so the
  constraint is imposed at the axle midpoint ``P_i``: ``n_i . dP_i/dt = 0``.
  (With ``a_i != 0`` the CoM *does* move sideways when the segment yaws.)

The unicycle mass matrix of eq. 4.15 also omits the ``m a sin(psi)`` /
``m a cos(psi)`` couplings between ``(x, y)`` and ``psi`` that appear when the
CoM is ahead of the axle (``a != 0``); they are present here.

Conventions
-----------
Segment 0 is the tractor, ``1..N`` are trailers.  ``P_i`` is the axle
midpoint, ``t_i = (cos psi_i, sin psi_i)``, ``n_i = (-sin psi_i, cos psi_i)``,
``P_i = P_{i-1} - Lh_i t_{i-1} - L_i t_i``; right wheel at ``P_i - b_i n_i``,
left wheel at ``P_i + b_i n_i``, body CoM at ``P_i + a_i t_i``.

Generalized coordinates (eq. 4.32)::

    q = [x, y, psi_0, ..., psi_N,
         phi_rN, phi_lN, phi_r(N-1), phi_l(N-1), ..., phi_r0, phi_l0]

with ``(x, y) = P_0``; ``nq = 3 + N + 2 (N + 1)``.  The reduced velocity is
``v = (omega_r0, omega_l0)``, the spin rates of the tractor wheels, and the
inputs are the drive torques on ``phi_r0`` and ``phi_l0``.

Numeric parameter values are inserted into the symbolic expressions as exact
rationals (the shortest decimal representation of each float), so exact
cancellations such as ``Bbar = I`` survive.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import sympy as sp

__all__ = ["SymbolicGNT"]

_PARAM_ALIASES: dict[str, tuple[str, ...]] = {
    "a": ("a",),
    "b": ("b",),
    "L": ("L",),
    "Lh": ("Lh", "L_h"),
    "m": ("m",),
    "I": ("I",),
    "r": ("r",),
    "m_w": ("m_w", "mw"),
    "I_w": ("I_w", "Iw"),
    "Cd": ("Cd", "C_d", "cd"),
    "A": ("A",),
}
# Parameters that may be absent (tractor hitch geometry, aerodynamics).
_OPTIONAL_DEFAULTS = {"Cd": 0.0, "A": 0.0}


def _lookup(seg: Any, key: str, index: int) -> float:
    """Read parameter ``key`` of segment ``seg`` (attribute or mapping key)."""
    for name in _PARAM_ALIASES[key]:
        try:
            return float(getattr(seg, name))
        except AttributeError:
            pass
        if isinstance(seg, Mapping) and name in seg:
            return float(seg[name])
    if key in _OPTIONAL_DEFAULTS:
        return _OPTIONAL_DEFAULTS[key]
    if index == 0 and key in ("L", "Lh"):
        return 0.0  # ignored for the tractor
    raise KeyError(f"segment {index}: missing parameter {key!r}")


def _exact(value: float) -> sp.Expr:
    """Exact rational for a float (shortest repr), 0 stays an exact zero."""
    value = float(value)
    if value == 0.0:
        return sp.Integer(0)
    return sp.Rational(repr(value))


def _per_segment(values, n_seg: int, name: str) -> np.ndarray:
    if values is None:
        return np.zeros(n_seg)
    arr = np.asarray(values, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n_seg, float(arr))
    if arr.shape != (n_seg,):
        raise ValueError(f"{name} must have one value per segment ({n_seg}), got shape {arr.shape}")
    return arr


class SymbolicGNT:
    """Symbolic GNT model (sympy derivation + numpy lambdify).

    Parameters
    ----------
    segments : sequence
        ``N + 1`` segment descriptions (tractor first), objects or mappings
        with ``a, b, L, Lh, m, I, r, m_w, I_w, Cd, A`` in SI units.  ``L`` and
        ``Lh`` of the tractor are ignored; ``Cd`` and ``A`` default to 0.
    g : float, optional
        Gravitational acceleration [m/s^2].
    rho_air : float, optional
        Air density [kg/m^3].
    slope : tuple of float, optional
        ``(sx, sy)`` of the terrain height ``h(x, y) = sx x + sy y``.
    mu_rr : sequence of float, optional
        Rolling-resistance coefficient per segment (default zeros).
    wheel_normal_loads : sequence of float, optional
        Normal load of each wheel of a segment [N] (same for both wheels of
        the segment; default zeros).  The caller applies any slope correction.
    eps_drag : float, optional
        Regularisation speed of the drag magnitude [m/s] (eq. 4.62).
    eps_roll : float, optional
        Regularisation speed of the ``tanh`` rolling-resistance sign [m/s].
    symbolic_parameters : bool, optional
        Keep every physical parameter a sympy symbol, as the dissertation does
        (section 6.5.2: "parameters can be varied without re-deriving the
        model"), and pass the values at call time. Default False: values are
        inserted as exact rationals before the derivation (smaller, faster
        expressions).

    Attributes
    ----------
    N : int
        Number of trailers.
    nq : int
        Number of generalized coordinates, ``3 + N + 2 (N + 1)``.
    derivation_time_s : float
        Wall time of the symbolic derivation plus lambdify [s].
    timings : dict
        Wall time per derivation stage [s].
    expr : dict
        The symbolic results (``T, V, M, C, A, S, Sdot, Mbar, Cbar, Bbar, Q,
        Qbar``).
    q_syms, qd_syms, v_syms : tuple of sympy.Symbol
        Symbols of ``q``, ``qdot`` and ``v``.
    idx_psi, idx_phi_r, idx_phi_l : list of int
        Index in ``q`` of ``psi_i``, ``phi_ri``, ``phi_li`` for segment ``i``.
    """

    def __init__(
        self,
        segments: Sequence[Any],
        g: float = 9.81,
        rho_air: float = 1.2,
        slope: tuple[float, float] = (0.0, 0.0),
        mu_rr: Sequence[float] | None = None,
        wheel_normal_loads: Sequence[float] | None = None,
        eps_drag: float = 1e-3,
        eps_roll: float = 1e-2,
        symbolic_parameters: bool = False,
    ) -> None:
        t_start = time.perf_counter()
        segments = list(segments)
        if len(segments) < 1:
            raise ValueError("at least the tractor segment is required")
        self.N = len(segments) - 1
        self.n_seg = self.N + 1
        self.nq = 3 + self.N + 2 * (self.N + 1)
        keys = ("a", "b", "L", "Lh", "m", "I", "r", "m_w", "I_w", "Cd", "A")
        self.params = [{k: _lookup(s, k, i) for k in keys} for i, s in enumerate(segments)]
        for i, p in enumerate(self.params):
            if i > 0 and p["L"] == 0.0:
                raise ValueError(f"trailer {i}: L must be non-zero")
            if p["r"] <= 0.0 or p["b"] <= 0.0:
                raise ValueError(f"segment {i}: r and b must be positive")
        self.g = float(g)
        self.rho_air = float(rho_air)
        self.slope = (float(slope[0]), float(slope[1]))
        self.mu_rr = _per_segment(mu_rr, self.n_seg, "mu_rr")
        self.wheel_normal_loads = _per_segment(wheel_normal_loads, self.n_seg, "wheel_normal_loads")
        self.eps_drag = float(eps_drag)
        self.eps_roll = float(eps_roll)
        self.symbolic_parameters = bool(symbolic_parameters)
        self._param_symbols: list = []
        self._param_values: list = []

        # index bookkeeping, eq. 4.32
        N = self.N
        self.idx_x, self.idx_y = 0, 1
        self.idx_psi = [2 + i for i in range(self.n_seg)]
        self.idx_phi_r = [3 + N + 2 * (N - i) for i in range(self.n_seg)]
        self.idx_phi_l = [4 + N + 2 * (N - i) for i in range(self.n_seg)]
        names = ["x", "y"] + [f"psi{i}" for i in range(self.n_seg)]
        for i in reversed(range(self.n_seg)):
            names += [f"phi_r{i}", f"phi_l{i}"]
        self.coordinate_names = names

        self.timings: dict[str, float] = {}
        self._derive()
        self.derivation_time_s = time.perf_counter() - t_start
        self._self_check()

    # ------------------------------------------------------------------
    # symbolic derivation
    # ------------------------------------------------------------------
    def _value(self, name: str, value: float) -> sp.Expr:
        """A parameter as an exact rational, or as a symbol bound at call time."""
        if not self.symbolic_parameters:
            return _exact(value)
        symbol = sp.Symbol(name, real=True)
        self._param_symbols.append(symbol)
        self._param_values.append(float(value))
        return symbol

    def _derive(self) -> None:
        tic = time.perf_counter()
        nq, n_seg = self.nq, self.n_seg
        q = sp.Matrix(sp.symbols(self.coordinate_names, real=True))
        qd = sp.Matrix(sp.symbols([nm + "_d" for nm in self.coordinate_names], real=True))
        v = sp.Matrix(sp.symbols("omega_r0 omega_l0", real=True))
        self.q_syms, self.qd_syms, self.v_syms = tuple(q), tuple(qd), tuple(v)
        P = [{k: self._value(f"{k}_{i}", val) for k, val in p.items()} for i, p in enumerate(self.params)]
        psi = [q[j] for j in self.idx_psi]
        t = [sp.Matrix([sp.cos(ps), sp.sin(ps)]) for ps in psi]
        n = [sp.Matrix([-sp.sin(ps), sp.cos(ps)]) for ps in psi]

        # positions as functions of q (hitching P_i = P_{i-1} - Lh_i t_{i-1} - L_i t_i)
        axle = [sp.Matrix([q[0], q[1]])]
        for i in range(1, n_seg):
            axle.append(axle[i - 1] - P[i]["Lh"] * t[i - 1] - P[i]["L"] * t[i])
        com = [axle[i] + P[i]["a"] * t[i] for i in range(n_seg)]
        wr = [axle[i] - P[i]["b"] * n[i] for i in range(n_seg)]
        wl = [axle[i] + P[i]["b"] * n[i] for i in range(n_seg)]
        J_axle = [p.jacobian(q) for p in axle]
        J_com = [p.jacobian(q) for p in com]
        J_wr = [p.jacobian(q) for p in wr]
        J_wl = [p.jacobian(q) for p in wl]

        # kinetic energy, velocities = Jacobian * qdot
        half = sp.Rational(1, 2)
        T = sp.Integer(0)
        for i in range(n_seg):
            vc = J_com[i] * qd
            T += half * P[i]["m"] * (vc.T * vc)[0] + half * P[i]["I"] * qd[self.idx_psi[i]] ** 2
            for Jw, iphi in ((J_wr[i], self.idx_phi_r[i]), (J_wl[i], self.idx_phi_l[i])):
                vw = Jw * qd
                T += half * P[i]["m_w"] * (vw.T * vw)[0] + half * P[i]["I_w"] * qd[iphi] ** 2
        M = sp.hessian(T, qd)  # eq. 4.43: M(q) = d^2 T / d qdot^2
        M = M.applyfunc(sp.expand)  # T is quadratic in qdot, M is a trig polynomial in psi
        self.timings["mass_matrix"] = time.perf_counter() - tic

        # Coriolis vector from Christoffel symbols of the first kind
        tic = time.perf_counter()
        dM = {k: M.diff(q[k]) for k in self.idx_psi}  # M depends on the headings only
        zero = sp.Integer(0)

        def dMdq(k: int, i: int, j: int) -> sp.Expr:
            return dM[k][i, j] if k in dM else zero

        C = sp.zeros(nq, 1)
        for i in range(nq):
            acc = []
            for j in range(nq):
                for k in range(nq):
                    gam = half * (dMdq(k, i, j) + dMdq(j, i, k) - dMdq(i, j, k))  # eq. 4.46
                    if gam != 0:
                        acc.append(gam * qd[j] * qd[k])  # eq. 4.45 (no sum over i, cf. eq. 4.47)
            C[i] = sp.Add(*acc)
        self.timings["coriolis"] = time.perf_counter() - tic

        # constraint matrix A(q): per segment lateral (at the axle), right, left rolling
        tic = time.perf_counter()
        rows = []
        for i in range(n_seg):
            rows.append(n[i].T * J_axle[i])  # n_i . dP_i/dt = 0 (axle, not CoM; cf. eq. 4.64)
            row_r = t[i].T * J_wr[i]
            row_r[0, self.idx_phi_r[i]] -= P[i]["r"]  # t_i . dw_r/dt - r_i phi_dot_ri = 0
            row_l = t[i].T * J_wl[i]
            row_l[0, self.idx_phi_l[i]] -= P[i]["r"]
            rows += [row_r, row_l]
        A = sp.Matrix.vstack(*rows)

        # analytic null space S(q) from the N-trailer kinematics u_i = J_i(beta_i) u_{i-1}
        r0, b0 = P[0]["r"], P[0]["b"]
        w = [r0 * (v[0] - v[1]) / (2 * b0)]
        s = [r0 * (v[0] + v[1]) / 2]
        for i in range(1, n_seg):
            beta = psi[i - 1] - psi[i]
            Li, Lhi = P[i]["L"], P[i]["Lh"]
            w.append(-(Lhi / Li) * sp.cos(beta) * w[i - 1] + sp.sin(beta) / Li * s[i - 1])
            s.append(Lhi * sp.sin(beta) * w[i - 1] + sp.cos(beta) * s[i - 1])
        qd_of_v = [zero] * nq
        qd_of_v[0] = s[0] * sp.cos(psi[0])
        qd_of_v[1] = s[0] * sp.sin(psi[0])
        for i in range(n_seg):
            qd_of_v[self.idx_psi[i]] = w[i]
            qd_of_v[self.idx_phi_r[i]] = (s[i] + P[i]["b"] * w[i]) / P[i]["r"]
            qd_of_v[self.idx_phi_l[i]] = (s[i] - P[i]["b"] * w[i]) / P[i]["r"]
        qd_of_v = sp.Matrix(qd_of_v)
        S = qd_of_v.jacobian(v)  # qdot = S(q) v (linear in v)
        Sv = S * v
        # eq. 4.72-4.73: S_dot = sum_j dS/dq_j (S v)_j  (S depends on the headings only)
        Sdot = sp.zeros(nq, 2)
        for j in self.idx_psi:
            Sdot += S.diff(q[j]) * Sv[j]
        B = sp.zeros(nq, 2)
        B[self.idx_phi_r[0], 0] = 1
        B[self.idx_phi_l[0], 1] = 1
        Bbar = (S.T * B).applyfunc(sp.simplify)  # small 2x2, exactly the identity
        self.timings["constraints_nullspace"] = time.perf_counter() - tic

        # reduced dynamics, eq. 4.74
        tic = time.perf_counter()
        qd_sub = dict(zip(qd, Sv))
        C_v = C.xreplace(qd_sub)  # C(q, S v)
        Mbar = S.T * M * S
        Cbar = S.T * (C_v + M * (Sdot * v))
        self.timings["projection"] = time.perf_counter() - tic

        # external generalized forces (full space)
        tic = time.perf_counter()
        sx, sy = self._value("s_x", self.slope[0]), self._value("s_y", self.slope[1])
        gg = self._value("g", self.g)

        def height(p: sp.Matrix) -> sp.Expr:
            return sx * p[0] + sy * p[1]

        V = sp.Integer(0)
        for i in range(n_seg):
            V += P[i]["m"] * gg * height(com[i])
            V += P[i]["m_w"] * gg * (height(wr[i]) + height(wl[i]))
        Q = -sp.Matrix([V]).jacobian(q).T  # Q_grav = -dV/dq
        rho = self._value("rho_air", self.rho_air)
        eps_d2 = self._value("eps_drag", self.eps_drag) ** 2
        eps_roll = self._value("eps_roll", self.eps_roll)
        for i in range(n_seg):
            cda = P[i]["Cd"] * P[i]["A"]
            if cda != 0 and rho != 0:
                vc = J_com[i] * qd
                F = -half * rho * cda * sp.sqrt((vc.T * vc)[0] + eps_d2) * vc  # eq. 4.59-4.62
                Q += J_com[i].T * F
            mun = self._value(f"mu_rr_{i}", self.mu_rr[i]) * self._value(f"N_w_{i}", self.wheel_normal_loads[i])
            if mun != 0:
                for Jw in (J_wr[i], J_wl[i]):
                    vw = (t[i].T * (Jw * qd))[0]
                    f = -mun * sp.tanh(vw / eps_roll)
                    Q += Jw.T * (f * t[i])
        Qbar = S.T * Q.xreplace(qd_sub)
        self.timings["forces"] = time.perf_counter() - tic

        self.expr = {
            "T": T, "V": V, "M": M, "C": C, "A": A, "S": S, "Sdot": Sdot, "B": B,
            "Bbar": Bbar, "Mbar": Mbar, "Cbar": Cbar, "Q": Q, "Qbar": Qbar,
            "positions": {"axle": axle, "com": com, "wheel_r": wr, "wheel_l": wl},
        }

        # lambdify (numpy backend, common sub-expression elimination)
        tic = time.perf_counter()
        ql, qdl, vl = list(q), list(qd), list(v)

        params = list(self._param_symbols)

        def lam(args, ex):
            # parameters (if symbolic) are the last argument of every function
            return sp.lambdify([*args, params], ex, modules="numpy", cse=True)

        self._f_M = lam([ql], M)
        self._f_C = lam([ql, qdl], C)
        self._f_A = lam([ql], A)
        self._f_S = lam([ql], S)
        self._f_Sdot = lam([ql, vl], Sdot)
        self._f_red = lam([ql, vl], (Mbar, Cbar))
        self._f_rhs = lam([ql, vl], (Sv, Mbar, Cbar - Qbar))
        self._f_Q = lam([ql, qdl], Q)
        self._f_V = lam([ql], V)
        self._pv = list(self._param_values)
        self.Bbar = np.array(Bbar.subs(dict(zip(params, self._pv))).tolist(), dtype=float)
        self.timings["lambdify"] = time.perf_counter() - tic

    def _self_check(self, n_points: int = 3, tol: float = 1e-10) -> None:
        """Numerically verify ``A S = 0`` and ``Bbar = I`` at random headings."""
        rng = np.random.default_rng(12345)
        for _ in range(n_points):
            qq = rng.uniform(-np.pi, np.pi, self.nq)
            res = np.max(np.abs(self.constraint_matrix(qq) @ self.null_space(qq)))
            if res > tol:
                raise RuntimeError(f"null space check failed: max|A S| = {res:g}")
        if not np.allclose(self.Bbar, np.eye(2), atol=1e-14, rtol=0.0):
            raise RuntimeError(f"Bbar = S^T B is not the identity: {self.Bbar}")

    def check_null_space_symbolic(self) -> bool:
        """Exact symbolic check of ``A(q) S(q) = 0``.

        Rewrites every entry of ``A S`` in complex exponentials and expands,
        which turns all trigonometric identities into polynomial ones.  Cost
        grows quickly with ``N``; meant for ``N <= 2``.

        Returns
        -------
        bool
            True if every entry of ``A S`` is identically zero.
        """
        AS = self.expr["A"] * self.expr["S"]
        return all(sp.expand(e.rewrite(sp.exp)) == 0 for e in AS)

    # ------------------------------------------------------------------
    # numeric API
    # ------------------------------------------------------------------
    def _q(self, q) -> np.ndarray:
        q = np.asarray(q, dtype=float).reshape(-1)
        if q.shape != (self.nq,):
            raise ValueError(f"q must have length {self.nq}, got {q.shape}")
        return q

    @staticmethod
    def _v(v) -> np.ndarray:
        v = np.asarray(v, dtype=float).reshape(-1)
        if v.shape != (2,):
            raise ValueError(f"v must have length 2, got {v.shape}")
        return v

    def mass_matrix(self, q) -> np.ndarray:
        """Full mass matrix ``M(q)`` (eq. 4.43), shape ``(nq, nq)``."""
        return np.array(self._f_M(self._q(q), self._pv), dtype=float)

    def coriolis(self, q, qdot) -> np.ndarray:
        """Full Coriolis/centrifugal vector ``C(q, qdot)`` (eq. 4.45), shape ``(nq,)``."""
        qdot = np.asarray(qdot, dtype=float).reshape(-1)
        return np.array(self._f_C(self._q(q), qdot, self._pv), dtype=float).reshape(-1)

    def constraint_matrix(self, q) -> np.ndarray:
        """Constraint matrix ``A(q)``, shape ``(3 (N + 1), nq)``; ``A qdot = 0``."""
        return np.array(self._f_A(self._q(q), self._pv), dtype=float)

    def null_space(self, q) -> np.ndarray:
        """Null-space matrix ``S(q)``, shape ``(nq, 2)``; ``qdot = S v``."""
        return np.array(self._f_S(self._q(q), self._pv), dtype=float)

    def null_space_dot(self, q, v) -> np.ndarray:
        """``S_dot(q, v)`` along ``qdot = S v`` (eq. 4.72-4.73), shape ``(nq, 2)``."""
        return np.array(self._f_Sdot(self._q(q), self._v(v), self._pv), dtype=float)

    def reduced(self, q, v) -> tuple[np.ndarray, np.ndarray]:
        """Reduced mass matrix and Coriolis vector (eq. 4.74).

        Returns
        -------
        Mbar : ndarray, shape (2, 2)
            ``S^T M S``.
        Cbar : ndarray, shape (2,)
            ``S^T (C(q, S v) + M S_dot v)``.
        """
        Mb, Cb = self._f_red(self._q(q), self._v(v), self._pv)
        return np.array(Mb, dtype=float), np.array(Cb, dtype=float).reshape(-1)

    def generalized_forces(self, q, qdot) -> np.ndarray:
        """External generalized forces ``Q(q, qdot)`` (gravity, drag, rolling), shape ``(nq,)``."""
        qdot = np.asarray(qdot, dtype=float).reshape(-1)
        return np.array(self._f_Q(self._q(q), qdot, self._pv), dtype=float).reshape(-1)

    def reduced_forces(self, q, v) -> np.ndarray:
        """Projected external forces ``S^T Q(q, S v)``, shape ``(2,)``."""
        qq, vv = self._q(q), self._v(v)
        return self.null_space(qq).T @ self.generalized_forces(qq, self.null_space(qq) @ vv)

    def rhs(self, t, state, tau_r, tau_l) -> np.ndarray:
        """Right-hand side of the reduced ODE.

        ``Mbar vdot = tau - Cbar + S^T Q``, ``qdot = S v``.

        Parameters
        ----------
        t : float
            Time (unused; the model is autonomous).
        state : array_like, shape (nq + 2,)
            ``[q, omega_r0, omega_l0]``.
        tau_r, tau_l : float
            Drive torques on the right/left tractor wheel [N m].

        Returns
        -------
        ndarray, shape (nq + 2,)
            ``[qdot, omega_r0_dot, omega_l0_dot]``.
        """
        state = np.asarray(state, dtype=float).reshape(-1)
        q, v = state[: self.nq], state[self.nq : self.nq + 2]
        qdot, Mb, h = self._f_rhs(q, v, self._pv)
        rhs_v = np.array([tau_r, tau_l], dtype=float) - np.asarray(h, dtype=float).reshape(-1)
        vdot = np.linalg.solve(np.asarray(Mb, dtype=float), rhs_v)
        return np.concatenate([np.asarray(qdot, dtype=float).reshape(-1), vdot])

    def rhs_full_space(self, t, state, tau_r, tau_l) -> np.ndarray:
        """The same right-hand side, computed as the dissertation does at run time.

        The lambdified full-space ``M(q)``, ``C(q, qdot)``, ``S(q)``, ``S_dot(q, v)``
        and ``Q(q, qdot)`` are evaluated and projected numerically every call
        (eq. 4.81-4.83): ``Mbar = S^T M S``, ``Cbar = S^T (C + M S_dot v)``,
        ``Mbar vdot = Bbar tau - Cbar + S^T Q``. Used by the benchmark.
        """
        state = np.asarray(state, dtype=float).reshape(-1)
        q, v = state[: self.nq], state[self.nq : self.nq + 2]
        S = np.asarray(self._f_S(q, self._pv), dtype=float)
        qdot = S @ v
        M = np.asarray(self._f_M(q, self._pv), dtype=float)
        C = np.asarray(self._f_C(q, qdot, self._pv), dtype=float).reshape(-1)
        Sdot = np.asarray(self._f_Sdot(q, v, self._pv), dtype=float)
        Q = np.asarray(self._f_Q(q, qdot, self._pv), dtype=float).reshape(-1)
        Mbar = S.T @ M @ S                                   # eq. 4.75
        Cbar = S.T @ (C + M @ (Sdot @ v))                    # eq. 4.74
        vdot = np.linalg.solve(Mbar, self.Bbar @ np.array([tau_r, tau_l]) - Cbar + S.T @ Q)   # eq. 4.83
        return np.concatenate([qdot, vdot])

    def kinetic_energy(self, q, v) -> float:
        """Kinetic energy ``1/2 v^T Mbar v`` (= ``1/2 qdot^T M qdot`` with ``qdot = S v``) [J]."""
        vv = self._v(v)
        Mb, _ = self.reduced(q, vv)
        return float(0.5 * vv @ Mb @ vv)

    def potential_energy(self, q) -> float:
        """Gravitational potential ``sum_k m_k g h(p_k)`` [J] (bodies at CoM, wheels at centres)."""
        return float(self._f_V(self._q(q), self._pv))
