"""The SQLite store of a study (``results.sqlite``): one row per point, written as results arrive.

Table ``points``: id, status (ok, failed, invalid), error, changes (JSON),
kpis (strict JSON), wall_time_s, finished_at. A rerun skips the points whose
status is not 'failed'.
"""
from __future__ import annotations

import json
import sqlite3
import time
from pathlib import Path


class Store:
    """SQLite store of the study: one row per point, written as results arrive."""

    def __init__(self, path: Path):
        self.db = sqlite3.connect(path)
        self.db.execute("CREATE TABLE IF NOT EXISTS points (id TEXT PRIMARY KEY, status TEXT, error TEXT, "
                        "changes TEXT, kpis TEXT, wall_time_s REAL, finished_at REAL)")
        self.db.commit()

    def finished(self) -> set[str]:
        """Points not to run again: those that ran or are invalid (failed ones are retried)."""
        return {r[0] for r in self.db.execute("SELECT id FROM points WHERE status != 'failed'")}

    def add(self, row: dict) -> None:
        self.db.execute("INSERT OR REPLACE INTO points VALUES (?, ?, ?, ?, ?, ?, ?)",
                        (row["id"], row["status"], row.get("error", ""), json.dumps(row["changes"], sort_keys=True),
                         json.dumps(row.get("kpis", {}), allow_nan=False), row.get("wall_time_s", 0.0), time.time()))
        self.db.commit()

    def rows(self, ids=None) -> list[dict]:
        """The stored rows (of ``ids`` only, in that order, when given)."""
        out = []
        for pid, status, error, changes, kpis, wall, _ in self.db.execute("SELECT * FROM points ORDER BY rowid"):
            if ids is not None and pid not in ids:
                continue
            out.append({"id": pid, "status": status, "error": error, "changes": json.loads(changes),
                        "kpis": json.loads(kpis), "wall_time_s": wall})
        return out

    def close(self) -> None:
        self.db.close()
