"""Lazy package exports: ``from package import name`` without loading the package's other modules.

A package ``__init__`` declares ``_EXPORTS = {name: module}`` (a dict literal: FMU staging reads it to
know which module a name comes from) and sets ``__getattr__ = exported(__name__, _EXPORTS)``; a name is
imported from its module on first use, so importing one module of a package loads only what it needs.
"""
from __future__ import annotations

import importlib


def exported(package: str, exports: dict[str, str]):
    """The module ``__getattr__`` of ``package`` (PEP 562) for ``exports``: name -> (relative) module."""
    def __getattr__(name: str):
        if name in exports:
            return getattr(importlib.import_module(exports[name], package), name)
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    return __getattr__
