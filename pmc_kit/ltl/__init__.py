"""LTL: formulas, parsing, printing, rewriting, and the lasso semantics oracle."""

from .formula import (FALSE, TRUE, And, Ap, Equiv, F, Formula, G, Implies, M, Not, Or, R, U,
                      W, X, Xor)
from .parse import parse_ltl
from .printing import to_latex, to_prism, to_spot, to_string

__all__ = [
    "Formula", "TRUE", "FALSE", "Ap", "Not", "And", "Or", "Xor", "Implies", "Equiv",
    "X", "F", "G", "U", "R", "W", "M", "parse_ltl", "to_spot", "to_prism", "to_latex",
    "to_string", "nnf", "simplify", "holds",
]


def __getattr__(name: str):
    # the lasso oracle (which needs numpy) and the rewrites are imported on first use,
    # so that parsing and printing formulas start without them
    if name == "holds":
        from .semantics import holds
        return holds
    if name in ("nnf", "simplify"):
        from . import rewrite
        return getattr(rewrite, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
