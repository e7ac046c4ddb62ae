"""Validation helpers shared by every configuration file of the project.

Each helper appends messages to a ``problems`` list and never raises, so that a
file's validation can report every problem at once, each as
``key.path = value: rule``. Also: key-path access (``segment[2].m``), TOML
writing in a table layout and reading a TOML file with clear errors.
"""
from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any


class ConfigError(ValueError):
    """A configuration breaks one or more rules.

    ``problems`` holds one message per problem, each naming the key path, the
    value and the rule, e.g. ``segment[2].L = 0: must be > 0``.
    """

    def __init__(self, problems: list[str], source: str | None = None, what: str = "vehicle description"):
        self.problems = list(problems)
        self.source = source
        head = f"invalid {what}{f' {source}' if source else ''}"
        super().__init__(head + ":\n  " + "\n  ".join(self.problems))


def fmt(value: Any) -> str:
    """A value as a message shows it: whole floats without '.0' (unless huge), strings quoted."""
    if isinstance(value, float) and value.is_integer() and abs(value) < 1e15:
        return str(int(value))
    return repr(value) if isinstance(value, str) else str(value)


def number(problems: list[str], path: str, value: Any, rule: str = "finite") -> float | None:
    """Check a real number against ``rule`` ('finite', '> 0', '>= 0')."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        problems.append(f"{path} = {fmt(value)}: must be a number")
        return None
    value = float(value)
    if not math.isfinite(value):
        problems.append(f"{path} = {fmt(value)}: must be finite")
        return None
    if rule == "> 0" and not value > 0:
        problems.append(f"{path} = {fmt(value)}: must be > 0")
        return None
    if rule == ">= 0" and not value >= 0:
        problems.append(f"{path} = {fmt(value)}: must be >= 0")
        return None
    return value


def unknown_keys(problems: list[str], path: str, table: dict, allowed) -> None:
    for key in table:
        if key not in allowed:
            problems.append(f"{path}{key}: unknown key (allowed: {', '.join(allowed)})")


def table(problems: list[str], raw: dict, name: str) -> dict:
    value = raw.get(name, {})
    if not isinstance(value, dict):
        problems.append(f"{name} = {fmt(value)}: must be a table")
        return {}
    return value


def number_list(problems: list[str], path: str, value: Any, length: int | None, rule: str,
                each: str = "segment") -> list | None:
    """A list of numbers; ``length`` None accepts any length >= 1."""
    if not isinstance(value, list) or (length is None and not value):
        problems.append(f"{path} = {fmt(value)}: must be a list of {length or 'one or more'} numbers")
        return None
    if length is not None and len(value) != length:
        problems.append(f"{path} = {fmt(value)}: must have {length} entries (one per {each}), has {len(value)}")
        return None
    out = [number(problems, f"{path}[{k}]", v, rule) for k, v in enumerate(value)]
    return None if any(v is None for v in out) else out


def read_toml(path: Path, what: str) -> dict:
    """Parse a TOML file; a missing file or bad syntax is a :class:`ConfigError`."""
    try:
        text = Path(path).read_text()
    except OSError as exc:
        raise ConfigError([f"cannot read {what} file: {exc.strerror}"], source=str(path),
                          what=f"{what} description") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError([f"not valid TOML: {exc}"], source=str(path), what=f"{what} description") from None


def set_key_path(raw: dict, path: str, value) -> None:
    """Set ``raw`` at a key path such as ``segment[2].m`` or ``initial.psi[1]``."""
    node = raw
    parts = path.split(".")
    for depth, part in enumerate(parts):
        name, _, index = part.partition("[")
        last = depth == len(parts) - 1
        if index:
            seq = node[name]
            k = int(index.rstrip("]"))
            if last:
                seq[k] = value
            else:
                node = seq[k]
        elif last:
            node[name] = value
        else:
            node = node.setdefault(name, {})


def get_key_path(raw: dict, path: str):
    """The value of ``raw`` at a key path (see :func:`set_key_path`)."""
    node = raw
    for part in path.split("."):
        key, _, index = part.partition("[")
        node = node[key][int(index[:-1])] if index else node[key]
    return node
