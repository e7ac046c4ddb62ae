"""Error-controlled time integration of :class:`gnt_fmu.model.GNTModel`.

:func:`advance` integrates from ``t0`` to ``t1`` with the inputs given as a
function of time (a constant for an FMU communication step); it is the one
integration routine both the direct simulation and the FMU wrapper use, so
both give the same answer for the same inputs. It stops early, with a
:class:`Jackknife` record, when a joint angle leaves ``model.jackknife_limit``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from scipy.integrate import solve_ivp

from .model import check_inputs


@dataclass(frozen=True)
class Tolerances:
    """Integrator settings: scipy method name, relative and absolute tolerance."""

    rtol: float = 1e-8
    atol: float = 1e-9
    method: str = "DOP853"
    max_step: float = np.inf    # s

    def __post_init__(self):
        problems = []
        if not 0 < self.rtol < 1:
            problems.append(f"rtol = {self.rtol}: must be in (0, 1)")
        if not self.atol > 0:
            problems.append(f"atol = {self.atol}: must be > 0")
        if self.method not in ("RK45", "DOP853", "Radau", "BDF", "LSODA", "RK23"):
            problems.append(f"method = {self.method!r}: must be one of RK45, DOP853, RK23, Radau, BDF, LSODA")
        if not self.max_step > 0:
            problems.append(f"max_step = {self.max_step}: must be > 0")
        if problems:
            raise ValueError("invalid integrator settings: " + "; ".join(problems))


@dataclass(frozen=True)
class Jackknife:
    """The stop event: time [s], joint index i (beta_i) and its angle [rad]."""

    time: float
    joint: int
    angle: float
    limit: float

    @property
    def message(self) -> str:
        return (f"jackknife at t = {self.time:.6g} s: |beta{self.joint}| = {abs(self.angle):.6g} rad "
                f"({np.degrees(self.angle):.4g} deg) exceeds the limit {self.limit:.6g} rad")


@dataclass
class Segment:
    """Result of one :func:`advance`: sample times, states (n, n_states), stop event."""

    t: np.ndarray
    x: np.ndarray
    jackknife: Jackknife | None = None
    n_rhs: int = 0
    messages: list = field(default_factory=list)


def _jackknife_event(model):
    limit = model.vehicle.options.jackknife_limit

    def margin(t, x, *args):
        beta = model.joint_angles(x)
        return limit - np.max(np.abs(beta)) if beta.size else 1.0

    margin.terminal = True
    margin.direction = -1
    return margin


def advance(model, x0: np.ndarray, t0: float, t1: float, inputs: Callable[[float], np.ndarray],
            tolerances: Tolerances = Tolerances(), t_eval: np.ndarray | None = None) -> Segment:
    """Integrate ``model`` from ``(t0, x0)`` to ``t1`` [s].

    ``inputs(t)`` returns the input vector (see :data:`gnt_fmu.model.INPUT_NAMES`).
    ``t_eval`` are the sample times to return (default: only ``t1``). Raises
    :class:`gnt_fmu.model.InputError` for an input that breaks its rule (checked
    at every evaluation, never integrated) and ``RuntimeError`` if the
    integrator fails (the message says why).
    """
    x0 = np.asarray(x0, dtype=float)
    if t1 <= t0:
        return Segment(t=np.array([t0]), x=x0[None, :].copy())
    events = [_jackknife_event(model)] if model.n_segments > 1 else None
    def rhs(t, x):
        u = inputs(t)
        check_inputs(u, t)
        return model.rhs(t, x, u)

    sol = solve_ivp(rhs, (t0, t1), x0, method=tolerances.method,
                    rtol=tolerances.rtol, atol=tolerances.atol, max_step=tolerances.max_step,
                    t_eval=np.array([t1]) if t_eval is None else t_eval, events=events)
    if sol.status == -1:
        t_fail = float(np.asarray(sol.t)[-1]) if len(sol.t) else t0
        raise RuntimeError(f"integration failed at t = {t_fail:.6g} s: {sol.message}")
    t, x = np.asarray(sol.t), np.asarray(sol.y).reshape(x0.size, -1).T
    jackknife = None
    if sol.status == 1 and sol.t_events[0].size:
        t_stop, x_stop = float(sol.t_events[0][0]), sol.y_events[0][0]
        beta = model.joint_angles(x_stop)
        joint = int(np.argmax(np.abs(beta)))
        jackknife = Jackknife(time=t_stop, joint=joint + 1, angle=float(beta[joint]),
                              limit=model.vehicle.options.jackknife_limit)
        keep = t < t_stop
        t = np.append(t[keep], t_stop)
        x = np.vstack([x[keep], x_stop[None, :]])
    return Segment(t=t, x=x, jackknife=jackknife, n_rhs=sol.nfev)
