"""A progress bar on stderr for a co-simulation run: silent for the first 2 s (short runs print
nothing), then at most twice a second, and once at the end."""
from __future__ import annotations

import sys
import time as _time


class Progress:
    def __init__(self, t_end: float, enabled: bool = True):
        self.t_end, self.enabled = t_end, enabled
        self.start = _time.perf_counter()
        self.last = 0.0

    def __call__(self, t: float, done: bool = False) -> None:
        now = _time.perf_counter() - self.start
        if not self.enabled or (now < 2.0 and not done) or (now - self.last < 0.5 and not done):
            return
        self.last = now
        frac = min(t / self.t_end, 1.0)
        eta = now / frac - now if frac > 0 else float("nan")
        print(f"\r[{'#' * int(30 * frac):<30}] t = {t:8.2f} / {self.t_end:g} s  {100 * frac:5.1f} %  "
              f"elapsed {now:6.1f} s  eta {eta:6.1f} s", end="\n" if done else "", file=sys.stderr, flush=True)
