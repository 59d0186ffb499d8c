"""Names of a package imported from their modules on first use (PEP 562)."""

from __future__ import annotations

import importlib
from typing import Callable, Mapping

__all__ = ["lazy_names"]


def lazy_names(package: str, table: Mapping[str, tuple[str, str | None]],
               namespace: dict) -> tuple[Callable, Callable]:
    """The module ``__getattr__`` and ``__dir__`` of a package whose names load lazily.

    ``table`` maps each name to ``(module, attribute)``: ``module`` absolute or relative
    to ``package`` (``".parse"``), ``attribute`` None for the module itself.  A loaded
    name is stored in ``namespace`` (the package's ``globals()``), so later look-ups
    do not call ``__getattr__`` again.
    """

    def __getattr__(name: str):
        entry = table.get(name)
        if entry is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        module, attr = entry
        mod = importlib.import_module(module, package)
        value = mod if attr is None else getattr(mod, attr)
        namespace[name] = value
        return value

    def __dir__():
        return sorted(set(namespace) | set(table))

    return __getattr__, __dir__
