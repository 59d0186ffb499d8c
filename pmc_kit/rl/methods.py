"""The learning methods by name, imported on first use.

DQN and DIQL need torch; tabular Q-learning and the model-based agent do not, so
``METHODS`` imports an agent's module only when it is looked up, and a method whose
optional dependency is missing fails with a
:class:`~pmc_kit.errors.MissingDependencyError` that names the extra to install.
"""

from __future__ import annotations

import importlib
import importlib.util
from collections.abc import Mapping
from dataclasses import fields

from ..errors import MissingDependencyError, OptionError

__all__ = ["METHODS", "NEEDS", "load_method", "require_method", "missing_package", "make_args"]

#: method name -> module of :mod:`pmc_kit.rl` that implements it
_MODULES = {"diql": "diql", "dqn": "dqn", "qlearning": "qlearning", "model-based": "model_based"}
#: method name -> optional packages it imports (all from the ``rl`` extra)
NEEDS = {"diql": ("torch",), "dqn": ("torch",), "qlearning": (), "model-based": ()}


def missing_package(name: str) -> bool:
    """Whether the package ``name`` cannot be imported (checked without importing it)."""
    try:
        return importlib.util.find_spec(name) is None
    except (ImportError, ValueError):
        return True


def require_method(name: str, feature: str | None = None) -> None:
    """Raise if ``name`` is not a method, or if a package it needs is not installed.

    ``feature`` words the message (default ``"learning with --method NAME"``).
    """
    if name not in _MODULES:
        raise OptionError(f"method: got {name!r}, expected one of {tuple(_MODULES)}")
    for pkg in NEEDS[name]:
        if missing_package(pkg):
            raise MissingDependencyError(feature or f"learning with --method {name}", pkg, "rl")


def load_method(name: str, feature: str | None = None):
    """The module implementing method ``name`` (with ``Args`` and ``train``)."""
    require_method(name, feature)
    return importlib.import_module(f".{_MODULES[name]}", __package__)


class _Methods(Mapping):
    """``name -> module``; a module is imported when it is looked up."""

    def __getitem__(self, name: str):
        if name not in _MODULES:
            raise KeyError(name)
        return load_method(name)

    def __iter__(self):
        return iter(_MODULES)

    def __len__(self) -> int:
        return len(_MODULES)

    def __contains__(self, name) -> bool:
        return name in _MODULES

    def __repr__(self) -> str:
        return f"METHODS({', '.join(_MODULES)})"


METHODS: Mapping = _Methods()


def make_args(method: str, steps: int, seed: int, p1: float = 0.8, hyper: dict | None = None):
    """The ``Args`` of ``method`` with ``total_steps``, ``seed``, ``p1`` and overrides."""
    Args = load_method(method).Args
    names = {f.name for f in fields(Args)}
    kw = dict(hyper or {})
    bad = sorted(set(kw) - names)
    if bad:
        raise OptionError(f"{method}: unknown hyperparameter(s) {bad}; valid: {sorted(names)}")
    kw["total_steps"] = int(steps)
    kw["seed"] = int(seed)
    if "p1" in names:
        kw.setdefault("p1", float(p1))
    return Args(**kw)
