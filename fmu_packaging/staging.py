"""The Python an FMU ships: the import closure of its slave module, as private copies.

An FMU carries only the project modules its slave imports, directly or through
other modules (every ``import`` in a module counts, also those inside functions),
and the ``__init__`` of each of their packages. Each package is staged under a
unique name (``<package>_<tag>``, imports between them rewritten) so that two
different FMUs or a rebuilt variant never share a module name in the one
interpreter of a process (pythonfmu #228). The build tag hashes exactly these
files, so an edit to a module an FMU does not ship leaves its tag unchanged.
"""
from __future__ import annotations

import ast
import hashlib
import importlib.util
import re
import shutil
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# Packages whose modules an FMU may ship; anything else it imports comes from the host's Python (numpy,
# scipy) or from pythonfmu's own copy.
SHIPPABLE = ("gnt_kit", "gnt_fmu", "powertrain", "gnt_driver", "fmu_packaging")
# Data files a module reads at import time, shipped beside it.
DATA_FILES = {"gnt_fmu.surfaces": ("presets/surfaces.toml",)}


class StagingError(RuntimeError):
    """A module the FMU needs cannot be shipped; the message names it and why."""


def source_of(module: str) -> Path:
    spec = importlib.util.find_spec(module)
    if spec is None or spec.origin is None or not spec.origin.endswith(".py"):
        raise StagingError(f"module {module}: no Python source to ship")
    return Path(spec.origin)


def _is_package(module: str) -> bool:
    return source_of(module).name == "__init__.py"


def _imports_of(module: str) -> set[str]:
    """Project modules that ``module`` imports (absolute or relative), resolved to module names."""
    path = source_of(module)
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parent = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                base = f"{parent}.{base}" if base else parent
            found.add(base)
            for alias in node.names:           # `from pkg import module` or a package's lazy export
                candidate = f"{base}.{alias.name}"
                if _submodule_exists(candidate):
                    found.add(candidate)
                elif base.split(".")[0] in SHIPPABLE and alias.name in _lazy_exports(base):
                    found.add(_resolve(_lazy_exports(base)[alias.name], base))
    return {name for name in found if name.split(".")[0] in SHIPPABLE}


def _submodule_exists(name: str) -> bool:
    parent, _, leaf = name.rpartition(".")
    try:
        base = source_of(parent)
    except StagingError:
        return False
    folder = base.parent if base.name == "__init__.py" else None
    return folder is not None and ((folder / f"{leaf}.py").is_file() or (folder / leaf / "__init__.py").is_file())


def _lazy_exports(package: str) -> dict[str, str]:
    """A package's ``_EXPORTS`` (name -> module, resolved by its ``__getattr__``), {} for a plain module."""
    path = source_of(package)
    if path.name != "__init__.py":
        return {}
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, ast.Assign) and any(getattr(t, "id", None) == "_EXPORTS" for t in node.targets):
            return ast.literal_eval(node.value) if isinstance(node.value, ast.Dict) else {}
    return {}


def _resolve(module: str, package: str) -> str:
    return package + module if module.startswith(".") else module


def module_closure(root: str) -> list[str]:
    """Every project module ``root`` needs, with the packages that hold them, sorted."""
    todo, seen = [root], set()
    while todo:
        module = todo.pop()
        if module in seen:
            continue
        seen.add(module)
        parts = module.split(".")
        todo += [".".join(parts[:k]) for k in range(1, len(parts))]   # the packages on the way
        todo += sorted(_imports_of(module) - seen)
    return sorted(seen)


def files_of(modules) -> list[tuple[str, Path]]:
    """(path inside the staged tree, source) of every module and its data files."""
    out = []
    for module in modules:
        source = source_of(module)
        relative = Path(*module.split(".")) / "__init__.py" if _is_package(module) else \
            Path(*module.split(".")).with_suffix(".py")
        out.append((relative.as_posix(), source))
        for data in DATA_FILES.get(module, ()):
            out.append(((relative.parent / data).as_posix(), source.parent / data))
    return out


def digest(modules, extra_files=()) -> bytes:
    """Hash of the shipped sources (and of ``extra_files``, e.g. the shim and the writer)."""
    h = hashlib.sha256()
    for relative, source in files_of(modules):
        h.update(relative.encode() + source.read_bytes())
    for path in extra_files:
        h.update(Path(path).name.encode() + Path(path).read_bytes())
    return h.digest()


def build_tag(data: bytes, modules, extra_files=()) -> str:
    """12 hex digits identifying an FMU variant (its data, the shipped sources, the Python)."""
    h = hashlib.sha256(data)
    h.update(digest(modules, extra_files))
    h.update(sys.version.encode())
    return h.hexdigest()[:12]


def stage(staging: Path, tag: str, modules) -> list[Path]:
    """Copy ``modules`` under ``staging`` as ``<package>_<tag>``; returns the top folders staged."""
    pattern = re.compile(r"\b(from|import)\s+(" + "|".join(SHIPPABLE) + r")\b")
    tops = []
    for relative, source in files_of(modules):
        top, _, rest = relative.partition("/")
        target = staging / f"{top}_{tag}" / rest
        target.parent.mkdir(parents=True, exist_ok=True)
        if source.suffix == ".py":
            target.write_text(pattern.sub(lambda m: f"{m.group(1)} {m.group(2)}_{tag}", source.read_text()))
        else:
            shutil.copy2(source, target)
        if staging / f"{top}_{tag}" not in tops:
            tops.append(staging / f"{top}_{tag}")
    return tops
