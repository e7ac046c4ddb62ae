"""results.csv, written as the co-simulation goes.

Columns: ``time``, then every output of every FMU as ``fmu.output`` in the
FMUs' order (:class:`cosim.coupling.Wiring`); every value as ``repr(float(...))``
(the shortest text that reads back to the same double, so a rerun's file is
byte-identical). A row is written every output interval and at the last step.
Rows are kept in a preallocated array and written out when it is full, at
least every second of wall time (so that a long run can be watched and
plotted while it goes), and at once when an FMU fails, so that the results up
to the failure stay on disk.
"""
from __future__ import annotations

import time as _time
from pathlib import Path

import numpy as np

FLUSH_EVERY_S = 1.0        # wall time between writes at most
BUFFER_ROWS = 4096


class ResultsRecorder:
    """A context manager writing ``path``: the header on entering, the rows by :meth:`sample`."""

    def __init__(self, path: Path, columns: list[str], output_interval: float, h: float, n_steps: int):
        self.path = path
        self.columns = ["time", *columns]
        self.every = max(1, int(round(output_interval / h)))     # steps between rows
        self.h, self.n_steps = h, n_steps
        self._rows = np.empty((BUFFER_ROWS, len(self.columns)))
        self._n = 0

    def __enter__(self) -> "ResultsRecorder":
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._handle = self.path.open("w", newline="")
        self._handle.write(",".join(self.columns) + "\r\n")      # as csv.writer wrote it
        self._last_flush = _time.perf_counter()
        return self

    def __exit__(self, *exc) -> None:
        self.flush()
        self._handle.close()

    def write(self, t: float, row: np.ndarray) -> None:
        """A row at time ``t`` [s] with the outputs ``row`` (in ``columns`` order, without the time)."""
        buffer = self._rows[self._n]
        buffer[0] = t
        buffer[1:] = row
        self._n += 1
        if self._n == BUFFER_ROWS or _time.perf_counter() - self._last_flush >= FLUSH_EVERY_S:
            self.flush()

    def flush(self) -> None:
        """Write the buffered rows and flush the file."""
        if self._n:
            self._handle.write("".join(",".join(map(repr, r)) + "\r\n" for r in self._rows[:self._n].tolist()))
            self._n = 0
        self._handle.flush()
        self._last_flush = _time.perf_counter()

    def sample(self, steps_done: int, row: np.ndarray) -> None:
        """After step number ``steps_done`` (1, 2, ...): a row when an output interval is complete."""
        if steps_done % self.every == 0 or steps_done == self.n_steps:
            self.write(steps_done * self.h, row)

    def stopped(self, t: float, row: np.ndarray) -> None:
        """An FMU failed in the step from ``t``: the last values read, at ``t``, and on disk now."""
        self.write(t, row)
        self.flush()
