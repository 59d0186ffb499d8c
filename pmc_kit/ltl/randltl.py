"""Random LTL formulas and random lasso words, for tests and benchmarks.

``random_formula`` follows the idea of Spot's ``randltl``: a tree of a given size
(number of nodes) whose inner nodes are drawn uniformly from the requested
operators.  ``random_lasso`` draws an ultimately periodic word.  Both take a
:class:`random.Random` so that results are reproducible from a seed.
"""

from __future__ import annotations

import random as _random
from typing import Sequence

from .formula import FALSE, TRUE, Ap, Formula, build

__all__ = ["random_formula", "random_lasso", "UNARY", "BINARY", "ALL_OPS"]

UNARY = ("!", "X", "F", "G")
BINARY = ("&", "|", "xor", "->", "<->", "U", "R", "W", "M")
ALL_OPS = UNARY + BINARY


def random_formula(rng: _random.Random, size: int, aps: Sequence[str] = ("a", "b", "c"),
                   ops: Sequence[str] = ALL_OPS, p_const: float = 0.05) -> Formula:
    """A random formula with about ``size`` nodes (before normalisation).

    Parameters
    ----------
    rng : random.Random
        The source of randomness (the result depends only on its state).
    size : int
        The number of nodes to draw, at least 1.
    aps : sequence of str, default ``("a", "b", "c")``
        The propositions to use.
    ops : sequence of str, default all operators
        The operators to use (codes as in :data:`~pmc_kit.ltl.formula.OPS`).
    p_const : float, default 0.05
        The probability of a leaf being ``true`` or ``false``.

    Returns
    -------
    Formula

    Raises
    ------
    ValueError
        If ``size < 1``.

    Examples
    --------
    >>> import random
    >>> from pmc_kit.ltl.randltl import random_formula
    >>> f = random_formula(random.Random(1), 8, aps=("p", "q"))
    >>> set(f.aps()) <= {"p", "q"}
    True
    """
    unary = [o for o in ops if o in UNARY]
    binary = [o for o in ops if o in BINARY]
    if size < 1:
        raise ValueError(f"random_formula(): size must be >= 1, got {size = }")

    def rec(n: int) -> Formula:
        if n <= 1 or (not unary and n == 2) or (not unary and not binary):
            if rng.random() < p_const:
                return rng.choice((TRUE, FALSE))
            return Ap(rng.choice(list(aps)))
        if n == 2 or not binary or (unary and rng.random() < len(unary) / len(ops)):
            return build(rng.choice(unary), [rec(n - 1)])
        left = rng.randint(1, n - 2)
        return build(rng.choice(binary), [rec(left), rec(n - 1 - left)])

    return rec(size)


def random_lasso(rng: _random.Random, aps: Sequence[str] = ("a", "b", "c"),
                 max_prefix: int = 4, max_loop: int = 4) -> tuple[list[frozenset[str]],
                                                                     list[frozenset[str]]]:
    """A random lasso word ``(prefix, loop)``; letters are frozensets of AP names.

    Parameters
    ----------
    rng : random.Random
    aps : sequence of str, default ``("a", "b", "c")``
        Each proposition is true in a letter with probability 1/2.
    max_prefix : int, default 4
        The prefix has 0 to ``max_prefix`` letters.
    max_loop : int, default 4
        The loop has 1 to ``max_loop`` letters.

    Returns
    -------
    (list of frozenset, list of frozenset)

    Examples
    --------
    >>> import random
    >>> from pmc_kit.ltl import holds, parse_ltl
    >>> from pmc_kit.ltl.randltl import random_lasso
    >>> prefix, loop = random_lasso(random.Random(0))
    >>> 1 <= len(loop) <= 4
    True
    >>> holds(parse_ltl("G F a | F G !a"), prefix, loop)
    True
    """
    def letter() -> frozenset[str]:
        return frozenset(a for a in aps if rng.random() < 0.5)

    prefix = [letter() for _ in range(rng.randint(0, max_prefix))]
    loop = [letter() for _ in range(rng.randint(1, max_loop))]
    return prefix, loop
