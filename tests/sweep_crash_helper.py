"""A point runner for test_sweep that kills its worker process the first time it sees a job
(imported by spawned worker processes, hence a module of its own)."""
import os
from pathlib import Path


def crash_once(job):
    marker = Path(job.out_dir) / "crashed-once"
    if job.id == "crashes" and not marker.exists():
        marker.parent.mkdir(parents=True, exist_ok=True)
        marker.write_text("")
        os._exit(1)                         # as a segfault in native code would end the process
    return {"id": job.id, "changes": job.changes, "status": "ok", "error": "", "kpis": {}, "wall_time_s": 0.0}
