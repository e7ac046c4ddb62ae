"""The FMI 2.0 Co-Simulation slave of the driver (runs inside Driver.fmu).

At each ``fmi2DoStep(t, h)`` it reads the vehicle's measurements at ``t``
(inputs), computes the torque commands for the step (outputs, held by the
master during ``[t, t + h]``) and advances its own states. Cycle and route are
structural; the controller gains are parameters (``controller.*``).
"""
from __future__ import annotations

import copy

from pythonfmu.default_experiment import DefaultExperiment

from gnt_driver.config import CONTROLLER, driver_from_dict
from gnt_driver.model import Driver
from gnt_driver.variables import BOOLEANS, INPUTS, OUTPUTS, parameter_variables

from .slave_base import TIME_VR, ProjectSlave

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
        return {"driver": self._driver.get_state(), "command": self._command}

    def _restore_model_state(self, state: dict) -> None:
        self._driver.set_state(state["driver"])
        self._command = tuple(state["command"]) if state["command"] else None
