"""The FMI 2.0 Co-Simulation slave of the driver (runs inside Driver.fmu).

At each ``fmi2DoStep(t, h)`` it reads the vehicle's measurements at ``t``
(inputs), computes the torque commands for the step (outputs, held by the
master during ``[t, t + h]``) and advances its own states. Cycle and route are
structural; the controller gains are parameters (``controller.*``).
"""
from __future__ import annotations

import copy

from pythonfmu.default_experiment import DefaultExperiment

from gnt_fmu.fmu_base import TIME_VR, ProjectSlave
from gnt_fmu.variables import Variable

from .driver import Driver
from .driver_config import CONTROLLER, driver_from_dict

# Physical bounds of the measurements (beyond them fmi2DoStep is an fmi2Error naming the input).
SPEED_MAX_M_S, YAW_RATE_MAX_RAD_S, POSITION_MAX_M, ANGLE_MAX_RAD = 1e3, 1e3, 1e7, 1e6
INPUTS = (Variable("v0", "m/s", "tractor forward speed", min=-SPEED_MAX_M_S, max=SPEED_MAX_M_S),
          Variable("w0", "rad/s", "tractor yaw rate", min=-YAW_RATE_MAX_RAD_S, max=YAW_RATE_MAX_RAD_S),
          Variable("x0", "m", "tractor axle midpoint x", min=-POSITION_MAX_M, max=POSITION_MAX_M),
          Variable("y0", "m", "tractor axle midpoint y", min=-POSITION_MAX_M, max=POSITION_MAX_M),
          Variable("psi0", "rad", "tractor heading", min=-ANGLE_MAX_RAD, max=ANGLE_MAX_RAD))
OUTPUTS = (Variable("tau_cmd_r", "N.m", "torque requested at the right wheel"),
           Variable("tau_cmd_l", "N.m", "torque requested at the left wheel"),
           Variable("v_ref", "m/s", "speed reference of the cycle"),
           Variable("distance", "m", "distance travelled (integral of v0)", min=0.0))
BOOLEANS = (("cycle_done", "the cycle has ended"),)


def parameter_variables():
    return [Variable(f"controller.{key}", k.unit, f"driver: {k.description}", min=k.min, max=k.max)
            for key, k in CONTROLLER.items()]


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
        for key, declared in CONTROLLER.items():
            controller.setdefault(key, getattr(spec, declared.field))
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

    def _advance(self, current_time, step_size, u) -> None:
        v, w, x, y, psi = u
        self._command = self._driver.command(v, x, y, psi, w)
        self._driver.advance(step_size, v)
        self._values[TIME_VR] = current_time + step_size

    def _compute_outputs(self, u):
        d = self._driver
        command = self._command
        if command is None:               # before the first step: from the inputs as they are set now
            v, w, x, y, psi = u
            command = d.command(v, x, y, psi, w)
        v_ref, _ = d.reference_speed(d.state.time, d.state.distance)
        return {"tau_cmd_r": command[0], "tau_cmd_l": command[1], "v_ref": v_ref,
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
