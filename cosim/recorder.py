"""results.csv, written as the co-simulation goes.

Columns: ``time``, then every output of every FMU as ``fmu.output`` in the
FMUs' order; every value as ``repr(float(...))`` (the shortest text that reads
back to the same double, so a rerun's file is byte-identical). A row is written
every output interval and at the last step; the file is flushed every 50 rows,
so that a long run can be watched (and plotted) while it goes, and at once
when an FMU fails, so that the results up to the failure stay on disk.
"""
from __future__ import annotations

import csv
from pathlib import Path

FLUSH_EVERY_ROWS = 50


def flatten(outputs: dict) -> dict:
    """FMU name -> {output -> value} as "fmu.output" -> value."""
    return {f"{name}.{key}": value for name, values in outputs.items() for key, value in values.items()}


class ResultsRecorder:
    """A context manager writing ``path``: the header on entering, the rows by :meth:`sample`."""

    def __init__(self, path: Path, components: dict, output_interval: float, h: float, n_steps: int):
        self.path = path
        self.columns = ["time"] + [c for comp in components.values() for c in comp.columns]
        self.every = max(1, int(round(output_interval / h)))     # steps between rows
        self.h, self.n_steps = h, n_steps

    def __enter__(self) -> "ResultsRecorder":
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._handle = self.path.open("w", newline="")
        self._writer = csv.writer(self._handle)
        self._writer.writerow(self.columns)
        return self

    def __exit__(self, *exc) -> None:
        self._handle.close()

    def write(self, t: float, outputs: dict) -> None:
        flat = flatten(outputs)
        self._writer.writerow([repr(float(t))] + [repr(float(flat[c])) for c in self.columns[1:]])

    def sample(self, steps_done: int, outputs: dict) -> None:
        """After step number ``steps_done`` (1, 2, ...): a row when an output interval is complete."""
        if steps_done % self.every == 0 or steps_done == self.n_steps:
            self.write(steps_done * self.h, outputs)
            if steps_done % (self.every * FLUSH_EVERY_ROWS) == 0:
                self._handle.flush()

    def stopped(self, t: float, outputs: dict) -> None:
        """An FMU failed in the step from ``t``: the last values read, at ``t``, and on disk now."""
        self.write(t, outputs)
        self._handle.flush()
