"""The native tests' one way to build C sources with the system gcc and load them with ctypes.

``build_library`` compiles sources into a shared library (``CFLAGS``: ``-O2 -shared -fPIC -std=c99
-Wall -Wextra -Werror``, then ``-lm``) and loads it; ``declare`` gives a loaded library's functions their
ctypes signatures (also for a library built elsewhere, as the FMU binaries of test_native_toolchain.py).
No gcc on the machine: the test is skipped.

Sanitizers: with ``GNT_NATIVE_SANITIZE=1`` every compile adds ``-fsanitize=address,undefined
-fno-sanitize-recover=undefined -fno-omit-frame-pointer``. A sanitized library loads only into a Python
started with the runtimes preloaded, so run for example::

    GNT_NATIVE_SANITIZE=1 ASAN_OPTIONS=detect_leaks=0 \\
    LD_PRELOAD="$(gcc -print-file-name=libasan.so) $(gcc -print-file-name=libubsan.so)" \\
    .venv/bin/python -m pytest -q tests/test_native_solvers.py tests/test_native_mechanics.py

(leak detection off: the interpreter itself does not free everything at exit).
"""
from __future__ import annotations

import ctypes
import os
import shutil
import subprocess
from collections.abc import Iterable, Mapping
from pathlib import Path

import pytest

CFLAGS = ("-O2", "-shared", "-fPIC", "-std=c99", "-Wall", "-Wextra", "-Werror")
SANITIZE_FLAGS = ("-fsanitize=address,undefined", "-fno-sanitize-recover=undefined", "-fno-omit-frame-pointer")


def sanitizing() -> bool:
    """Whether GNT_NATIVE_SANITIZE asks for sanitized builds."""
    return os.environ.get("GNT_NATIVE_SANITIZE", "") not in ("", "0")


def find_gcc() -> str:
    """The system gcc, or skip the test."""
    gcc = shutil.which("gcc")
    if gcc is None:
        pytest.skip("no gcc on this machine")
    return gcc


def compile_c(sources: Iterable[Path | str], target: Path, *, include: Iterable[Path | str] = (),
              flags: Iterable[str] = CFLAGS) -> subprocess.CompletedProcess:
    """gcc flags [-I include ...] sources -o target -lm (and the sanitizer flags if asked for); the finished
    process, for the caller to check."""
    cmd = [find_gcc(), *flags, *(SANITIZE_FLAGS if sanitizing() else ()),
           *(arg for folder in include for arg in ("-I", str(folder))), *(str(s) for s in sources),
           "-o", str(target), "-lm"]
    return subprocess.run(cmd, capture_output=True, text=True)


def build_library(sources: Iterable[Path | str], target: Path, *, include: Iterable[Path | str] = (),
                  signatures=()) -> ctypes.CDLL:
    """Compile sources into the shared library target (failing the test with gcc's messages if it does not
    compile) and load it, with the signatures of ``declare``."""
    done = compile_c(sources, target, include=include)
    assert done.returncode == 0, done.stderr
    return declare(ctypes.CDLL(str(target)), signatures)


def declare(lib, signatures: Mapping | Iterable) -> ctypes.CDLL:
    """Set restype and argtypes of lib's functions: ``{name: (restype, argtypes)}`` or rows
    ``(name, restype, argtypes)``. Returns lib."""
    rows = ((name, *sig) for name, sig in signatures.items()) if isinstance(signatures, Mapping) else signatures
    for name, restype, argtypes in rows:
        function = getattr(lib, name)
        function.restype, function.argtypes = restype, list(argtypes)
    return lib
