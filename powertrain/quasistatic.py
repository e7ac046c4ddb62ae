"""Quasi-static drive modes: an efficiency map, or the dissertation's lumped chain.

* ``map``: motor-plus-chopper efficiency ``eta(torque, speed)`` at the motor
  shaft over all four quadrants (as published, or normalized by base torque and
  speed, section 2.3.4) with the torque envelope of the same data. Bus power is
  ``P_m / eta`` when motoring and ``P_m * eta`` when generating; where the map's
  generating efficiency is 0 there is no regeneration (the map's speed floor).
  The map's loss is reported as ``P_loss_motor`` (it covers motor and chopper).
* ``lumped``: eq. 2.8 and 3.1, ``P_batt = P_wheel / (eta_bat eta_inv eta_mot
  eta_tr)`` when driving and ``eta_regen * P_wheel`` when braking (30 % in
  section 6.3.2, with the direction of the efficiency right, notes point 9); the
  pack is an ideal source at OCV(SOC). Regeneration losses are reported as
  ``P_loss_motor``.

Both share the gearbox (map mode), the battery limits and the friction-brake
split of :mod:`powertrain.control`; there is no electrical state.
"""
from __future__ import annotations

import numpy as np
from scipy.interpolate import RegularGridInterpolator

from . import control
from .components import Pack, motor_torque_for, wheel_torque
from .model import Point


