"""Inputs, outputs and parameters of Driver.fmu, with units and bounds (one table for the FMU and docs).

Parameter names are the driver file's ``[controller]`` keys; unit, bounds and
description come from their declaration (:data:`gnt_driver.config.CONTROLLER`).
"""
from __future__ import annotations

from gnt_kit.variables import Variable

from .config import CONTROLLER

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
    return [k.variable(f"controller.{key}", f"driver: {k.description}")
            for key, k in CONTROLLER.items()]
