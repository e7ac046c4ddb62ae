"""Input signals for the direct simulation: a number, an expression in t, or a CSV table.

``parse_signal("0.1")`` is a constant; ``parse_signal("0.1*np.sin(t)")`` an
expression in ``t`` [s] of the small language of :mod:`gnt_fmu.expressions`
(never ``eval``-ed); ``parse_signal("tau.csv")`` a table with a time column [s]
and a value column, linearly interpolated and held constant beyond its ends. A
header row is optional. Every value must be finite: a constant, a table cell
or an expression's value at t = 0 that is not is an error before any run.
"""
from __future__ import annotations

from pathlib import Path
from typing import Callable

import numpy as np

from .expressions import ExpressionError, compile_expression


class SignalError(ValueError):
    """A signal text that is not a finite number, a readable table or an allowed expression."""


class _Constant:
    def __init__(self, value: float):
        self.minimum = self.value = value

    def __call__(self, t: float) -> float:
        return self.value


class _Table:
    """Linear interpolation in a (time, value) table, held beyond its ends."""

    def __init__(self, times: np.ndarray, values: np.ndarray):
        self.times, self.values = times, values
        self.minimum = float(values.min())

    def __call__(self, t: float) -> float:
        return float(np.interp(t, self.times, self.values))


def _table(path: Path, name: str) -> Callable[[float], float]:
    rows = [line.split(",") for line in path.read_text().splitlines() if line.strip()]
    try:
        float(rows[0][0])
    except (ValueError, IndexError):
        rows = rows[1:]                     # header row
    try:
        data = np.array([[float(c) for c in r[:2]] for r in rows])
    except ValueError as exc:
        raise SignalError(f"{name} = {str(path)!r}: not a numeric two-column table ({exc})") from None
    if data.ndim != 2 or data.shape[0] < 1 or data.shape[1] != 2:
        raise SignalError(f"{name} = {str(path)!r}: needs rows of 'time, value'")
    if not np.all(np.isfinite(data)):
        raise SignalError(f"{name} = {str(path)!r}: every time and value must be finite")
    if np.any(np.diff(data[:, 0]) <= 0):
        raise SignalError(f"{name} = {str(path)!r}: time column must be strictly increasing")
    return _Table(data[:, 0].copy(), data[:, 1].copy())


def parse_signal(text: str, name: str = "signal", minimum: float | None = None) -> Callable[[float], float]:
    """A function of time [s] from a CLI argument; ``name`` is used in error messages.

    ``minimum``: the smallest allowed value (a brake torque magnitude: 0),
    checked for a constant, every table value and an expression at t = 0.
    """
    signal = _parse(str(text).strip(), name)
    if minimum is not None:
        low, where = getattr(signal, "minimum", None), "its smallest value is"
        if low is None:                          # an expression: known at t = 0 before the run
            low, where = signal(0.0), "its value at t = 0 is"
        if low < minimum:
            raise SignalError(f"{name} = {str(text).strip()!r}: must be >= {minimum:g}, {where} {low:g}")
    return signal


def _parse(text: str, name: str) -> Callable[[float], float]:
    try:
        value = float(text)
    except ValueError:
        pass
    else:
        if not np.isfinite(value):
            raise SignalError(f"{name} = {text!r}: must be finite")
        return _Constant(value)
    path = Path(text)
    if path.suffix.lower() == ".csv":
        if not path.is_file():
            raise SignalError(f"{name} = {text!r}: file not found")
        return _table(path, name)
    try:
        signal = compile_expression(text, name)
    except ExpressionError as exc:
        raise SignalError(str(exc)) from None
    try:       # numpy's warnings (np.where evaluates both branches) do not make a finite value wrong
        with np.errstate(all="ignore"):
            value = signal(0.0)
    except Exception as exc:  # any error of a user expression is reported, not raised
        raise SignalError(f"{name} = {text!r}: cannot evaluate at t = 0 ({type(exc).__name__}: {exc})") from None
    if not np.isfinite(value):
        raise SignalError(f"{name} = {text!r}: value at t = 0 is {value}, must be finite")
    return signal