class QuasiStaticDrive:
    def __init__(self, pt):
        self.pt = pt
        self.pack = Pack(pt.battery)
        if pt.mode == "map":
            em = pt.efficiency_map
            self._speed = np.asarray(em.speed_rad_s) * em.base_speed_rad_s
            self._torque = np.asarray(em.torque_Nm) * em.base_torque_Nm
            self._eta = RegularGridInterpolator((self._speed, self._torque), np.asarray(em.efficiency))
            positive = self._speed >= 0
            self._env_speed = self._speed[positive]
            self._env_torque = (np.asarray(em.torque_max_Nm) * em.base_torque_Nm)[positive]

    # ------------------------------------------------------------ per wheel
    def _envelope(self, w_m: float) -> float:
        return float(np.interp(abs(w_m), self._env_speed, self._env_torque))

    def _efficiency(self, tau_m: float, w_m: float) -> float:
        w = min(max(w_m, self._speed[0]), self._speed[-1])
        t = min(max(tau_m, self._torque[0]), self._torque[-1])
        return float(self._eta((w, t)))

    def _drive(self, tau_w: float, omega: float):
        """(power drawn [W], drive loss, gear loss, battery loss [W]) for one wheel at wheel torque tau_w.

        Map mode: the power drawn is at the bus (the pack model adds its own
        losses, the last entry is 0). Lumped mode: it is the chemical power.
        """
        pt = self.pt
        p_wheel = tau_w * omega
        if pt.mode == "lumped":
            lp = pt.lumped
            if p_wheel >= 0:
                bus = p_wheel / (lp.eta_inverter * lp.eta_motor * lp.eta_transmission)   # eq. 2.8
                chem = bus / lp.eta_battery
                return chem, bus - p_wheel, 0.0, chem - bus
            chem = lp.eta_regen * p_wheel               # eta_regen counts from the wheel to the chemistry
            return chem, chem - p_wheel, 0.0, 0.0
        g = pt.gearbox
        w_m = g.ratio * omega
        tau_m = motor_torque_for(tau_w, omega, g)
        p_m = tau_m * w_m
        eta = self._efficiency(tau_m, w_m)
        if p_m >= 0:
            bus = p_m / max(eta, 1e-6)
        else:
            bus = p_m * eta
        return bus, bus - p_m, p_m - p_wheel, 0.0

    def _bound(self, omega: float) -> float:
        """Largest |wheel torque| [N m] the drive itself can give at this wheel speed."""
        pt = self.pt
        if pt.mode == "lumped":
            lp = pt.lumped
            return min(lp.torque_max_Nm, lp.power_max_W / max(abs(omega), 1e-9))
        g = pt.gearbox
        return abs(wheel_torque(self._envelope(g.ratio * omega), 1.0, g))

    # ------------------------------------------------------------- per step
    def _battery(self, chem_or_bus: float, soc, v1, v2):
        """(V, I, chemical power) for a total load [W] (lumped: load is the chemical power)."""
        pack = self.pack
        ocv = pack.ocv(soc)
        if self.pt.mode == "lumped":
            return ocv, chem_or_bus / ocv, True
        v, i, feasible = pack.terminal(ocv - v1 - v2, chem_or_bus, 0.0)
        return v, i, feasible

    def _aux(self) -> tuple[float, float]:
        """(power drawn for the accessories [W], battery loss on it [W]); lumped: through eta_battery."""
        if self.pt.mode == "lumped":
            drawn = self.pt.P_aux_W / self.pt.lumped.eta_battery
            return drawn, drawn - self.pt.P_aux_W
        return self.pt.P_aux_W, 0.0

    def _load(self, torques, omega) -> float:
        """Total power drawn [W]: both wheels and the accessories."""
        return self._aux()[0] + sum(self._drive(tau_w, w)[0] for tau_w, w in zip(torques, omega))

    def plan(self, omega, tau_cmd, soc, v1, v2) -> control.Plan:
        pt, pack, b = self.pt, self.pack, self.pt.battery
        plan = control.Plan()
        plan.tau_wheel = [0.0, 0.0]
        torques = [0.0, 0.0]
        for s in (0, 1):
            cmd, w = tau_cmd[s], omega[s]
            holding = abs(w) <= control.STANDSTILL_RAD_S and cmd < 0.0      # hold on the brakes
            braking = (cmd * w < 0.0 and abs(w) > control.STANDSTILL_RAD_S) or holding
            plan.braking[s] = braking
            bound = 0.0 if holding else self._bound(w)
            magnitude = min(abs(cmd), bound)
            if holding:
                plan.cause[s] = control.SPEED_FLOOR
            elif magnitude < abs(cmd):
                plan.cause[s] = control.MOTOR_CURRENT if braking else control.DRIVE_MOTOR_CURRENT
                if braking:
                    plan.lost_wheel[s][control.MOTOR_CURRENT] += (abs(cmd) - magnitude) * abs(w)
            if braking and pt.mode == "map" and magnitude > 0:
                w_m = pt.gearbox.ratio * w
                if self._efficiency(motor_torque_for(-np.sign(w) * magnitude, w, pt.gearbox), w_m) <= 0:
                    plan.lost_wheel[s][control.SPEED_FLOOR] += magnitude * abs(w)
                    plan.cause[s] = control.SPEED_FLOOR
                    magnitude = 0.0
            torques[s] = np.sign(cmd) * magnitude

        def scaled(which, factor):
            return [t * factor if plan.braking[s] == which else t for s, t in enumerate(torques)]

        if any(plan.braking[s] and torques[s] for s in (0, 1)):
            if soc >= b.soc_max:
                factor, cause = 0.0, control.SOC_CEILING
            else:
                accept = pack.charge_limit(soc)
                factor = control._scale(lambda f: self._battery(self._load(scaled(True, f), omega), soc, v1, v2)[1]
                                        >= -accept)
                cause = control.CHARGE_LIMIT
            if factor < 1.0:
                for s in (0, 1):
                    if plan.braking[s] and torques[s]:
                        plan.lost_wheel[s][cause] += abs(torques[s]) * (1 - factor) * abs(omega[s])
                        plan.cause[s] = cause if plan.cause[s] == control.NONE else plan.cause[s]
                torques = scaled(True, factor)
        if any(not plan.braking[s] and torques[s] for s in (0, 1)):
            if soc <= b.soc_min:
                factor, cause = 0.0, control.SOC_FLOOR
            else:
                def terminal(f):
                    return self._battery(self._load(scaled(False, f), omega), soc, v1, v2)

                factor, cause = control.tightest_discharge_limit(
                    lambda f: terminal(f)[2] and terminal(f)[1] <= b.I_discharge_max_A,
                    lambda f: terminal(f)[2] and terminal(f)[0] >= pack.V_min)
            if factor < 1.0:
                for s in (0, 1):
                    if not plan.braking[s] and torques[s]:
                        plan.cause[s] = cause if plan.cause[s] == control.NONE else plan.cause[s]
                torques = scaled(False, factor)
        plan.tau_wheel = torques
        if soc <= b.soc_min:
            for s in (0, 1):
                if not plan.braking[s]:
                    plan.cause[s] = control.SOC_FLOOR
        for s in (0, 1):
            if plan.braking[s]:
                plan.tau_brake[s] = max(abs(tau_cmd[s]) - abs(torques[s]), 0.0)
                if abs(omega[s]) <= control.STANDSTILL_RAD_S and tau_cmd[s] < 0.0:    # held: the speed floor's
                    plan.lost_wheel[s][control.SPEED_FLOOR] = plan.tau_brake[s] * abs(omega[s])
        return plan

    def point(self, x, omega, plan) -> Point:
        pt, pack = self.pt, self.pack
        soc, v1, v2 = x[4], x[2], x[3]
        tau = getattr(plan, "tau_wheel", [0.0, 0.0])
        p_wheel = p_drive = p_gear = lumped_batt = 0.0
        for tau_w, w in zip(tau, omega):
            _, loss, gear, batt = self._drive(tau_w, w)
            p_wheel += tau_w * w
            p_drive += loss
            p_gear += gear
            lumped_batt += batt
        load = self._load(tau, omega)
        v, i, feasible = self._battery(load, soc, v1, v2)
        ocv = pack.ocv(soc)
        if pt.mode == "lumped":      # an ideal source at OCV behind eta_battery: V = OCV, I = P_terminal / OCV
            chem, loss_batt = load, lumped_batt + self._aux()[1]
            rates = (0.0, 0.0, -(chem / ocv) / pack.capacity_C)
            p_batt = chem - loss_batt
            i = p_batt / ocv
        else:
            ichem = pack.chemical_current(i)
            chem = ocv * ichem
            loss_batt = pack.loss(i, v1, v2, ocv)
            rates = (*pack.rc_rates(i, v1, v2), -ichem / pack.capacity_C)
            p_batt = v * i
        return Point(i=(0.0, 0.0), di=(0.0, 0.0), tau_wheel=tuple(tau), P_wheel=p_wheel, P_loss_motor=p_drive,
                     P_loss_chopper=0.0, P_loss_gear=p_gear, V_batt=v, I_batt=i, P_batt=p_batt,
                     P_loss_batt=loss_batt, P_chem=chem, ocv=ocv, feasible=feasible, rates=rates)

    def stored_energy(self, x) -> float:
        return self.pack.stored_rc_energy(x[2], x[3]) if self.pt.mode == "map" else 0.0

    def rhs(self, t, x, omega, plan) -> np.ndarray:
        p = self.point(x, omega, plan)
        return np.array([0.0, 0.0, p.rates[0], p.rates[1], p.rates[2], p.P_chem, max(-p.P_chem, 0.0), p.P_wheel,
                         p.P_loss_motor, p.P_loss_chopper, p.P_loss_gear, p.P_loss_batt, self.pt.P_aux_W])
