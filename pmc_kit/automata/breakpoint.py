"""The breakpoint construction of Miyano & Hayashi (TCS 32, 1984) for weak automata.

When every SCC of a TGBA is either rejecting or inherently accepting (every cycle
accepting), the language is accepted by the co-Büchi condition "eventually stay in an
accepting SCC", which the breakpoint construction determinises: states ``(S, B)``
where ``S`` is the subset of reachable states and ``B ⊆ S`` the runs that stayed in
the accepting region since the last breakpoint; one Rabin pair with
``Fin = breakpoints``, ``Inf = all``.
"""

from __future__ import annotations

import numpy as np

from .dra import DRA
from .explore import SafraLimits, explore, finish, letter_classes, letter_groups, state_bits, \
    succ_tables
from .nba import NBA

__all__ = ["weak_to_dra"]


def weak_to_dra(aut: NBA, limits: SafraLimits | None = None) -> DRA:
    """Breakpoint (Miyano-Hayashi) construction for a weak TGBA."""
    limits = limits or SafraLimits()
    kinds = aut.scc_kinds()
    if (kinds == 3).any():
        raise ValueError("weak_to_dra needs a weak automaton")
    L = 1 << len(aut.aps)
    A = 0
    for q in range(aut.num_states):
        if kinds[q] == 2:
            A |= 1 << q
    succ, _ = succ_tables(aut, limits)
    cls = letter_classes(succ, None, aut.num_states, L)
    S0 = 0
    for q in aut.init:
        S0 |= 1 << q
    memo: dict[tuple[int, int], int] = {}

    def post(S, l):
        key = (S, l)
        r = memo.get(key)
        if r is None:
            r = 0
            for q in state_bits(S):
                r |= succ[q][l]
            memo[key] = r
        return r

    # States (S, B) with B ⊆ S ∩ A; B = ∅ is the breakpoint (Fin).  From a
    # breakpoint the next B is succ(S) ∩ A, so runs are tracked one step
    # after the breakpoint and no extra flag is needed in the state.
    def moves(state):
        S, B = state
        for rep, letters in letter_groups(cls, state_bits(S), L):
            S2 = post(S, rep)
            yield (S2, (post(B, rep) if B else S2) & A), letters
    order, rows = explore((S0, S0 & A), moves, L, limits)
    fin = np.array([[B == 0 for _, B in order]])
    inf = np.ones_like(fin)
    return finish(aut.aps, rows, fin, inf)
