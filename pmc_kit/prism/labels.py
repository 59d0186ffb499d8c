"""State predicates over a built model.

* :func:`label_mask`: a PRISM expression over the model's variables, with label
  references (``x<=2 & !"C"``);
* :func:`property_labels`: the propositions of a property
  (:class:`~pmc_kit.prism.props.PropertySpec`);
* :func:`state_variables`: the compile scope of the model's variables, with their
  types as the model records them (``SparseMDP.variable_types``).
"""

from __future__ import annotations

import re
from typing import Mapping

import numpy as np

from ..errors import PrismSyntaxError
from ..explicit.mdp import SparseMDP
from . import ast as A
from .constants import parse_constants, resolve_constants
from .expressions import Scope, compile_expr, evaluate, syntax_error
from .parse import parse_expression
from .props import PropertySpec

__all__ = ["label_mask", "property_labels", "state_variables"]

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
    """The states of a model that satisfy a PRISM expression.

    Parameters
    ----------
    model : SparseMDP
        A model with valuations (built from PRISM or a grid world).
    expr : str
        An expression over the model's variables (``x<=2 & y=7``), its labels in
        quotes (``"goal" | "init"``), arithmetic without constants and the built-in
        functions.
    source : str, optional
        Where the expression comes from, for error messages.

    Returns
    -------
    bool array of shape (n,)

    Raises
    ------
    PrismSyntaxError
        For malformed expressions, unknown names and non-Boolean expressions, with
        a position.

    Examples
    --------
    >>> from pmc_kit.explicit import GridWorld
    >>> from pmc_kit.prism import label_mask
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


def property_labels(spec: PropertySpec, model, program: A.Program | None = None,
                    constants=None, *, extra_labels: Mapping[str, np.ndarray] | None = None
                    ) -> dict[str, np.ndarray]:
    """The state masks of every proposition of a property's path formula.

    Expression atoms may use the model's variables, the program's formulas and
    constants and the properties file's definitions.  Label atoms are labels of
    the properties file, ``extra_labels`` or the model's labels.

    Parameters
    ----------
    spec : PropertySpec
        From :func:`parse_property` or :func:`parse_properties`.
    model : SparseMDP
        The model the property is checked on (with valuations).
    program : Program, optional
        The model's program, for its formulas and constants.
    constants : mapping or str, optional
        Values for the program's undefined constants, as given to :func:`build_model`.
    extra_labels : mapping, optional
        More labels (name -> ``bool[n]``), e.g. the CLI's ``--ap`` definitions.

    Returns
    -------
    dict
        Proposition name -> ``bool[n]``, to pass as ``labels`` to
        :func:`pmc_kit.check`.

    Raises
    ------
    PrismSyntaxError
        For unknown identifiers or labels and for atoms that are not Boolean, with
        the position in the property.

    Examples
    --------
    >>> import pmc_kit as pk
    >>> from pmc_kit.prism import parse_property, property_labels
    >>> model = pk.load_prism("models/grid10.prism")
    >>> spec = parse_property('Pmax=? [ !"C" U (x=2 & y=7) ]')
    >>> masks = property_labels(spec, model)
    >>> sorted(masks), int(masks["x=2 & y=7"].sum())
    (['C', 'x=2 & y=7'], 1)
    """
    consts: dict = {}
    formulas: dict = {}
    if program is not None:
        given = parse_constants(constants)
        mine = {k: v for k, v in given.items() if program.constant(k) is not None}
        consts.update(resolve_constants(program, mine))
        formulas.update({f.name: f.expr for f in program.formulas})
    consts.update(spec.constants)
    formulas.update(spec.formulas)
    variables, S = state_variables(model)
    n = model.num_states
    text, source = spec.doc or spec.text, spec.source
    scope = Scope(consts, variables, formulas, text, source, "property")

    def mask(e: A.Expr, what: str) -> np.ndarray:
        for ident in A.ident_nodes(e):
            nm = ident.name
            if nm in variables or nm in consts or nm in formulas:
                continue
            hint = ""
            if nm in model.labels or nm in spec.labels:
                hint = f' (a label is written in quotes: "{nm}")'
            known = ", ".join(sorted(variables)) or "none"
            raise syntax_error(f"unknown identifier {nm!r} in the property{hint}; the model's "
                         f"variables are: {known}", ident, text, source)
        c = compile_expr(e, scope)
        if c.type != "bool":
            line, col = A.start_position(e)
            raise PrismSyntaxError(f"{what} must be Boolean, not {c.type}", text=text, line=line,
                                   column=col, source=source)
        return evaluate(c, S, n)

    out: dict[str, np.ndarray] = {}
    for name, atom in spec.atoms.items():
        if isinstance(atom, str):
            if atom in spec.labels:
                out[name] = mask(spec.labels[atom], f"label {atom!r}")
            elif extra_labels is not None and atom in extra_labels:
                out[name] = np.asarray(extra_labels[atom], dtype=bool)
            elif atom in model.labels:
                out[name] = np.asarray(model.labels[atom], dtype=bool)
            else:
                line, col = spec.positions.get(name, (1, 1))
                names = set(model.labels) | set(extra_labels or ()) | set(spec.labels)
                known = ", ".join(f'"{k}"' for k in sorted(names)) or "none"
                raise PrismSyntaxError(f'unknown label "{atom}" (the model has: {known})',
                                       text=text, line=line, column=col, source=source)
        else:
            out[name] = mask(atom, f"the state formula {name}")
    return out
