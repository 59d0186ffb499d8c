"""Abstract syntax of PRISM programs (the ``dtmc``/``mdp`` part of the language).

Every node carries the 1-based ``line`` and ``column`` where it starts in the
source text, so that later phases (type checking, building) can report errors
with a caret.  Nodes are immutable dataclasses; positions do not take part in
equality.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Union

__all__ = [
    "Expr", "Num", "BoolLit", "Ident", "Unary", "Binary", "Ite", "Call",
    "Constant", "FormulaDef", "LabelDef", "VarDecl", "Assignment", "Update", "Command",
    "Module", "RenamedModule", "RewardItem", "RewardStructure", "Program",
    "children", "walk", "identifiers", "ident_nodes", "start_position", "substitute",
    "BINARY_OPS", "FUNCTIONS",
]

_pos = dict(default=0, compare=False, repr=False)

#: binary operators of the expression language
BINARY_OPS = ("=>", "<=>", "|", "&", "=", "!=", "<", "<=", ">", ">=", "+", "-", "*", "/")
#: built-in functions and their arities (``None``: two or more)
FUNCTIONS = {"min": None, "max": None, "floor": 1, "ceil": 1, "round": 1,
             "pow": 2, "mod": 2, "log": 2}


@dataclass(frozen=True)
class Num:
    value: int | float
    is_int: bool
    line: int = field(**_pos)
    column: int = field(**_pos)

    def __str__(self) -> str:
        return repr(self.value) if not self.is_int else str(self.value)


@dataclass(frozen=True)
class BoolLit:
    value: bool
    line: int = field(**_pos)
    column: int = field(**_pos)

    def __str__(self) -> str:
        return "true" if self.value else "false"


@dataclass(frozen=True)
class Ident:
    name: str
    line: int = field(**_pos)
    column: int = field(**_pos)

    def __str__(self) -> str:
        return self.name


@dataclass(frozen=True)
class Unary:
    op: str  # "!" or "-"
    arg: "Expr"
    line: int = field(**_pos)
    column: int = field(**_pos)

    def __str__(self) -> str:
        return f"{self.op}({self.arg})"


@dataclass(frozen=True)
class Binary:
    op: str
    left: "Expr"
    right: "Expr"
    line: int = field(**_pos)
    column: int = field(**_pos)

    def __str__(self) -> str:
        return f"({self.left} {self.op} {self.right})"


@dataclass(frozen=True)
class Ite:
    cond: "Expr"
    then: "Expr"
    other: "Expr"
    line: int = field(**_pos)
    column: int = field(**_pos)

    def __str__(self) -> str:
        return f"({self.cond} ? {self.then} : {self.other})"


@dataclass(frozen=True)
class Call:
    func: str
    args: tuple["Expr", ...]
    line: int = field(**_pos)
    column: int = field(**_pos)

    def __str__(self) -> str:
        return f"{self.func}({', '.join(map(str, self.args))})"


Expr = Union[Num, BoolLit, Ident, Unary, Binary, Ite, Call]


@dataclass(frozen=True)
class Constant:
    name: str
    type: str | None  # "int" | "double" | "bool" | None (untyped: PRISM reads it as int)
    expr: Expr | None
    line: int = field(**_pos)
    column: int = field(**_pos)


@dataclass(frozen=True)
class FormulaDef:
    name: str
    expr: Expr
    line: int = field(**_pos)
    column: int = field(**_pos)


@dataclass(frozen=True)
class LabelDef:
    name: str
    expr: Expr
    line: int = field(**_pos)
    column: int = field(**_pos)


@dataclass(frozen=True)
class VarDecl:
    name: str
    type: str  # "int" (bounded), "bool", or "unbounded"
    low: Expr | None
    high: Expr | None
    init: Expr | None
    line: int = field(**_pos)
    column: int = field(**_pos)


@dataclass(frozen=True)
class Assignment:
    var: str
    expr: Expr
    line: int = field(**_pos)
    column: int = field(**_pos)


@dataclass(frozen=True)
class Update:
    prob: Expr | None  # None means probability 1
    assignments: tuple[Assignment, ...]
    line: int = field(**_pos)
    column: int = field(**_pos)


@dataclass(frozen=True)
class Command:
    action: str  # "" for []
    guard: Expr
    updates: tuple[Update, ...]
    line: int = field(**_pos)
    column: int = field(**_pos)


@dataclass(frozen=True)
class Module:
    name: str
    variables: tuple[VarDecl, ...]
    commands: tuple[Command, ...]
    line: int = field(**_pos)
    column: int = field(**_pos)


@dataclass(frozen=True)
class RenamedModule:
    name: str
    base: str
    renames: tuple[tuple[str, str], ...]
    line: int = field(**_pos)
    column: int = field(**_pos)


@dataclass(frozen=True)
class RewardItem:
    action: str | None  # None: state reward; "" or name: transition reward
    guard: Expr
    value: Expr
    line: int = field(**_pos)
    column: int = field(**_pos)


@dataclass(frozen=True)
class RewardStructure:
    name: str | None
    items: tuple[RewardItem, ...]
    line: int = field(**_pos)
    column: int = field(**_pos)


@dataclass(frozen=True, eq=False)
class Program:
    """A parsed PRISM model file (from :func:`~pmc_kit.prism.parse_prism`).

    ``text`` and ``source`` are kept for the error messages of later phases.

    Attributes
    ----------
    model_type : str
        ``"dtmc"``, ``"mdp"`` or ``"ctmc"`` (``"mdp"`` when the file has no
        keyword, as in PRISM).
    constants, formulas, labels : tuple
        The ``const``, ``formula`` and ``label`` declarations, in file order.
    globals : tuple of VarDecl
        The global variables.
    modules : tuple of Module or RenamedModule
    init : Expr or None
        The ``init ... endinit`` expression.
    rewards : tuple of RewardStructure
    system : tuple of str or None
        The ``system ... endsystem`` module names.
    text : str
        The source text.
    source : str or None
        The file name.

    Examples
    --------
    >>> from pmc_kit.prism import parse_prism
    >>> prog = parse_prism(open("models/die.prism").read(), source="models/die.prism")
    >>> prog.model_type, [v.name for v in prog.modules[0].variables]
    ('dtmc', ['s', 'd'])
    >>> [label.name for label in prog.labels][:3], prog.undefined_constants
    (['one', 'six', 'done'], ())
    """

    model_type: str
    constants: tuple[Constant, ...]
    formulas: tuple[FormulaDef, ...]
    labels: tuple[LabelDef, ...]
    globals: tuple[VarDecl, ...]
    modules: tuple[Module | RenamedModule, ...]
    init: Expr | None
    rewards: tuple[RewardStructure, ...]
    system: tuple[str, ...] | None = None
    text: str = field(default="", repr=False)
    source: str | None = None

    def constant(self, name: str) -> Constant | None:
        return next((c for c in self.constants if c.name == name), None)

    @property
    def undefined_constants(self) -> tuple[str, ...]:
        """Names of the constants declared without a value."""
        return tuple(c.name for c in self.constants if c.expr is None)

    def module(self, name: str) -> Module | RenamedModule | None:
        return next((m for m in self.modules if m.name == name), None)


# --------------------------------------------------------------------- helpers

def children(x) -> tuple:
    """The direct subexpressions of an expression node."""
    if isinstance(x, Unary):
        return (x.arg,)
    if isinstance(x, Binary):
        return (x.left, x.right)
    if isinstance(x, Ite):
        return (x.cond, x.then, x.other)
    if isinstance(x, Call):
        return x.args
    return ()


def walk(e, children=children):
    """Every node of a tree, depth first from the root, the last child first;
    ``children(node)`` gives the subtrees of a node (None entries are skipped)."""
    stack = [e]
    while stack:
        x = stack.pop()
        if x is None:
            continue
        yield x
        stack += children(x)


def ident_nodes(e: Expr) -> list[Ident]:
    """The identifier nodes of an expression (with their positions)."""
    return [x for x in walk(e) if isinstance(x, Ident)]


def identifiers(e: Expr) -> set[str]:
    """All identifiers an expression mentions."""
    return {x.name for x in ident_nodes(e)}


def start_position(e: Expr) -> tuple[int, int]:
    """(line, column) where an expression's text starts (its leftmost leaf)."""
    while True:
        if isinstance(e, Binary):
            e = e.left
        elif isinstance(e, Ite):
            e = e.cond
        else:
            return (getattr(e, "line", 1) or 1, getattr(e, "column", 1) or 1)


def substitute(e: Expr, mapping) -> Expr:
    """Replace identifiers: ``mapping(name) -> Expr | None`` (None keeps it)."""
    if isinstance(e, Ident):
        r = mapping(e.name)
        return e if r is None else r
    if isinstance(e, Unary):
        return Unary(e.op, substitute(e.arg, mapping), e.line, e.column)
    if isinstance(e, Binary):
        return Binary(e.op, substitute(e.left, mapping), substitute(e.right, mapping),
                      e.line, e.column)
    if isinstance(e, Ite):
        return Ite(substitute(e.cond, mapping), substitute(e.then, mapping),
                   substitute(e.other, mapping), e.line, e.column)
    if isinstance(e, Call):
        return Call(e.func, tuple(substitute(a, mapping) for a in e.args), e.line, e.column)
    return e
