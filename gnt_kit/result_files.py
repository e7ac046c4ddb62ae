"""The files a run writes: strict JSON, and output folders that never lose a user's files.

* :func:`write_json` writes strict JSON (RFC 8259: no ``NaN`` or ``Infinity``);
  a non-finite number is a :class:`ResultFileError` naming its key path,
  never written. Quantities that are undefined (energy per km of a run that
  did not move) are ``None`` (JSON ``null``) by the caller's choice.
* :class:`OutputFolder` owns a folder through ``manifest.json``, the list of
  every file a run wrote there. A new run may use a folder that does not
  exist, is empty, or holds only what the previous run's manifest lists: it
  removes exactly those files (so no stale plot survives a rerun) and
  nothing else. A folder with any other file is refused with the list of
  those files, so ``-o .`` or ``-o ~`` never removes anything.
"""
from __future__ import annotations

import json
import math
import os
from pathlib import Path

MANIFEST = "manifest.json"


class ResultFileError(ValueError):
    """A result file cannot be written as asked; the message names the file and the reason."""


def _non_finite(data, path: str = "") -> list[str]:
    if isinstance(data, float):
        return [] if math.isfinite(data) else [f"{path or '(value)'} = {data}"]
    if isinstance(data, dict):
        return [p for k, v in data.items() for p in _non_finite(v, f"{path}.{k}" if path else str(k))]
    if isinstance(data, (list, tuple)):
        return [p for k, v in enumerate(data) for p in _non_finite(v, f"{path}[{k}]")]
    return []


def dumps_json(data, what: str = "JSON") -> str:
    """Strict JSON text of ``data``; a non-finite number raises :class:`ResultFileError` naming it."""
    bad = _non_finite(data)
    if bad:
        raise ResultFileError(f"{what}: not written, non-finite values: {', '.join(bad[:10])}"
                              + (f" and {len(bad) - 10} more" if len(bad) > 10 else ""))
    return json.dumps(data, indent=2, allow_nan=False)


def write_json(path: str | Path, data) -> Path:
    path = Path(path)
    path.write_text(dumps_json(data, str(path)) + "\n")
    return path


class OutputFolder:
    """An output folder claimed by one run (see the module doc); ``add`` records every file written."""

    def __init__(self, path: str | Path, keep: tuple[str, ...] = ()):
        """``keep``: relative paths (or folder prefixes ending in '/') of files a rerun reuses, not removes
        (a study's store and its points); in a folder with a manifest they count as this tool's."""
        self.path = Path(path).expanduser()
        self.keep = keep
        self.files: list[str] = []

    # ------------------------------------------------------------- claiming
    def claim(self) -> "OutputFolder":
        """Check the folder before anything runs and remove the previous run's files."""
        path = self.path
        if path.exists() and not path.is_dir():
            raise ResultFileError(f"-o = {str(path)!r}: is a file, not a folder")
        try:
            path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ResultFileError(f"-o = {str(path)!r}: cannot create the folder ({exc.strerror or exc})") from None
        if not os.access(path, os.W_OK | os.X_OK):
            raise ResultFileError(f"-o = {str(path)!r}: the folder is not writable")
        previous = self._previous_manifest()
        has_manifest = (path / MANIFEST).is_file()
        foreign = []
        for name in self._relative_files():       # stops at the 16th foreign file: -o ~ must not take long
            if name != MANIFEST and name not in previous and not (has_manifest and self._kept(name)):
                foreign.append(name)
                if len(foreign) > 15:
                    break
        if foreign:
            shown = ", ".join(foreign[:15]) + (" and more" if len(foreign) > 15 else "")
            raise ResultFileError(f"-o = {str(path)!r}: the folder holds files this tool did not write "
                                  f"({shown}); choose an empty or new folder")
        present = {name for name in previous if (path / name).is_file()}
        removed = sorted(name for name in present if not self._kept(name))
        for name in removed:
            (path / name).unlink()
        self.files = sorted(name for name in present if self._kept(name))
        self._prune_empty_folders(removed)
        self._write()
        return self

    def add(self, *paths: str | Path) -> None:
        """Record files written inside the folder (absolute or relative paths)."""
        for p in paths:
            rel = Path(p).resolve().relative_to(self.path.resolve()).as_posix()
            if rel not in self.files:
                self.files.append(rel)
        self._write()

    # ---------------------------------------------------------------- helpers
    def _kept(self, name: str) -> bool:
        return any(name == k or (k.endswith("/") and name.startswith(k)) for k in self.keep)

    def _previous_manifest(self) -> set[str]:
        manifest = self.path / MANIFEST
        if not manifest.is_file():
            return set()
        try:
            names = json.loads(manifest.read_text())["files"]
        except (OSError, ValueError, KeyError, TypeError):
            raise ResultFileError(f"-o = {str(self.path)!r}: {MANIFEST} is not a manifest of this tool; "
                                  "choose an empty or new folder") from None
        return {n for n in names if isinstance(n, str) and ".." not in Path(n).parts and not Path(n).is_absolute()}

    def _relative_files(self):
        for root, dirs, files in os.walk(self.path):
            for name in files:
                yield (Path(root) / name).relative_to(self.path).as_posix()

    def _prune_empty_folders(self, removed: list[str]) -> None:
        """Remove the sub-folders the removed files leave empty (deepest first)."""
        folders = {parent for name in removed for parent in Path(name).parents if parent != Path(".")}
        for folder in sorted(folders, key=lambda f: -len(f.parts)):
            target = self.path / folder
            if target.is_dir() and not any(target.iterdir()):
                target.rmdir()

    def _write(self) -> None:
        (self.path / MANIFEST).write_text(dumps_json({"files": sorted(self.files)}, MANIFEST) + "\n")
