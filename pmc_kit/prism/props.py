"""PRISM/Storm probability properties: ``Pmax=? [ F (s1=4) & G !"err" ]``.

A property is ``P=? [path]`` (DTMC), ``Pmax=? [path]``, ``Pmin=? [path]`` or a
bounded ``P>=0.9 [path]`` (``< <= > >=``; answered true or false), optionally
named (``"goal": Pmax=? [...]``).  The path formula is LTL with PRISM's operators
``X F G U W R``, Boolean ``! & | => <=>`` (and ``? :`` on state formulas), and
step bounds ``F<=k``, ``F<k``, ``F>=k``, ``F>k``, ``F=k``, ``F[a,b]`` on ``F``,
``G`` and ``U`` (windows and semantics: :mod:`pmc_kit.prism.steps`).  Its atoms
are labels (``"err"``) and PRISM expressions over the model's variables, formulas
and constants (``s1=4``, ``x<=N-2 & y>1``).

A path that is one step-bounded operator on state formulas, possibly negated
(``F<=1000 "goal"``, ``!"crash" U[10,20] x=3``, ``!(G<=k "safe")``), is kept as a
:class:`~pmc_kit.prism.steps.StepBounded` in ``spec.bounded`` (``spec.path`` is
then None), checked by bounded value iteration for any bound.  A bounded
operator inside a larger LTL formula (``G ("a" => F<=3 "b")``, ``F<=5 G "a"``) is
unrolled into nested ``X`` in ``spec.path``, for windows up to
:data:`MAX_UNROLL` steps in all (more is refused with an error naming the limit).
A strict bound below one step (``F<0``, ``G<0``, ``U<0``) is an error, as in
PRISM and Storm.

Precedence is PRISM's and Storm's: Boolean operators bind tighter than temporal
ones, a prefix operator takes everything to its right up to ``U W R``, ``]`` or
``)`` (``F a & G b`` is ``F (a & G b)``), and ``U W R`` bind loosest and are
non-associative (``"a" | "b" U "c"`` is ``("a" | "b") U "c"``).

:func:`parse_properties` turns the text into :class:`PropertySpec` objects whose
``path`` is a :class:`~pmc_kit.ltl.Formula` over proposition names: a label atom
is the label's name, and each maximal temporal-free, label-free subexpression is
one proposition named by its canonical text (``"s1=4"``, ``"x<=N-2 & y>1"``; a
bare identifier ``b`` becomes ``"(b)"`` so that it cannot clash with a label).
:func:`property_labels` evaluates every proposition on a built model, ready for
``check(model, spec.path, maximize=spec.maximize_for(model), labels=...)``.

>>> from pmc_kit.prism import parse_property
>>> spec = parse_property('Pmax=? [ F (x=4) & G !"err" ]')
>>> spec.kind, spec.bound, str(spec.path)
('Pmax', None, 'F("x=4" & G !err)')
>>> sorted(spec.atoms)
['err', 'x=4']
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from ..errors import ModelError, PrismSyntaxError, UnsupportedPropertyError
from ..ltl import (FALSE, TRUE, And, Ap, Equiv, F, Formula, G, Implies, Not, Or, R, U, W, X,
                   to_prism)
from . import ast as A
from .constants import parse_constants, property_constants, resolve_constants
from .expressions import Scope, compile_expr, evaluate
from .labels import state_variables
from .parse import parse_properties_raw
from .property_ast import LabelRef, PathOp, RawProperty, TimeBound
from .steps import StepBounded, storm_path, unroll, unrolled_depth

__all__ = ["PropertySpec", "parse_properties", "parse_property", "property_labels",
           "is_property", "expr_text", "specs_from_raw", "MAX_UNROLL"]

#: the most steps that bounded operators nested in a larger LTL formula may unroll
#: into nested X (summed along a nesting of bounded operators); a path that is a
#: single bounded operator on state formulas has no such limit
MAX_UNROLL = 100
# the deepest unrolled formula (operators on a path from the root): the recursive
# automaton construction and printers stay far from Python's recursion limit
_MAX_HEIGHT = 2 * MAX_UNROLL + 10

_REL = {"<": np.less, "<=": np.less_equal, ">": np.greater, ">=": np.greater_equal}


@dataclass(frozen=True, eq=False)
class PropertySpec:
    """One parsed property.

    Attributes
    ----------
    kind : ``"P"``, ``"Pmax"`` or ``"Pmin"``
    bound : None or (op, value)
        ``None`` for ``=?``; else the comparison (``"<" "<=" ">" ">="``) and the
        probability bound, e.g. ``(">=", 0.9)``.
    path : Formula or None
        The path formula as LTL over proposition names (bounded operators nested in
        it unrolled into X); None when the path is a single step-bounded operator.
    bounded : StepBounded or None
        The path when it is one step-bounded operator on state formulas, possibly
        negated (checked by bounded value iteration).
    unrolled : bool
        Whether ``path`` contains unrolled bounded operators.
    atoms : dict
        Proposition name -> a PRISM expression (:mod:`pmc_kit.prism.ast`) or, for a
        label atom, the label's name (a ``str``).
    name : str or None
        The ``"name":`` of the property in a properties file.
    text : str
        The property's text (without its name).
    constants, formulas, labels : dict
        Constants (name -> (type, value)), formulas and labels (name -> expression)
        of the properties file, plus the program's constants when the program was
        given to the parser.
    """

    kind: str
    bound: tuple[str, float] | None
    path: Formula | None
    atoms: dict
    name: str | None = None
    text: str = ""
    source: str | None = None
    line: int = 1
    column: int = 1
    constants: dict = field(default_factory=dict, repr=False)
    formulas: dict = field(default_factory=dict, repr=False)
    labels: dict = field(default_factory=dict, repr=False)
    positions: dict = field(default_factory=dict, repr=False)
    uses_file_definitions: bool = field(default=False, repr=False)
    file_constants: tuple = field(default=(), repr=False)
    doc: str = field(default="", repr=False)
    bounded: StepBounded | None = None
    unrolled: bool = field(default=False, repr=False)

    # ------------------------------------------------------------------ queries
    @property
    def is_query(self) -> bool:
        """True for ``=?`` (a value), False for a bounded property (true/false)."""
        return self.bound is None

    @property
    def maximize(self) -> bool:
        """Whether the value to compute is the maximum over schedulers: ``Pmax``, or
        ``P`` with an upper bound (``<``, ``<=``); ``Pmin`` and ``P`` with a lower
        bound minimise (PRISM's semantics: the bound holds for every scheduler).
        ``P=?`` gives True (it is only meaningful on a DTMC)."""
        if self.kind == "Pmax":
            return True
        if self.kind == "Pmin":
            return False
        return self.bound is None or self.bound[0] in ("<", "<=")

    def maximize_for(self, model) -> bool:
        """:attr:`maximize`, refusing ``P=? [...]`` on an MDP (as PRISM and Storm do)."""
        if getattr(model, "kind", "mdp") != "dtmc" and self.kind == "P" and self.bound is None:
            raise ModelError(f"{self.text}: P=? needs a direction on an MDP; "
                             "write Pmax=? [...] or Pmin=? [...]")
        return self.maximize

    @property
    def query(self) -> str:
        """How to report the value: ``"P"``, ``"Pmax"`` or ``"Pmin"`` (a bounded ``P``
        reports the probability it compares: ``Pmax`` for ``<``/``<=``, ``Pmin`` for
        ``>``/``>=``)."""
        if self.kind != "P" or self.bound is None:
            return self.kind
        return "Pmax" if self.maximize else "Pmin"

    def holds(self, values) -> bool:
        """The answer of a bounded property given the probabilities at the initial
        states (a number or a sequence): the bound must hold in all of them."""
        if self.bound is None:
            raise ValueError(f"{self.text}: a =? property has a value, not a truth value")
        op, b = self.bound
        v = np.atleast_1d(np.asarray(values, dtype=np.float64))
        return bool(np.all(_REL[op](v, b)))

    @property
    def display_name(self) -> str:
        return self.name if self.name is not None else self.text

    def ltl(self) -> Formula:
        """The path as an LTL formula: :attr:`path`, or the step-bounded operator
        unrolled into nested X (its size grows with the bound)."""
        return self.path if self.bounded is None else self.bounded.unroll()

    def storm_text(self) -> str:
        """The property in Storm's syntax: its own text when it uses nothing defined
        in the properties file, else a rendering with those definitions inlined."""
        if not self.uses_file_definitions and self.bounded is None and not self.unrolled:
            return self.text

        def fmt(name: str) -> str:
            atom = self.atoms[name]
            if isinstance(atom, str):
                if atom in self.labels:
                    return "(" + expr_text(self._inline(self.labels[atom])) + ")"
                return '"' + atom + '"'
            return "(" + expr_text(self._inline(atom)) + ")"

        head = self.kind + ("=?" if self.bound is None else f"{self.bound[0]}{self.bound[1]!r}")
        if self.bounded is not None:
            return f"{head} [ {storm_path(self.bounded, lambda f: to_prism(f, ap_format=fmt))} ]"
        return f"{head} [ {to_prism(self.path, ap_format=fmt)} ]"

    def storm_query(self, model_kind: str = "mdp") -> str:
        """The ``=?`` question behind the property in Storm's syntax: the property
        itself for ``=?``; for a bounded one the probability it compares
        (``P>=0.9 [ phi ]`` on an MDP gives ``Pmin=? [ phi ]``; on a DTMC ``P=?``)."""
        t = self.storm_text()
        if self.bound is None:
            return t
        head = "P" if model_kind == "dtmc" else self.query
        return head + "=? " + t[t.index("["):]

    def _inline(self, e: A.Expr, _stack=()) -> A.Expr:
        def m(name):
            if name in self.formulas and name not in _stack:
                return self._inline(self.formulas[name], _stack + (name,))
            if name in self.file_constants:
                t, v = self.constants[name]
                if t == "bool":
                    return A.BoolLit(bool(v))
                return A.Num(v, t == "int")
            return None
        return A.substitute(e, m)


# ============================================================ canonical text

_PREC = {"=>": 1, "<=>": 2, "|": 3, "&": 4, "=": 6, "!=": 6, "<": 7, "<=": 7, ">": 7, ">=": 7,
         "+": 8, "-": 8, "*": 9, "/": 9}
_SPACED = frozenset({"=>", "<=>", "|", "&"})


def expr_text(e: A.Expr) -> str:
    """PRISM text of an expression with the fewest parentheses: ``x<=N-2 & y>1``."""
    return _show(e)[0]


def _wrap(e, need: int) -> str:
    s, p = _show(e)
    return s if p >= need else "(" + s + ")"


def _show(e) -> tuple[str, int]:
    if isinstance(e, A.Num):
        return (str(e.value) if e.is_int else repr(float(e.value))), 11
    if isinstance(e, (A.BoolLit, A.Ident)):
        return str(e), 11
    if isinstance(e, A.Call):
        return f"{e.func}({', '.join(expr_text(a) for a in e.args)})", 11
    if isinstance(e, A.Unary):
        if e.op == "!":
            return "!" + _wrap(e.arg, 5), 5
        return "-" + _wrap(e.arg, 11), 10
    if isinstance(e, A.Binary):
        p = _PREC[e.op]
        rel = p == 7
        left = _wrap(e.left, p + 1 if rel else p)
        right = _wrap(e.right, p + 1)
        if right.startswith("-"):
            right = "(" + right + ")"
        sep = f" {e.op} " if e.op in _SPACED else e.op
        return left + sep + right, p
    if isinstance(e, A.Ite):
        return f"{_wrap(e.cond, 1)} ? {expr_text(e.then)} : {_wrap(e.other, 0)}", 0
    raise TypeError(f"not an expression: {e!r}")  # pragma: no cover


_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


# ============================================================ raw -> spec

def _error(reason: str, node, text: str, source) -> PrismSyntaxError:
    return PrismSyntaxError(reason, text=text, line=max(1, getattr(node, "line", 1) or 1),
                            column=max(1, getattr(node, "column", 1) or 1), source=source)


def _unsupported(reason: str, node, text: str, source) -> UnsupportedPropertyError:
    return UnsupportedPropertyError(reason, text=text, line=max(1, getattr(node, "line", 1) or 1),
                                    column=max(1, getattr(node, "column", 1) or 1), source=source)


def _has_path(e) -> bool:
    """Whether an expression tree contains a temporal operator or a label."""
    stack = [e]
    while stack:
        x = stack.pop()
        if isinstance(x, (PathOp, LabelRef)):
            return True
        if isinstance(x, A.Unary):
            stack.append(x.arg)
        elif isinstance(x, A.Binary):
            stack += (x.left, x.right)
        elif isinstance(x, A.Ite):
            stack += (x.cond, x.then, x.other)
        elif isinstance(x, A.Call):
            stack += x.args
    return False


def _has_temporal(e) -> bool:
    """Whether an expression tree contains a temporal operator."""
    stack = [e]
    while stack:
        x = stack.pop()
        if isinstance(x, PathOp):
            return True
        if isinstance(x, A.Unary):
            stack.append(x.arg)
        elif isinstance(x, A.Binary):
            stack += (x.left, x.right)
        elif isinstance(x, A.Ite):
            stack += (x.cond, x.then, x.other)
    return False


def _label_names(e, out: set) -> None:
    stack = [e]
    while stack:
        x = stack.pop()
        if isinstance(x, LabelRef):
            out.add(x.name)
        elif isinstance(x, PathOp):
            stack += x.args
        elif isinstance(x, A.Unary):
            stack.append(x.arg)
        elif isinstance(x, A.Binary):
            stack += (x.left, x.right)
        elif isinstance(x, A.Ite):
            stack += (x.cond, x.then, x.other)


def _start(e) -> tuple[int, int]:
    """(line, column) where an expression's text starts (its leftmost leaf)."""
    while True:
        if isinstance(e, A.Binary):
            e = e.left
        elif isinstance(e, A.Ite):
            e = e.cond
        else:
            return (getattr(e, "line", 1) or 1, getattr(e, "column", 1) or 1)


class _At:
    def __init__(self, pos):
        self.line, self.column = pos


def _idents(e) -> list[A.Ident]:
    out, stack = [], [e]
    while stack:
        x = stack.pop()
        if isinstance(x, A.Ident):
            out.append(x)
        elif isinstance(x, A.Unary):
            stack.append(x.arg)
        elif isinstance(x, A.Binary):
            stack += (x.left, x.right)
        elif isinstance(x, A.Ite):
            stack += (x.cond, x.then, x.other)
        elif isinstance(x, A.Call):
            stack += x.args
    return out


class _Converter:
    """Raw path expression -> LTL formula, collecting the atoms."""

    def __init__(self, text, source, consts, formulas, file_names):
        self.text = text
        self.source = source
        self.consts = consts
        self.formulas = formulas
        self.file_names = file_names
        self.atoms: dict[str, object] = {}
        self.positions: dict[str, tuple[int, int]] = {}
        self.by_expr: dict[A.Expr, str] = {}
        self.labels: set[str] = set()
        self.uses_file = False
        self.steps = 0          # unrolled steps of the enclosing bounded operators
        self.unrolled = False   # some bounded operator was unrolled into X

    # -- atoms
    def _note_file(self, e) -> None:
        if any(i.name in self.file_names for i in _idents(e)):
            self.uses_file = True

    def expr_atom(self, e: A.Expr) -> Formula:
        name = self.by_expr.get(e)
        if name is None:
            name = expr_text(e)
            if _IDENT.match(name):
                name = "(" + name + ")"
            while name in self.labels or name in self.atoms:
                name = "(" + name + ")"
            self.by_expr[e] = name
            self.atoms[name] = e
            self.positions[name] = _start(e)
            self._note_file(e)
        return Ap(name)

    def label_atom(self, x: LabelRef) -> Formula:
        if x.name not in self.atoms:
            self.atoms[x.name] = x.name
            self.positions[x.name] = (x.line, x.column)
        if x.name in self.file_names:
            self.uses_file = True
        return Ap(x.name)

    # -- bounds
    def bound_int(self, e: A.Expr) -> int:
        self._note_file(e)
        scope = Scope(self.consts, {}, self.formulas, self.text, self.source, "time bound")
        self.check_known(e, "a time bound")
        c = compile_expr(e, scope)
        if not c.is_const:
            raise _error("a time bound must be constant", e, self.text, self.source)
        if c.type == "double" and float(c.const).is_integer():
            return int(c.const)
        if c.type != "int":
            raise _error(f"a time bound must be an integer (dtmc and mdp have discrete time), "
                         f"not {c.type}", e, self.text, self.source)
        v = int(c.const)
        if v < 0:
            raise _error(f"a time bound must not be negative (got {v})", e, self.text, self.source)
        return v

    def check_known(self, e: A.Expr, what: str) -> None:
        for ident in _idents(e):
            if ident.name not in self.consts and ident.name not in self.formulas:
                raise _error(f"unknown constant {ident.name!r} in {what} (bounds may use "
                             "constants of the properties file, or of the model when the "
                             "parser is given the program)", ident, self.text, self.source)

    def interval(self, b: TimeBound, op: str = "F") -> tuple[int, int | None]:
        """``[lo, hi]`` steps (``hi`` None: unbounded above; never empty)."""
        if b.op == "[]":
            lo, hi = self.bound_int(b.low), self.bound_int(b.high)
            if hi < lo:
                raise _error(f"empty time interval [{lo},{hi}]", b, self.text, self.source)
            return lo, hi
        k = self.bound_int(b.low)
        if b.op == "<" and k == 0:
            raise _error(f"the strict time bound {op}<0 admits no step (steps start at 0; "
                         f"write {op}<=0 for the current state only)", b, self.text, self.source)
        return {"<=": (0, k), "<": (0, k - 1), ">=": (k, None), ">": (k + 1, None),
                "=": (k, k)}[b.op]

    def check_unroll(self, n: int, b) -> None:
        if n > MAX_UNROLL:
            raise _unsupported(f"bounded operators inside a larger LTL formula are unrolled "
                               f"into nested X, at most MAX_UNROLL={MAX_UNROLL} steps in all "
                               f"(this one needs {n}); a path that is a single bounded "
                               "operator on state formulas has no limit", b, self.text,
                               self.source)

    # -- the whole path
    def convert_path(self, e) -> tuple[Formula | None, StepBounded | None]:
        """The path as LTL, or as one step-bounded operator on state formulas
        (under any number of negations)."""
        negated, inner = False, e
        while isinstance(inner, A.Unary) and inner.op == "!" and _has_path(inner.arg):
            negated, inner = not negated, inner.arg
        if (isinstance(inner, PathOp) and inner.bound is not None
                and inner.op in ("F", "G", "U") and not any(_has_temporal(a) for a in inner.args)):
            lo, hi = self.interval(inner.bound, inner.op)
            if hi is not None or lo > 0:
                args = [self.conv(a) for a in inner.args]
                left = args[0] if inner.op == "U" else TRUE
                return None, StepBounded(inner.op, lo, hi, args[-1], left, negated)
        return self.conv(e), None

    # -- formulas
    def conv(self, e) -> Formula:
        if isinstance(e, PathOp):
            return self.temporal(e)
        if isinstance(e, LabelRef):
            return self.label_atom(e)
        if isinstance(e, A.BoolLit):
            return TRUE if e.value else FALSE
        if not _has_path(e):
            return self.expr_atom(e)
        if isinstance(e, A.Unary) and e.op == "!":
            return Not(self.conv(e.arg))
        if isinstance(e, A.Binary) and e.op in ("&", "|", "=>", "<=>"):
            a, b = self.conv(e.left), self.conv(e.right)
            return {"&": And, "|": Or, "=>": Implies, "<=>": Equiv}[e.op](a, b)
        if isinstance(e, A.Ite):
            c, a, b = self.conv(e.cond), self.conv(e.then), self.conv(e.other)
            return Or(And(c, a), And(Not(c), b))
        op = e.op if isinstance(e, (A.Unary, A.Binary)) else type(e).__name__
        raise _error(f"operator {op} cannot be applied to a path formula or a label "
                     "(only !, &, |, =>, <=> and ? : combine them)", e, self.text, self.source)

    def temporal(self, e: PathOp) -> Formula:
        op, b = e.op, e.bound
        if b is not None and op in ("X", "W", "R"):
            raise _unsupported(f"time bounds on {op} are not supported (only on F, G and U)",
                               b, self.text, self.source)
        if b is not None:
            lo, hi = self.interval(b, op)
            steps = self.steps + unrolled_depth(lo, hi)
            self.check_unroll(steps, b)
            outer, self.steps = self.steps, steps
        args = [self.conv(a) for a in e.args]
        if b is None:
            return {"X": X, "F": F, "G": G, "U": U, "W": W, "R": R}[op](*args)
        self.steps = outer
        self.unrolled |= unrolled_depth(lo, hi) > 0
        f = unroll(op, lo, hi, args[-1], args[0] if op == "U" else TRUE)
        if f.height > _MAX_HEIGHT:
            raise _unsupported(f"bounded operators inside a larger LTL formula are unrolled "
                               f"into nested X; this one nests {f.height} operators, more "
                               f"than the {_MAX_HEIGHT} the automaton construction takes "
                               f"(MAX_UNROLL={MAX_UNROLL} steps of F or G; U needs more per "
                               "step)", b, self.text, self.source)
        return f


def specs_from_raw(items: list, text: str, *, source: str | None = None,
                   program: A.Program | None = None, constants=None) -> list[PropertySpec]:
    """Turn :func:`~pmc_kit.prism.parse.parse_properties_raw` items into specs.

    ``constants`` gives values (a mapping or the ``--const`` text) for undefined
    constants of the properties file and of the model (``program``); only those
    that the properties use must be given."""
    text = text.replace("\r\n", "\n").replace("\r", "\n")
    given = parse_constants(constants)
    prog_formulas: dict = {}
    if program is not None:
        prog_formulas = {f.name: f.expr for f in program.formulas}
    file_formulas: dict[str, A.Expr] = {}
    file_labels: dict[str, A.Expr] = {}
    for it in items:
        if isinstance(it, A.FormulaDef):
            if it.name in file_formulas or it.name in prog_formulas:
                raise _error(f"formula {it.name!r} is already defined", it, text, source)
            file_formulas[it.name] = it.expr
        elif isinstance(it, A.LabelDef):
            if it.name in file_labels:
                raise _error(f"label {it.name!r} is defined twice", it, text, source)
            file_labels[it.name] = it.expr
    formulas = {**prog_formulas, **file_formulas}
    prog_consts, file_consts = property_constants(items, given, program, formulas, file_labels,
                                                  text=text, source=source)
    consts = {**prog_consts, **file_consts}
    file_names = set(file_consts) | set(file_formulas) | set(file_labels)
    out = []
    for it in items:
        if not isinstance(it, RawProperty):
            continue
        conv = _Converter(text, source, consts, formulas, file_names)
        labels: set[str] = set()
        _label_names(it.path, labels)
        conv.labels = labels
        path, bounded = conv.convert_path(it.path)
        bound = None
        if it.rel is not None:
            conv._note_file(it.value)
            scope = Scope(consts, {}, formulas, text, source, "probability bound")
            conv.check_known(it.value, "a probability bound")
            c = compile_expr(it.value, scope)
            if not c.is_const or c.type == "bool":
                raise _error("a probability bound must be a constant number", it.value, text,
                             source)
            v = float(c.const)
            if not 0.0 <= v <= 1.0:
                raise _error(f"a probability bound must be in [0, 1], not {v:g}", it.value, text,
                             source)
            bound = (it.rel, v)
        out.append(PropertySpec(kind=it.kind, bound=bound, path=path, atoms=dict(conv.atoms),
                                name=it.name, text=it.text, source=source, line=it.line,
                                column=it.column, constants=dict(consts),
                                formulas=dict(file_formulas), labels=dict(file_labels),
                                positions=dict(conv.positions),
                                uses_file_definitions=conv.uses_file,
                                file_constants=tuple(file_consts), doc=text,
                                bounded=bounded, unrolled=conv.unrolled))
    return out


def parse_properties(text: str, *, source: str | None = None, program: A.Program | None = None,
                     constants=None) -> list[PropertySpec]:
    """Parse PRISM/Storm properties (one, or a whole properties file) into
    :class:`PropertySpec` objects.

    ``program`` (the parsed model) and ``constants`` (values for undefined
    constants, as for :func:`~pmc_kit.prism.build_model`) are needed only when a
    probability or time bound uses the model's constants.
    """
    text = text.replace("\r\n", "\n").replace("\r", "\n")
    items = parse_properties_raw(text, source=source, program=program)
    return specs_from_raw(items, text, source=source, program=program, constants=constants)


def parse_property(text: str, *, source: str | None = None, program: A.Program | None = None,
                   constants=None) -> PropertySpec:
    """Parse exactly one property (``Pmax=? [ F "goal" ]``); see :func:`parse_properties`."""
    specs = parse_properties(text, source=source, program=program, constants=constants)
    if len(specs) != 1:
        t = text.replace("\r\n", "\n")
        raise PrismSyntaxError(f"expected exactly one property, found {len(specs)}", text=t,
                               line=1, column=1, source=source)
    return specs[0]


# ============================================================ evaluation

def property_labels(spec: PropertySpec, model, program: A.Program | None = None,
                    constants=None, *, extra_labels: Mapping[str, np.ndarray] | None = None
                    ) -> dict[str, np.ndarray]:
    """``bool[n]`` masks of every proposition of ``spec.path`` on ``model``.

    Expression atoms may use the model's variables, the program's formulas and
    constants (``program``, with ``constants`` for its undefined ones, as given to
    :func:`~pmc_kit.prism.build_model`) and the properties file's definitions.
    Label atoms are labels of the properties file, ``extra_labels`` (name ->
    ``bool[n]``, e.g. the CLI's ``--ap`` definitions) or the model's labels.
    Raises :class:`PrismSyntaxError` (with the position in the property) for
    unknown identifiers or labels and for atoms that are not Boolean.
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
        for ident in _idents(e):
            nm = ident.name
            if nm in variables or nm in consts or nm in formulas:
                continue
            hint = ""
            if nm in model.labels or nm in spec.labels:
                hint = f' (a label is written in quotes: "{nm}")'
            known = ", ".join(sorted(variables)) or "none"
            raise _error(f"unknown identifier {nm!r} in the property{hint}; the model's "
                         f"variables are: {known}", ident, text, source)
        c = compile_expr(e, scope)
        if c.type != "bool":
            raise _error(f"{what} must be Boolean, not {c.type}", _At(_start(e)), text, source)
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


# ============================================================ detection

_PROP_START = re.compile(
    r'\s*(?:"[^"\n]*"\s*:\s*)?'
    r'(?:(?:P|Pmax|Pmin)\s*(?:=\s*\?|<=|>=|<|>)'
    r'|(?:R|Rmax|Rmin)\s*(?:\{[^}]*\}\s*)?(?:=\s*\?|<=|>=|<|>|\[)'
    r'|(?:S)\s*(?:=\s*\?|<=|>=|<|>)'
    r'|filter\s*\(|multi\s*\()')


def is_property(text: str) -> bool:
    """Whether ``text`` looks like a PRISM property (``P=? [...]``, ``Pmax=? [...]``,
    ``P>=0.9 [...]``, ``"name": ...``; also the unsupported ``R``/``S``/``filter``
    forms, so that they get a clear error) rather than an LTL formula.

    >>> is_property('Pmax=? [F "goal"]'), is_property('F goal & G !crash')
    (True, False)
    """
    body = re.sub(r"//[^\n]*", "", text)
    return bool(_PROP_START.match(body)) and "[" in body or bool(
        re.match(r"\s*(?:filter|multi)\s*\(", body))
