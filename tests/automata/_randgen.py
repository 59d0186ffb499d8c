"""Random formulas and lasso words for the automata tests."""

from __future__ import annotations

import random

from pmc_kit.ltl import (FALSE, TRUE, And, Ap, Equiv, F, G, Implies, M, Not, Or, R, U, W, X,
                         Xor)

UNARY = [Not, X, F, G]
BINARY = [And, Or, Xor, Implies, Equiv, U, R, W, M]


def random_formula(rng: random.Random, size: int, aps=("a", "b", "c", "d")):
    """A random formula with about ``size`` nodes using every operator."""
    if size <= 1:
        r = rng.random()
        if r < 0.05:
            return TRUE
        if r < 0.1:
            return FALSE
        return Ap(rng.choice(aps))
    if size == 2 or rng.random() < 0.35:
        op = rng.choice(UNARY)
        return op(random_formula(rng, size - 1, aps))
    op = rng.choice(BINARY)
    left = rng.randint(1, size - 2)
    return op(random_formula(rng, left, aps), random_formula(rng, size - 1 - left, aps))


def random_lasso(rng: random.Random, aps=("a", "b", "c", "d"), max_prefix=4, max_loop=4):
    def letter():
        return {a for a in aps if rng.random() < 0.5}
    prefix = [letter() for _ in range(rng.randint(0, max_prefix))]
    loop = [letter() for _ in range(rng.randint(1, max_loop))]
    return prefix, loop


def random_nba(rng: random.Random, aps=("a", "b"), max_states=5, max_acc=2):
    """A random transition-based generalised Büchi automaton."""
    from pmc_kit.automata.alphabet import full_guard
    from pmc_kit.automata.nba import NBA
    n = rng.randint(1, max_states)
    m = rng.randint(0, max_acc)
    full = full_guard(len(aps))
    edges = []
    for _ in range(n):
        lst = []
        for _ in range(rng.randint(0, 4)):
            g = rng.randint(0, full)
            lst.append((g, rng.randrange(n), rng.randint(0, (1 << m) - 1)))
        edges.append(lst)
    init = rng.sample(range(n), rng.randint(1, min(2, n)))
    return NBA(aps, n, init, edges, m)
