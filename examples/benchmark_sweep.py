"""Benchmark of sizing studies: throughput with 1 and 2 local worker processes (prints numbers; not a test).

The same 8-point grid (4 gear ratios x 2 payloads on the default field's
first 20 s) run into fresh directories with 1 and then 2 workers, in this
run; FMU builds are done before the clock starts (prepare), so the numbers
are co-simulation throughput. Target: at least 1.8x with 2 workers.

Run:  python examples/benchmark_sweep.py [--t-end 20]
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from gnt_studies.study import load_study  # noqa: E402
from gnt_studies.executors import local_results  # noqa: E402
from gnt_studies.runner import prepare  # noqa: E402

STUDY = """[study]
base = "{base}"
design = "grid"
[fixed]
"simulation.t_end_s" = {t_end}
[[factor]]
key = "powertrain.gearbox.ratio"
values = [65.0, 75.0, 85.0, 95.0]
[[factor]]
key = "vehicle.payload_kg"
values = [0.0, 30.0]
"""


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--t-end", type=float, default=20.0, help="mission length per point [s]")
    args = parser.parse_args(argv)
    base = Path(__file__).resolve().parent / "studies" / "short_mission.toml"
    rates = {}
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "study.toml"
        path.write_text(STUDY.format(base=base, t_end=args.t_end))
        study = load_study(path)
        for workers in (1, 2):
            jobs, _, _ = prepare(study, Path(tmp) / f"w{workers}", log=lambda m: None)
            start = time.perf_counter()
            rows = list(local_results(jobs, workers))
            wall = time.perf_counter() - start
            ok = sum(r["status"] == "ok" for r in rows)
            rates[workers] = len(rows) / wall * 60.0
            print(f"{workers} worker(s): {len(rows)} points ({ok} ok) of {args.t_end:g} s in {wall:.1f} s: "
                  f"{rates[workers]:.1f} points/min", flush=True)
    print(f"speed-up with 2 workers: {rates[2] / rates[1]:.2f}x (target >= 1.8x)")


if __name__ == "__main__":
    main()
