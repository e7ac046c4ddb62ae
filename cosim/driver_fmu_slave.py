"""The FMI 2.0 Co-Simulation slave of the driver (runs inside Driver.fmu).

At each ``fmi2DoStep(t, h)`` it reads the vehicle's measurements at ``t``
(inputs), computes the torque commands for the step (outputs, held by the
master during ``[t, t + h]``) and advances its own states. Cycle and route are
structural; the controller gains are parameters (``controller.*``).
"""
from __future__ import annotations

import copy
import math

from pythonfmu.default_experiment import DefaultExperiment

from gnt_fmu.fmu_base import ERROR, TIME_VR, ProjectSlave
from gnt_fmu.variables import Variable

from .driver import Driver
from .driver_config import CONTROLLER, driver_from_dict

INPUTS = (Variable("v0", "m/s", "tractor forward speed"), Variable("w0", "rad/s", "tractor yaw rate"),
          Variable("x0", "m", "tractor axle midpoint x"), Variable("y0", "m", "tractor axle midpoint y"),
          Variable("psi0", "rad", "tractor heading"))
OUTPUTS = (Variable("tau_cmd_r", "N.m", "torque requested at the right wheel"),
           Variable("tau_cmd_l", "N.m", "torque requested at the left wheel"),
           Variable("v_ref", "m/s", "speed reference of the cycle"),
           Variable("distance", "m", "distance travelled (integral of v0)", min=0.0))
BOOLEANS = (("cycle_done", "the cycle has ended"),)


def parameter_variables():
    units = {"wheel_radius_m": "m", "mass_kg": "kg", "resistance_N": "N", "kp_speed_N_s_per_m": "N.s/m",
             "ki_speed_N_per_m": "N/m", "kp_yaw_Nm_s": "N.m.s/rad", "tau_max_Nm": "N.m", "lookahead_min_m": "m",
             "lookahead_gain_s": "s"}
    return [Variable(f"controller.{key}", units[key], f"driver {key}", min=0.0) for key in CONTROLLER]


class DriverSlave(ProjectSlave):
    DRIVER: dict = {}
    author = "gnt-fmu"
    description = "Driver: follows a speed cycle and a route (pure pursuit), commands the two wheel torques."
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=60.0, step_size=0.01)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._raw = copy.deepcopy(self.DRIVER)
        spec = driver_from_dict(self._raw)
        controller = self._raw.setdefault("controller", {})
        for key, (field, _) in CONTROLLER.items():
            controller.setdefault(key, getattr(spec, field))
        self._driver = None
        self._command = None
        self._register_all(inputs=INPUTS, outputs=OUTPUTS, booleans=BOOLEANS, parameters=parameter_variables())

    def _build(self) -> bool:
        spec = self._validated(driver_from_dict, self._current_raw())
        if spec is None:
            return False
        self._driver = Driver(spec)
        self._driver.state.time = self._start_time
        self._command = None
        return True

    def _measure(self):
        return [self._values[vr] for vr in self._input_vrs]

    def _advance(self, current_time, step_size, u) -> None:
        if not all(math.isfinite(v) for v in u):
            bad = [f"{v.name} = {x}" for v, x in zip(INPUTS, u) if not math.isfinite(x)]
            self._report(ERROR, f"fmi2DoStep at t = {current_time:.9g} s: input {', '.join(bad)}: must be finite")
            return
        v, w, x, y, psi = u
        self._command = self._driver.command(v, x, y, psi, w)
        self._driver.advance(step_size, v)
        self._values[TIME_VR] = current_time + step_size

    def _compute_outputs(self):
        d = self._driver
        if self._command is None:
            v, w, x, y, psi = self._measure()
            self._command = d.command(v, x, y, psi, w)
        v_ref, _ = d.reference_speed(d.state.time, d.state.distance)
        return {"tau_cmd_r": self._command[0], "tau_cmd_l": self._command[1], "v_ref": v_ref,
                "distance": d.state.distance, "cycle_done": bool(d.state.finished)}

    def _model_state(self) -> dict:
        st = self._driver.state
        return {"state": [st.time, st.distance, st.integral, st.route_index, st.finished],
                "command": self._command, "extra": [getattr(self._driver, "_error", 0.0),
                                                    getattr(self._driver, "_saturated", 0)]}

    def _restore_model_state(self, state: dict) -> None:
        st = self._driver.state
        st.time, st.distance, st.integral, st.route_index, st.finished = state["state"]
        self._command = tuple(state["command"]) if state["command"] else None
        self._driver._error, self._driver._saturated = state["extra"]
