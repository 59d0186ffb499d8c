"""Type checking and compilation of PRISM expressions to numpy closures.

A compiled expression is a :class:`Compiled` with a static ``type`` (``"int"``,
``"double"`` or ``"bool"``) and a function ``fn(S)`` of a state batch ``S``
(``int64[v, k]``: one row per variable, one column per state) returning a
numpy array of length ``k`` or a scalar (constant subexpressions are folded
at compile time and returned as scalars; use :func:`evaluate` to broadcast).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Mapping

import numpy as np

from ..errors import PrismSyntaxError
from . import ast as A

__all__ = ["Compiled", "Scope", "compile_expr", "evaluate", "syntax_error"]

NUMERIC = ("int", "double")


@dataclass(frozen=True)
class Compiled:
    type: str
    fn: Callable
    const: object = None  # the value when the expression is constant
    is_const: bool = False


@dataclass
class Scope:
    """What identifiers mean while compiling.

    ``constants``: name -> (type, value); ``variables``: name -> (type, row);
    ``formulas``: name -> expression (expanded on use); ``text``/``source``
    for error positions.
    """

    constants: Mapping[str, tuple[str, object]]
    variables: Mapping[str, tuple[str, int]]
    formulas: Mapping[str, A.Expr]
    text: str = ""
    source: str | None = None
    what: str = "expression"  # used in 'unknown identifier' messages

    def error(self, reason: str, node) -> PrismSyntaxError:
        return syntax_error(reason, node, self.text, self.source)


def syntax_error(reason: str, node, text: str, source: str | None) -> PrismSyntaxError:
    """A :class:`PrismSyntaxError` at ``node``'s position (line and column, at least 1)
    in ``text``."""
    return PrismSyntaxError(reason, text=text, line=max(1, getattr(node, "line", 1) or 1),
                            column=max(1, getattr(node, "column", 1) or 1), source=source)


def _const(t: str, v) -> Compiled:
    if t == "bool":
        v = bool(v)
    elif t == "int":
        v = int(v)
    else:
        v = float(v)
    return Compiled(t, lambda S, _v=v: _v, v, True)


def evaluate(c: Compiled, S: np.ndarray | None, k: int | None = None) -> np.ndarray:
    """Evaluate over a batch and broadcast to length ``k`` (= ``S.shape[1]``)."""
    if k is None:
        k = S.shape[1]
    dtype = _DTYPES[c.type]
    r = c.fn(S)
    if isinstance(r, np.ndarray) and r.ndim == 1:
        return r if r.dtype == dtype else r.astype(dtype)
    return np.full(k, r, dtype=dtype)


_DTYPES = {"bool": np.dtype(bool), "int": np.dtype(np.int64), "double": np.dtype(np.float64)}


def _np_round(x):
    return np.floor(np.asarray(x, dtype=np.float64) + 0.5)


_BOOL_OPS = {
    "&": np.logical_and, "|": np.logical_or,
    "=>": lambda a, b: np.logical_or(np.logical_not(a), b),
    "<=>": lambda a, b: np.equal(a, b),
}
_CMP_OPS = {"=": np.equal, "!=": np.not_equal, "<": np.less, "<=": np.less_equal,
            ">": np.greater, ">=": np.greater_equal}


def _div(a, b):
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.true_divide(np.asarray(a, np.float64), b)


_ARITH_OPS = {"+": np.add, "-": np.subtract, "*": np.multiply, "/": _div}


def _scalar(v, t):
    if t == "bool":
        return bool(v)
    if t == "int":
        return int(v)
    return float(v)


def _make(t: str, fn: Callable, parts: list[Compiled]) -> Compiled:
    """Fold the node if all parts are constant."""
    if all(p.is_const for p in parts):
        with np.errstate(all="ignore"):
            v = fn(None)
        return _const(t, _scalar(np.asarray(v).item(), t))
    return Compiled(t, fn)


def compile_expr(e: A.Expr, scope: Scope, _stack: tuple[str, ...] = ()) -> Compiled:
    """Type-check ``e`` in ``scope`` and compile it. Raises PrismSyntaxError."""
    if isinstance(e, A.Num):
        return _const("int" if e.is_int else "double", e.value)
    if isinstance(e, A.BoolLit):
        return _const("bool", e.value)
    if isinstance(e, A.Ident):
        name = e.name
        if name in scope.variables:
            t, row = scope.variables[name]
            if t == "bool":
                return Compiled("bool", lambda S, _r=row: S[_r] != 0)
            return Compiled("int", lambda S, _r=row: S[_r])
        if name in scope.constants:
            t, v = scope.constants[name]
            return _const(t, v)
        if name in scope.formulas:
            if name in _stack:
                raise scope.error(f"formula {name!r} is defined in terms of itself", e)
            return compile_expr(scope.formulas[name], scope, _stack + (name,))
        raise scope.error(f"unknown identifier {name!r}", e)
    if isinstance(e, A.Unary):
        a = compile_expr(e.arg, scope, _stack)
        if e.op == "!":
            if a.type != "bool":
                raise scope.error(f"operator ! needs a Boolean operand, not {a.type}", e)
            return _make("bool", lambda S, f=a.fn: np.logical_not(f(S)), [a])
        if a.type not in NUMERIC:
            raise scope.error(f"unary - needs a number, not {a.type}", e)
        return _make(a.type, lambda S, f=a.fn: np.negative(f(S)), [a])
    if isinstance(e, A.Binary):
        a = compile_expr(e.left, scope, _stack)
        b = compile_expr(e.right, scope, _stack)
        op = e.op
        if op in _BOOL_OPS:
            if a.type != "bool" or b.type != "bool":
                raise scope.error(f"operator {op} needs Boolean operands, not {a.type} and {b.type}", e)
            f = _BOOL_OPS[op]
            return _make("bool", lambda S, f=f, x=a.fn, y=b.fn: f(x(S), y(S)), [a, b])
        if op in ("=", "!="):
            if (a.type == "bool") != (b.type == "bool"):
                raise scope.error(f"cannot compare {a.type} with {b.type} using {op}", e)
            f = _CMP_OPS[op]
            return _make("bool", lambda S, f=f, x=a.fn, y=b.fn: f(x(S), y(S)), [a, b])
        if op in _CMP_OPS:
            if a.type not in NUMERIC or b.type not in NUMERIC:
                raise scope.error(f"operator {op} needs numbers, not {a.type} and {b.type}", e)
            f = _CMP_OPS[op]
            return _make("bool", lambda S, f=f, x=a.fn, y=b.fn: f(x(S), y(S)), [a, b])
        if op in _ARITH_OPS:
            if a.type not in NUMERIC or b.type not in NUMERIC:
                raise scope.error(f"operator {op} needs numbers, not {a.type} and {b.type}", e)
            t = "double" if op == "/" or "double" in (a.type, b.type) else "int"
            f = _ARITH_OPS[op]
            return _make(t, lambda S, f=f, x=a.fn, y=b.fn: f(x(S), y(S)), [a, b])
        raise scope.error(f"unknown operator {op}", e)  # pragma: no cover
    if isinstance(e, A.Ite):
        c = compile_expr(e.cond, scope, _stack)
        a = compile_expr(e.then, scope, _stack)
        b = compile_expr(e.other, scope, _stack)
        if c.type != "bool":
            raise scope.error(f"the condition of ? : must be Boolean, not {c.type}", e)
        if (a.type == "bool") != (b.type == "bool"):
            raise scope.error(f"the branches of ? : have types {a.type} and {b.type}", e)
        t = "bool" if a.type == "bool" else ("int" if a.type == b.type == "int" else "double")
        if c.is_const:
            chosen = a if c.const else b
            if chosen.is_const:
                return _const(t, chosen.const)
            if t == "double" and chosen.type == "int":
                return Compiled(t, lambda S, f=chosen.fn: np.asarray(f(S), np.float64))
            return chosen
        return _make(t, lambda S, c=c.fn, x=a.fn, y=b.fn: np.where(c(S), x(S), y(S)), [c, a, b])
    if isinstance(e, A.Call):
        args = [compile_expr(x, scope, _stack) for x in e.args]
        for x in args:
            if x.type not in NUMERIC:
                raise scope.error(f"function {e.func} needs numeric arguments, not {x.type}", e)
        all_int = all(x.type == "int" for x in args)
        fns = [x.fn for x in args]
        f = e.func
        if f in ("min", "max"):
            red = np.minimum if f == "min" else np.maximum

            def fn(S, fns=fns, red=red):
                r = fns[0](S)
                for g in fns[1:]:
                    r = red(r, g(S))
                return r
            return _make("int" if all_int else "double", fn, args)
        if f in ("floor", "ceil", "round"):
            g = {"floor": np.floor, "ceil": np.ceil, "round": _np_round}[f]
            if all_int:
                return args[0]
            return _make("int", lambda S, g=g, x=fns[0]: g(x(S)).astype(np.int64), args)
        if f == "pow":
            if all_int:
                err = scope.error("pow of integers with a negative exponent "
                                  "(write pow(1.0 * a, b) for a real power)", e)

                def fn(S, x=fns[0], y=fns[1], err=err):
                    ex = y(S)
                    if np.any(np.asarray(ex) < 0):
                        raise err
                    return np.power(np.asarray(x(S), np.int64), ex)
                return _make("int", fn, args)
            return _make("double", lambda S, x=fns[0], y=fns[1]:
                         np.power(np.asarray(x(S), np.float64), y(S)), args)
        if f == "mod":
            if not all_int:
                raise scope.error("function mod needs integer arguments", e)

            err = scope.error("mod(a, 0): modulo by zero", e)

            def fn(S, x=fns[0], y=fns[1], err=err):
                d = y(S)
                if np.any(np.asarray(d) == 0):
                    raise err
                return np.mod(x(S), d)
            return _make("int", fn, args)
        if f == "log":
            def fn(S, x=fns[0], y=fns[1]):
                with np.errstate(divide="ignore", invalid="ignore"):
                    return np.log(np.asarray(x(S), np.float64)) / np.log(np.asarray(y(S), np.float64))
            return _make("double", fn, args)
        raise scope.error(f"unknown function {f!r}", e)  # pragma: no cover
    raise TypeError(f"not an expression: {e!r}")  # pragma: no cover
