"""State predicates over a built model: PRISM expressions over its variables, with
label references (:func:`label_mask`), and the compile scope of a model's variables
(:func:`state_variables`), with their types as the model records them."""

from __future__ import annotations

import re

import numpy as np

from ..errors import PrismSyntaxError
from ..explicit.mdp import SparseMDP
from .expressions import Scope, compile_expr, evaluate
from .parse import parse_expression

__all__ = ["label_mask", "state_variables"]

_LABEL_REF = re.compile(r'"([^"\n]*)"')


def state_variables(model: SparseMDP) -> tuple[dict[str, tuple[str, int]], np.ndarray]:
    """The model's variables for compiling expressions (name -> (type, row); a
    variable without a recorded type is int) and its states as the columns of
    ``int64[variables, n]``."""
    names = getattr(model, "variables", None) or ()
    types = dict(zip(names, getattr(model, "variable_types", ())))
    variables = {v: (types.get(v, "int"), j) for j, v in enumerate(names)}
    n = model.num_states
    S = (np.ascontiguousarray(model.valuations.T) if getattr(model, "valuations", None) is not None
         else np.zeros((0, n), dtype=np.int64))
    return variables, S


def label_mask(model: SparseMDP, expr: str, *, source: str | None = None) -> np.ndarray:
    """The states of ``model`` satisfying a PRISM expression, as ``bool[n]``.

    The expression may use the model's variables (``x<=2 & y=7``), its labels
    in quotes (``"goal" | "init"``), constants-free arithmetic and the
    built-in functions.  Raises :class:`PrismSyntaxError` with a position.

    >>> from pmc_kit.explicit import GridWorld
    >>> m = GridWorld.paper().build()
    >>> int(label_mask(m, 'x=y & !"C"').sum())
    5
    """
    names: dict[str, str] = {}

    def repl(mt: re.Match) -> str:
        lab = mt.group(1)
        width = len(mt.group(0))
        for ident, nm in names.items():
            if nm == lab and len(ident) == width:
                return ident
        ident = f"_L{len(names)}"
        ident = ident + "_" * max(0, width - len(ident))
        names[ident] = lab
        return ident

    text = _LABEL_REF.sub(repl, expr)
    e = parse_expression(text, source=source)
    variables, S = state_variables(model)
    n = model.num_states
    consts = {}
    for ident, lab in names.items():
        if lab not in model.labels:
            m = re.search(re.escape(ident), text)
            col = (m.start() + 1) if m else 1
            known = ", ".join(sorted(model.labels)) or "none"
            raise PrismSyntaxError(f"unknown label \"{lab}\" (the model has: {known})",
                                   text=expr, line=1, column=col, source=source)
        variables[ident] = ("bool", len(variables))
    rows = [S] + [model.labels[lab][None, :].astype(np.int64) for lab in names.values()]
    S2 = np.concatenate(rows, axis=0) if len(rows) > 1 else S
    c = compile_expr(e, Scope(consts, variables, {}, expr, source))
    if c.type != "bool":
        raise PrismSyntaxError(f"a state predicate must be Boolean, not {c.type}", text=expr,
                               line=1, column=1, source=source)
    return evaluate(c, S2, n)
