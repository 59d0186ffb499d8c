"""Hypothesis strategies shared by the test suite (on sys.path via pytest's pythonpath)."""

from __future__ import annotations

from hypothesis import strategies as st

from pmc_kit.ltl import formula as fm

APS = ("a", "b", "c")

_UNARY = {"!": fm.Not, "X": fm.X, "F": fm.F, "G": fm.G}
_BINARY = {"&": fm.And, "|": fm.Or, "xor": fm.Xor, "->": fm.Implies, "<->": fm.Equiv,
           "U": fm.U, "R": fm.R, "W": fm.W, "M": fm.M}


def formulas(aps=APS, max_leaves: int = 8):
    """Random formulas over ``aps`` using every operator."""
    leaves = st.one_of(
        st.sampled_from([fm.Ap(a) for a in aps]),
        st.sampled_from([fm.TRUE, fm.FALSE]),
    )

    def extend(children):
        un = st.tuples(st.sampled_from(sorted(_UNARY)), children).map(
            lambda t: _UNARY[t[0]](t[1]))
        bi = st.tuples(st.sampled_from(sorted(_BINARY)), children, children).map(
            lambda t: _BINARY[t[0]](t[1], t[2]))
        return st.one_of(un, bi)

    return st.recursive(leaves, extend, max_leaves=max_leaves)


def letters(aps=APS):
    return st.frozensets(st.sampled_from(aps))


def lassos(aps=APS, max_prefix: int = 4, max_loop: int = 4):
    """Lasso words ``(prefix, loop)``."""
    return st.tuples(st.lists(letters(aps), max_size=max_prefix),
                     st.lists(letters(aps), min_size=1, max_size=max_loop))
