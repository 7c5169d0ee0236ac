"""Names of a package loaded on first use (PEP 562), so that importing one light name
(e.g. an error class for the CLI) does not import every heavy module beside it."""

from __future__ import annotations

import importlib


def lazy_names(package: str, where: dict, namespace: dict):
    """``(__getattr__, __dir__)`` for ``package`` whose ``where`` maps a name to the
    submodule that defines it; ``namespace`` is the package's ``globals()`` (a loaded name
    is cached there)."""

    def __getattr__(name):
        if name in where:
            value = getattr(importlib.import_module(f".{where[name]}", package), name)
            namespace[name] = value
            return value
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__():
        return sorted(set(namespace) | set(where))

    return __getattr__, __dir__
