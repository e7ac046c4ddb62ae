"""The GNT model as a pure right-hand side ``rhs(t, x, u) -> xdot``.

State vector ``x`` (length ``3 (N+1) + 4 + 6``):

=========================  =======  ===============================================
slice                      unit     content
=========================  =======  ===============================================
``x[0:2]``                 m        tractor axle midpoint (x, y)
``x[2:3+N]``               rad      headings psi_0..psi_N
``x[3+N:3+N+2(N+1)]``      rad      wheel spin angles, eq. 4.32 order (phi_rN, phi_lN, ..., phi_r0, phi_l0)
next 2                     rad/s    omega_r0, omega_l0 (the reduced velocities nu)
last 6                     J        E_mech, E_regen, E_drag, E_roll, E_brake, E_grav
=========================  =======  ===============================================

Input vector ``u`` (:data:`INPUT_NAMES`): drive torques ``tau_r0, tau_l0`` [N m]
(positive drives the wheel forward), friction-brake torque magnitudes
``tau_brake_r0, tau_brake_l0`` [N m] (>= 0), and an extra terrain gradient
``slope_x, slope_y`` [1] added to the vehicle's height field.

The energies are integrated with the motion (quadrature states), so that the
work-energy balance is checked to the integrator's accuracy. Nothing here knows
about FMI: the FMU wrapper only calls :meth:`GNTModel.rhs` and
:meth:`GNTModel.outputs` between communication points.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import dynamics, forces, kinematics, power
from .terrain import HeightField

INPUT_NAMES = ("tau_r0", "tau_l0", "tau_brake_r0", "tau_brake_l0", "slope_x", "slope_y")
ENERGY_NAMES = ("E_mech", "E_regen", "E_drag", "E_roll", "E_brake", "E_grav")


@dataclass
class ModelParameters:
    """Per-segment parameter arrays (length N+1) in SI units, derived once from a Vehicle."""

    a: np.ndarray
    b: np.ndarray
    m: np.ndarray
    m_w: np.ndarray
    mu_rr: np.ndarray
    axle_loads: np.ndarray   # static axle load on flat ground [N]
    drag_coef: np.ndarray    # 1/2 rho Cd A [kg/m]
    Mw: np.ndarray           # segment yaw inertia in its twist [kg m2]
    Mv: np.ndarray           # segment forward inertia [kg]
    m_a: np.ndarray          # m a [kg m]
    g: float
    v_eps_roll: float
    v_eps_drag: float
    omega_eps_brake: float

    @classmethod
    def from_vehicle(cls, vehicle) -> "ModelParameters":
        col = vehicle.column
        Mw, Mv = dynamics.segment_inertias(vehicle)
        opts = vehicle.options
        return cls(a=col("a"), b=col("b"), m=col("m"), m_w=col("m_w"),
                   mu_rr=np.asarray(vehicle.terrain.mu_rr, dtype=float),
                   axle_loads=forces.static_axle_loads(vehicle),
                   drag_coef=0.5 * vehicle.environment.rho_air * col("Cd") * col("A"),
                   Mw=Mw, Mv=Mv, m_a=col("m") * col("a"), g=vehicle.environment.g,
                   v_eps_roll=opts.v_eps_roll, v_eps_drag=opts.v_eps_drag,
                   omega_eps_brake=opts.omega_eps_brake)


@dataclass
class Evaluation:
    """Everything computed at one (x, u): kinematics, forces, powers, accelerations."""

    psi: np.ndarray
    twists: kinematics.ChainTwists
    axles: np.ndarray
    com: np.ndarray
    wheel_right: np.ndarray
    wheel_left: np.ndarray
    nu: np.ndarray
    nu_dot: np.ndarray
    tau_drive: np.ndarray
    tau_brake: np.ndarray      # signed brake torque on the wheels [N m]
    Mbar: np.ndarray
    Cbar: np.ndarray
    Gbar: np.ndarray           # generalized gravity force on the left-hand side (eq. 4.81)
    Qbar: np.ndarray           # drag + rolling resistance on the left-hand side
    drag_force: np.ndarray     # per body [N]
    powers: dict


class GNTModel:
    """Rigid GNT under pure rolling: 2 degrees of freedom, O(N) right-hand side.

    Parameters
    ----------
    vehicle : gnt_fmu.config.Vehicle
        A validated vehicle description.
    """

    def __init__(self, vehicle):
        self.vehicle = vehicle
        self.n_segments = len(vehicle.segments)
        self.geometry = kinematics.ChainGeometry.from_vehicle(vehicle)
        self.params = ModelParameters.from_vehicle(vehicle)
        self.height = HeightField.from_spec(vehicle.terrain)
        n = self.n_segments
        self.i_psi = slice(2, 2 + n)
        self.i_phi = slice(2 + n, 2 + 3 * n)
        self.i_nu = slice(2 + 3 * n, 4 + 3 * n)
        self.i_energy = slice(4 + 3 * n, 4 + 3 * n + len(ENERGY_NAMES))
        self.n_states = 4 + 3 * n + len(ENERGY_NAMES)
        # wheel spin rows of eq. 4.32: segment N first, right before left
        order = np.arange(n)[::-1]
        self._phi_segment = np.repeat(order, 2)
        self._phi_right = np.tile([True, False], n)
        self._wheel_radius = np.asarray(self.geometry.r, dtype=float)

    # ------------------------------------------------------------------ state
    def initial_state(self, initial=None) -> np.ndarray:
        """State vector from an InitialState (default: the vehicle file's)."""
        init = initial or self.vehicle.initial
        x = np.zeros(self.n_states)
        x[0:2] = (init.x, init.y)
        x[self.i_psi] = init.psi
        x[self.i_nu] = (init.omega_r0, init.omega_l0)
        return x

    def joint_angles(self, x) -> np.ndarray:
        return kinematics.joint_angles(x[self.i_psi])

    # --------------------------------------------------------------- physics
    def evaluate(self, x, u) -> Evaluation:
        """All model quantities at state ``x`` and input ``u`` (see module doc)."""
        p = self.params
        psi = x[self.i_psi]
        nu = x[self.i_nu]
        extra_slope = (u[4], u[5])
        tw = kinematics.chain_twists(self.geometry, psi, nu)
        cos_psi, sin_psi = np.cos(psi), np.sin(psi)
        axles = kinematics.axle_positions(self.geometry, x[0], x[1], psi)
        com, right, left = kinematics.body_points(self.geometry, axles, psi)
        grad_com = self.height.gradient(com[:, 0], com[:, 1], extra_slope)
        grad_r = self.height.gradient(right[:, 0], right[:, 1], extra_slope)
        grad_l = self.height.gradient(left[:, 0], left[:, 1], extra_slope)

        q_grav = forces.gravity_forces(p, cos_psi, sin_psi, grad_com, grad_r, grad_l)
        normal_r, normal_l = forces.wheel_normal_loads(p, grad_r, grad_l)
        q_roll, p_roll = forces.rolling_resistance(p, tw.w, tw.v, normal_r, normal_l)
        q_drag, p_drag, drag_force = forces.aerodynamic_drag(p, tw.w, tw.v)
        tau_drive = np.array((u[0], u[1]), dtype=float)
        tau_brake, p_brake = forces.brake_torques((u[2], u[3]), nu, p.omega_eps_brake)

        Mbar = dynamics.reduced_mass_matrix(tw.K, p.Mw, p.Mv)
        Cbar = dynamics.reduced_bias(tw.K, tw.c, p.Mw, p.Mv, dynamics.gyroscopic_terms(p.m_a, tw.w, tw.v))
        Gbar = -dynamics.project(tw.K, q_grav)
        Qbar = -dynamics.project(tw.K, q_roll + q_drag)
        # eq. 4.83 with the sign of the notes (point 4), plus the brake torques
        nu_dot = np.linalg.solve(Mbar, tau_drive + tau_brake - Cbar - Gbar - Qbar)
        powers = power.instantaneous_powers(
            tau_drive=tau_drive, nu=nu, p_drag=p_drag, p_roll=p_roll, p_brake=p_brake,
            p_grav=float(Gbar @ nu))
        return Evaluation(psi=psi, twists=tw, axles=axles, com=com, wheel_right=right, wheel_left=left,
                          nu=nu, nu_dot=nu_dot, tau_drive=tau_drive, tau_brake=tau_brake, Mbar=Mbar,
                          Cbar=Cbar, Gbar=Gbar, Qbar=Qbar, drag_force=drag_force, powers=powers)

    def rhs(self, t, x, u) -> np.ndarray:
        """d x / d t at time ``t`` [s] (unused: the model is autonomous given u)."""
        ev = self.evaluate(x, u)
        tw, p = ev.twists, self.params
        xdot = np.empty_like(x)
        xdot[0] = tw.v[0] * np.cos(ev.psi[0])          # eq. 4.82: qdot = S(q) nu
        xdot[1] = tw.v[0] * np.sin(ev.psi[0])
        xdot[self.i_psi] = tw.w
        seg = self._phi_segment
        sign = np.where(self._phi_right, 1.0, -1.0)
        xdot[self.i_phi] = (tw.v[seg] + sign * p.b[seg] * tw.w[seg]) / self._wheel_radius[seg]
        xdot[self.i_nu] = ev.nu_dot
        pw = ev.powers
        xdot[self.i_energy] = (pw["P_mech"], pw["P_regen"], pw["P_drag"], pw["P_roll"],
                               pw["P_brake"], pw["P_grav"])
        return xdot

    # --------------------------------------------------------------- energies
    def kinetic_energy(self, x) -> float:
        tw = kinematics.chain_twists(self.geometry, x[self.i_psi], x[self.i_nu])
        return dynamics.kinetic_energy(tw.w, tw.v, self.params.Mw, self.params.Mv)

    def potential_energy(self, x, extra_slope=(0.0, 0.0)) -> float:
        """PE = sum m g h over bodies and wheels [J], zero at h = 0."""
        psi = x[self.i_psi]
        axles = kinematics.axle_positions(self.geometry, x[0], x[1], psi)
        com, right, left = kinematics.body_points(self.geometry, axles, psi)
        p = self.params
        h = self.height.height
        return p.g * float(np.dot(p.m, h(com[:, 0], com[:, 1], extra_slope))
                           + np.dot(p.m_w, h(right[:, 0], right[:, 1], extra_slope))
                           + np.dot(p.m_w, h(left[:, 0], left[:, 1], extra_slope)))

    # ---------------------------------------------------------------- outputs
    def output_names(self) -> list[str]:
        """Result column names (the GNT FMU's outputs), in order."""
        n = self.n_segments
        names = ["x0", "y0", "psi0"]
        for i in range(1, n):
            names += [f"x{i}", f"y{i}", f"psi{i}"]
        names += [f"beta{i}" for i in range(1, n)]
        names += ["omega_r0", "omega_l0", "v0", "w0"]
        names += list(power.POWER_NAMES) + ["eta"] + list(ENERGY_NAMES) + ["KE", "PE"]
        return names

    def outputs(self, x, u) -> dict[str, float]:
        """Output values at (x, u), keyed by :meth:`output_names`."""
        ev = self.evaluate(x, u)
        n = self.n_segments
        out = {}
        for i in range(n):
            out[f"x{i}"], out[f"y{i}"] = float(ev.axles[i, 0]), float(ev.axles[i, 1])
            out[f"psi{i}"] = float(ev.psi[i])
        for i, beta in enumerate(kinematics.joint_angles(ev.psi), start=1):
            out[f"beta{i}"] = float(beta)
        out["omega_r0"], out["omega_l0"] = float(ev.nu[0]), float(ev.nu[1])
        out["v0"], out["w0"] = float(ev.twists.v[0]), float(ev.twists.w[0])
        out.update(ev.powers)
        out["eta"] = power.instantaneous_efficiency(ev.powers)
        out.update(zip(ENERGY_NAMES, (float(e) for e in x[self.i_energy])))
        out["KE"] = dynamics.kinetic_energy(ev.twists.w, ev.twists.v, self.params.Mw, self.params.Mv)
        out["PE"] = self.potential_energy(x, (u[4], u[5]))
        return {name: out[name] for name in self.output_names()}
