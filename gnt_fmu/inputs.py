"""Input signals for the direct simulation: a number, an expression in t, or a CSV table.

``parse_signal("0.1")`` is a constant; ``parse_signal("0.1*np.sin(t)")`` an
expression in ``t`` [s] with numpy as ``np`` (and ``pi``); ``parse_signal("tau.csv")``
a table with a time column [s] and a value column, linearly interpolated and
held constant beyond its ends. A header row is optional.
"""
from __future__ import annotations

from pathlib import Path
from typing import Callable

import numpy as np


class SignalError(ValueError):
    pass


def _constant(value: float) -> Callable[[float], float]:
    return lambda t: value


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
    if np.any(np.diff(data[:, 0]) <= 0):
        raise SignalError(f"{name} = {str(path)!r}: time column must be strictly increasing")
    t_grid, values = data[:, 0].copy(), data[:, 1].copy()
    return lambda t: float(np.interp(t, t_grid, values))


def _expression(text: str, name: str) -> Callable[[float], float]:
    try:
        code = compile(text, f"<{name}>", "eval")
    except SyntaxError as exc:
        raise SignalError(f"{name} = {text!r}: not a number, a CSV file or a valid expression ({exc.msg})") from None
    scope = {"__builtins__": {}, "np": np, "pi": np.pi}

    def signal(t: float) -> float:
        return float(eval(code, scope, {"t": t}))

    return signal


def parse_signal(text: str, name: str = "signal") -> Callable[[float], float]:
    """A function of time [s] from a CLI argument; ``name`` is used in error messages."""
    text = str(text).strip()
    try:
        return _constant(float(text))
    except ValueError:
        pass
    path = Path(text)
    if path.suffix.lower() == ".csv":
        if not path.is_file():
            raise SignalError(f"{name} = {text!r}: file not found")
        return _table(path, name)
    signal = _expression(text, name)
    try:
        value = signal(0.0)
    except Exception as exc:  # any error of a user expression is reported, not raised
        raise SignalError(f"{name} = {text!r}: cannot evaluate at t = 0 ({type(exc).__name__}: {exc})") from None
    if not np.isfinite(value):
        raise SignalError(f"{name} = {text!r}: value at t = 0 is {value}, must be finite")
    return signal
