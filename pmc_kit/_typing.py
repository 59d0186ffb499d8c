"""Value types shared by the layers and the command line (no dependencies: cheap to import).

``Method`` is the solution method of the model checker; :data:`METHODS` lists its values
in the order shown to users (the checker's options and ``pmckit check --method`` take
them from here).
"""

from __future__ import annotations

from typing import Literal, get_args

__all__ = ["Method", "METHODS", "DEFAULT_METHOD"]

Method = Literal["topological", "optimistic", "interval", "policy"]
METHODS: tuple[str, ...] = get_args(Method)
#: The method used when none is given (sound topological iteration).
DEFAULT_METHOD: Method = "topological"
