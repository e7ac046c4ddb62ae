"""Monolithic reference: driver, powertrain and vehicle as one ODE in one process, no FMU boundary.

The same equations as the three FMUs, integrated together with tight
tolerances (LSODA: the armature currents make the system stiff):

* vehicle: :class:`gnt_fmu.model.GNTModel` with the wheel and friction-brake
  torques of the powertrain at the same instant;
* powertrain: :class:`powertrain.model.PhysicalDrive` (or the quasi-static
  drives), its torque allocation re-evaluated continuously instead of once per
  communication step;
* driver: :class:`cosim.driver.Driver` evaluated continuously, its PI integral
  and travelled distance as states.

What differs from the co-simulation is only the coupling: sampled and held
inputs against continuous ones. That difference is the co-simulation error.
"""
from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from gnt_fmu import GNTModel, load_vehicle
from powertrain import load_powertrain
from powertrain.model import N_STATE, PowertrainModel

from gnt_driver.model import Driver
from gnt_driver.config import load_driver


class Monolithic:
    def __init__(self, scenario):
        self.vehicle = GNTModel(load_vehicle(scenario.vehicle))
        self.power = PowertrainModel(load_powertrain(scenario.powertrain))
        self.driver = Driver(load_driver(scenario.driver))
        self.scenario = scenario
        n = self.vehicle.n_states
        self.i_pt = slice(n, n + N_STATE)
        self.i_drv = slice(n + N_STATE, n + N_STATE + 2)

    def initial_state(self) -> np.ndarray:
        return np.concatenate([self.vehicle.initial_state(), self.power.x, [0.0, 0.0]])

    def rhs(self, t, X):
        veh, drv = self.vehicle, self.driver
        xv, x_pt = X[:veh.n_states], X[self.i_pt]
        integral, distance = X[self.i_drv]
        ev = veh.evaluate(xv, (0.0, 0.0, 0.0, 0.0, 0.0, 0.0))      # kinematics for the driver
        v, w = ev.twists.v[0], ev.twists.w[0]
        st = drv.state
        st.time, st.distance, st.integral = t, distance, integral
        tau_cmd = drv.command(v, ev.points.axle_x[0], ev.points.axle_y[0], ev.psi[0], w)
        omega = tuple(xv[veh.i_nu])
        plan = self.power.drive.plan(omega, tau_cmd, x_pt[4], x_pt[2], x_pt[3])   # soc, v1, v2
        point = self.power.drive.point(x_pt, omega, plan)
        u = np.array([point.tau_wheel[0], point.tau_wheel[1], plan.tau_brake[0], plan.tau_brake[1], 0.0, 0.0])
        return np.concatenate([veh.rhs(t, xv, u), self.power.drive.rhs(t, x_pt, omega, plan),
                               [drv.integral_rate(), v]])

    def run(self, t_end: float | None = None, rtol: float = 1e-8, atol: float = 1e-9) -> dict:
        t_end = t_end or self.scenario.t_end
        sol = solve_ivp(self.rhs, (0.0, t_end), self.initial_state(), method="LSODA", rtol=rtol, atol=atol)
        if sol.status < 0:
            raise RuntimeError(f"monolithic reference failed at t = {sol.t[-1]:.6g} s: {sol.message}")
        X = sol.y[:, -1]
        veh = self.vehicle
        xv, x_pt = X[:veh.n_states], X[self.i_pt]
        names = ("E_batt", "E_regen_batt")
        energies = dict(zip(("E_batt", "E_regen_batt"), x_pt[5:7]))
        return {"gnt.x0": float(xv[0]), "gnt.y0": float(xv[1]), "powertrain.E_batt": float(energies[names[0]]),
                "powertrain.E_regen_batt": float(energies[names[1]]), "powertrain.SOC": float(x_pt[4]),
                "driver.distance": float(X[self.i_drv][1]), "n_rhs": int(sol.nfev)}
