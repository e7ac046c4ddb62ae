"""The FMI 2.0 Co-Simulation slave of the powertrain (runs inside Powertrain.fmu).

Steps :class:`powertrain.model.PowertrainModel`; phases, status channel,
parameters and FMU state come from :mod:`gnt_fmu.fmu_base`. A limit that starts
acting (empty battery, current limit, SOC ceiling, ...) is logged once per
episode as a warning; it never stops the simulation.
"""
from __future__ import annotations

import copy

import numpy as np
from pythonfmu.default_experiment import DefaultExperiment

from gnt_fmu.fmu_base import ERROR, TIME_VR, WARNING, ProjectSlave

from .config import powertrain_from_dict
from .model import PowertrainModel
from .variables import BOOLEAN_OUTPUTS, INPUTS, INTEGER_OUTPUTS, REAL_OUTPUTS, parameter_variables


class PowertrainSlave(ProjectSlave):
    """Two DC-motor drives and a battery: wheel speeds and torque requests in, wheel and brake torques out."""

    POWERTRAIN: dict = {}            # raw powertrain description (set by the generated script)
    author = "gnt-fmu"
    description = ("Electric drive of a differential-drive tractor: two brushed DC motors with gearboxes, "
                   "their choppers and one battery pack, with regenerative-braking limits and loss accounting.")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=0.01, tolerance=1e-8)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._raw = copy.deepcopy(self.POWERTRAIN)
        self._raw["integrator"] = {"rtol": 1e-8, "atol": 1e-9}
        self._model = None
        self._register_all(inputs=INPUTS, outputs=REAL_OUTPUTS, booleans=BOOLEAN_OUTPUTS, integers=INTEGER_OUTPUTS,
                           parameters=parameter_variables(self._raw))

    def _build(self) -> bool:
        raw = self._current_raw()
        numerics = raw.pop("integrator")
        pt = self._validated(powertrain_from_dict, raw)
        if pt is None:
            return False
        rtol, atol = numerics["rtol"], numerics["atol"]
        if not (0 < rtol < 1 and atol > 0):
            self._report(ERROR, f"parameter integrator.rtol = {rtol}, integrator.atol = {atol}: "
                                "rtol must be in (0, 1) and atol > 0")
            return False
        if self._tolerance is not None and 0 < self._tolerance < rtol:
            rtol = self._tolerance
        self._model = PowertrainModel(pt, rtol=rtol, atol=atol)
        self._model.t = self._start_time
        return True

    def _advance(self, current_time, step_size, u) -> None:
        model = self._model
        n_messages = len(model.messages)
        try:
            model.step(step_size, (u[0], u[1]), (u[2], u[3]))
        except RuntimeError as exc:
            self._report(ERROR, f"fmi2DoStep at t = {current_time:.9g} s: {exc}")
            self._phase = "terminated"
            return
        for message in model.messages[n_messages:]:
            self._report(WARNING, message)
        self._values[TIME_VR] = model.t

    def _compute_outputs(self, u):
        out = self._model.outputs()
        out["regen_limited"] = bool(out["regen_limited"])
        out["torque_limited"] = bool(out["torque_limited"])
        out["cause_r"], out["cause_l"] = int(out["cause_r"]), int(out["cause_l"])
        return out

    def _model_state(self) -> dict:
        m = self._model
        plan = m.plan
        return {"t": m.t, "x": m.x.tolist(), "omega": list(m.omega), "e_lost": dict(m.e_lost), "stored0": m.stored0,
                "active": sorted(m._active), "plan": {"i_ref": plan.i_ref, "braking": plan.braking,
                                                      "tau_brake": plan.tau_brake, "cause": plan.cause,
                                                      "tau_wheel": getattr(plan, "tau_wheel", [0.0, 0.0])}}

    def _restore_model_state(self, state: dict) -> None:
        m = self._model
        m.t, m.x, m.omega = state["t"], np.array(state["x"]), tuple(state["omega"])
        m.e_lost, m.stored0, m._active = dict(state["e_lost"]), state["stored0"], set(state["active"])
        for key, value in state["plan"].items():
            setattr(m.plan, key, list(value))
