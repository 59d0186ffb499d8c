"""The powerset construction with SCC-wise acceptance for obligation languages
(Dax, Eisinger & Klaedtke, "Mechanizing the powerset construction for restricted
classes of omega-automata", ATVA 2007).

The states are the subsets of NBA states reachable on a word; an SCC of the subset
automaton is accepting iff the NBA accepts the word of one of its cycles, repeated,
from its subset.  This is exact for the languages of weak deterministic automata; for
a weak NBA the result is kept only when it is equivalent to the breakpoint automaton
of the same NBA (a co-Büchi DRA), which is checked on their product.
"""

from __future__ import annotations

import numpy as np

from .dra import DRA
from .emptiness import accepting_cycle_states
from .explore import SafraLimits, explore, letter_classes, letter_groups, state_bits, succ_tables
from .graph import nontrivial_sccs, scc_labels
from .nba import NBA

__all__ = ["weak_powerset_to_dra"]


def _dcw_included(d1: DRA, d2: DRA) -> bool:
    """L(d1) ⊆ L(d2) for one-pair DRAs with ``Inf = all`` (co-Büchi) over the same APs."""
    f1, f2 = d1.fin[0], d2.fin[0]
    L = d1.num_letters

    def moves(state):
        a, b = state
        for l in range(L):
            yield (int(d1.delta[a, l]), int(d2.delta[b, l])), l
    order, rows = explore((d1.init, d2.init), moves, L)
    n = len(order)
    first = np.array([a for a, _ in order])
    succ = np.vstack(rows)
    # the edges of the product that stay outside Fin of d1
    ok = (~f1[first][:, None] & ~f1[first[succ]]).reshape(-1)
    src = np.repeat(np.arange(n), L)[ok]
    dst = succ.reshape(-1)[ok]
    if not src.size:
        return True
    lab = scc_labels(n, src, dst)
    cyc = nontrivial_sccs(n, src, dst, lab)
    return not any(cyc[s] and f2[b] for s, (_, b) in enumerate(order))


def _as_dcw(d: DRA) -> DRA | None:
    """``d`` as a one-pair DRA with Inf = all, when it is one (or has no pair)."""
    if d.num_pairs == 0:
        return DRA(d.aps, d.delta, d.init, np.ones((1, d.num_states), bool),
                   np.ones((1, d.num_states), bool))
    if d.num_pairs == 1:
        good = accepting_cycle_states(d, 0)
        # co-Büchi iff every cycle avoiding Fin is accepting: Inf can be widened
        # to all states outside Fin when no Fin-free cycle misses Inf
        widened = DRA(d.aps, d.delta, d.init, d.fin | ~good, np.ones_like(d.inf))
        return widened
    return None


def _cycle_word(delta: np.ndarray, lab: np.ndarray, s: int) -> list[int]:
    """The letters of a shortest cycle from ``s`` back to ``s`` inside its SCC (BFS)."""
    L = delta.shape[1]
    c = lab[s]
    prev = {s: None}
    queue = [s]
    found = None
    k = 0
    while k < len(queue) and found is None:
        u = queue[k]
        k += 1
        for l in range(L):
            v = int(delta[u, l])
            if lab[v] != c:
                continue
            if v == s:
                found = (u, l)
                break
            if v not in prev:
                prev[v] = (u, l)
                queue.append(v)
    word = [found[1]]
    u = found[0]
    while u != s:
        pu, pl = prev[u]
        word.append(pl)
        u = pu
    word.reverse()
    return word


def weak_powerset_to_dra(aut: NBA, reference: DRA,
                         limits: SafraLimits | None = None) -> DRA | None:
    """Powerset construction with SCC-wise acceptance (see the module doc).  The result
    is returned only if it is equivalent to ``reference`` (a co-Büchi DRA for the same
    language)."""
    limits = limits or SafraLimits()
    L = 1 << len(aut.aps)
    succ, _ = succ_tables(aut, limits)
    cls = letter_classes(succ, None, aut.num_states, L)
    S0 = 0
    for q in aut.init:
        S0 |= 1 << q

    def moves(S):
        for rep, letters in letter_groups(cls, state_bits(S), L):
            S2 = 0
            for q in state_bits(S):
                S2 |= succ[q][rep]
            yield S2, letters
    order, rows = explore(S0, moves, L, limits, "powerset construction")
    delta = np.vstack(rows)
    N = len(order)
    src = np.repeat(np.arange(N), L)
    dst = delta.reshape(-1)
    lab = scc_labels(N, src, dst)
    cyc = nontrivial_sccs(N, src, dst, lab)
    accepting = np.zeros(N, dtype=bool)
    decided: dict[int, bool] = {}
    for s in range(N):
        if not cyc[s]:
            continue
        c = int(lab[s])
        if c not in decided:
            start = NBA(aut.aps, aut.num_states, state_bits(order[s]), aut.edges, aut.num_acc)
            decided[c] = start.accepts([], _cycle_word(delta, lab, s))
        accepting[s] = decided[c]
    cand = DRA(aut.aps, delta, 0, ~accepting[None, :], np.ones((1, N), bool)).minimize()
    cw = _as_dcw(cand)
    rw = _as_dcw(reference)
    if cw is None or rw is None:
        return None
    if _dcw_included(cw, rw) and _dcw_included(rw, cw):
        return cand
    return None
