"""Automata with acceptance marks and an Emerson-Lei condition, as DRAs and NBAs.

The input is an automaton whose acceptance is given by *marks* (the acceptance sets of
each edge, or of each state) and an :class:`~pmc_kit.automata.acceptance.Acceptance`
condition, the form in which HOA v1 writes automata:

* :func:`edges_to_nba`: edge lists ``edges[q] = [(guard, dst, marks), ...]`` with a
  generalised Büchi condition, as a transition-based :class:`NBA`;
* :func:`edges_to_dra`: deterministic edge lists (one start state, disjoint guards,
  missing letters lead to a rejecting sink) with any condition, as a :class:`DRA`: the
  condition is put in disjunctive normal form, one Rabin pair per disjunct; a disjunct
  with several ``Inf`` is degeneralised with a round-robin counter; transition marks
  are moved into the target states.  The result is minimised, or, with
  ``keep_states=True``, keeps the input's state numbers.

:func:`pmc_kit.automata.boolean.marked_to_dra` does the same for the complete
transition tables with state marks of the Boolean operations.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..errors import UnsupportedError
from .acceptance import Acceptance, advance_counters, holds, pair_membership
from .dra import DRA
from .nba import NBA

__all__ = ["edges_to_nba", "edges_to_dra"]

#: edges[q]: (guard, target, marks) for each edge leaving state q
MarkedEdges = Sequence[Sequence[tuple[int, int, frozenset]]]


def edges_to_nba(aps, num_states: int, starts, edges: MarkedEdges, acc: Acceptance, *,
                 name: str | None = None) -> NBA:
    """The NBA of a generalised Büchi condition (see the module doc): its ``Inf`` sets,
    in increasing order, become the NBA's acceptance sets; other marks are dropped."""
    if not acc.is_generalized_buchi():
        raise ValueError("edges_to_nba needs a generalised Büchi condition")
    sets = acc.inf_sets()
    bit = {s: 1 << i for i, s in enumerate(sets)}
    out = [[(g, d, sum(bit[s] for s in marks if s in bit)) for g, d, marks in es]
           for es in edges]
    return NBA(tuple(aps), num_states, starts, out, len(sets), name=name)


def edges_to_dra(aps, num_states: int, start: int, edges: MarkedEdges, acc: Acceptance, *,
                 name: str | None = None, keep_states: bool = False) -> DRA:
    """The DRA of a deterministic automaton with marks (see the module doc).

    ``keep_states=True`` keeps the state numbers (state ``q`` of the result is state
    ``q`` of the input; a rejecting sink is added after them when a letter is missing)
    and does not reduce the automaton; this needs state-based marks (every edge leaving
    a state has the same marks) and at most one ``Inf`` per disjunct of the condition.
    """
    L = 1 << len(aps)
    dnf = acc.dnf()
    multi = [i for i, (_, infs) in enumerate(dnf) if len(infs) > 1]
    n = num_states
    # delta over letters (sink = -1)
    tbl = np.full((n, L), -1, dtype=np.int64)
    accs: list[list[frozenset]] = [[frozenset()] * L for _ in range(n)]
    for q, es in enumerate(edges):
        seen = 0
        for g, d, marks in es:
            if seen & g:
                raise ValueError("edges_to_dra needs a deterministic automaton")
            seen |= g
            l = 0
            while g:
                if g & 1:
                    tbl[q, l] = d
                    accs[q][l] = marks
                g >>= 1
                l += 1
    # state-based marks: every edge leaving q carries the same marks
    smarks: list[frozenset | None] = []
    for es in edges:
        ms = {marks for _, _, marks in es}
        smarks.append(next(iter(ms)) if len(ms) == 1 else (frozenset() if not ms else None))
    state_based = all(m is not None for m in smarks)
    if keep_states:
        return _dra_in_input_numbering(aps, start, tbl, smarks, dnf, multi, state_based, name)
    # state of the result: (q, marks of the incoming edge, counters, wrapped disjuncts)
    zero = tuple(0 for _ in multi)
    sink = (-1, frozenset(), zero, frozenset())
    first = (start, smarks[start] if state_based else frozenset(), zero, frozenset())
    index = {first: 0}
    order = [first]
    rows = []
    i = 0
    while i < len(order):
        q, _, ctr, _ = order[i]
        i += 1
        row = np.zeros(L, dtype=np.int64)
        for l in range(L):
            d = int(tbl[q, l]) if q >= 0 else -1
            if d < 0:
                key = sink
            else:
                marks = smarks[d] if state_based else accs[q][l]
                nctr, wrapped = advance_counters(multi, dnf, ctr, lambda a: holds(a, marks))
                key = (d, marks, nctr, wrapped)
            j = index.get(key)
            if j is None:
                j = index[key] = len(order)
                order.append(key)
            row[l] = j
        rows.append(row)
    N = len(order)
    fin = np.zeros((len(dnf), N), dtype=bool)
    inf = np.zeros((len(dnf), N), dtype=bool)
    for s, (q, marks, _, wrapped) in enumerate(order):
        if q < 0:
            fin[:, s] = True
        else:
            fin[:, s], inf[:, s] = pair_membership(dnf, marks, wrapped)
    # state 0 is the initial state with no incoming edge: its marks are empty,
    # which is harmless since it is visited once before any edge is taken
    return DRA(tuple(aps), np.vstack(rows), 0, fin, inf, name=name).minimize()


def _dra_in_input_numbering(aps, start, tbl, smarks, dnf, multi, state_based, name) -> DRA:
    """:func:`edges_to_dra` with ``keep_states=True``."""
    if not state_based or multi:
        raise UnsupportedError(
            "the automaton keeps its state numbers only with state-based acceptance and "
            "at most one Inf per disjunct of its condition (a Rabin condition)")
    n = tbl.shape[0]
    sink = bool((tbl < 0).any())
    N = n + sink
    delta = np.where(tbl < 0, n, tbl)
    if sink:
        delta = np.vstack([delta, np.full((1, tbl.shape[1]), n, np.int64)])
    fin = np.zeros((len(dnf), N), dtype=bool)
    inf = np.zeros((len(dnf), N), dtype=bool)
    for q in range(n):
        fin[:, q], inf[:, q] = pair_membership(dnf, smarks[q])
    if sink:
        fin[:, n] = True
        inf[:, n] = False
    return DRA(tuple(aps), delta, start, fin, inf, name=name)
