"""Emptiness of deterministic Rabin automata, state by state.

The automaton is read as a graph: an edge ``q -> delta[q, letter]`` for every letter.
A run is accepted by Rabin pair ``i`` iff it stays, from some point on, on states outside
``Fin_i`` and visits ``Inf_i`` infinitely often; its infinity set then lies on a cycle
through an ``Inf_i`` state that avoids ``Fin_i``.  Conversely every such cycle, reached
from the initial state, is the infinity set of an accepted run (the automaton is
complete and every edge has a letter).

* :func:`accepting_cycle_states`: the states on such cycles, per pair;
* :func:`nonempty_states`: the states from which some word is accepted.

Both take any object with the arrays ``delta[q, letter]``, ``fin[p, q]`` and
``inf[p, q]`` of a :class:`~pmc_kit.automata.dra.DRA`.
"""

from __future__ import annotations

import numpy as np

from .graph import backward_reachable, nontrivial_sccs, scc_labels, table_edges

__all__ = ["accepting_cycle_states", "nonempty_states"]


def accepting_cycle_states(dra, pair: int | None = None, *, edges=None) -> np.ndarray:
    """The automaton states on a cycle through ``Inf_i`` that avoids ``Fin_i``.

    State ``q`` is marked for pair ``i`` iff some cycle of the automaton graph (one
    edge or more, on any letters) passes through ``q``, visits a state of ``Inf_i`` and
    visits no state of ``Fin_i``; that is, ``q`` is outside ``Fin_i`` and its strongly
    connected component in the graph restricted to the states outside ``Fin_i`` has a
    cycle (several states or a self-loop) and an ``Inf_i`` state.  These are exactly the
    states that some run accepted by pair ``i`` visits infinitely often.

    Parameters
    ----------
    dra : DRA
    pair : int, optional
        One pair; by default all pairs.
    edges : (int array, int array), optional
        The edges ``(src, dst)`` of the graph when the caller has them (as
        :func:`~pmc_kit.automata.graph.table_edges` gives them); edges between
        different strongly connected components may be left out, since they lie on
        no cycle.

    Returns
    -------
    bool array
        ``bool[pairs, Q]`` (one row per pair), or ``bool[Q]`` for one ``pair``.

    Examples
    --------
    >>> from pmc_kit.automata import accepting_cycle_states, translate
    >>> dra = translate("F(a & X G !a)")
    >>> accepting_cycle_states(dra).tolist() == [list(dra.inf[0] & ~dra.fin[0])]
    True
    """
    delta = np.asarray(dra.delta)
    n = delta.shape[0]
    fin = np.asarray(dra.fin, dtype=bool)
    inf = np.asarray(dra.inf, dtype=bool)
    src, dst = table_edges(delta) if edges is None else edges
    pairs = range(fin.shape[0]) if pair is None else [pair]
    out = np.zeros((len(pairs), n), dtype=bool)
    for row, i in enumerate(pairs):
        ok = ~fin[i][src] & ~fin[i][dst]
        s2, d2 = src[ok], dst[ok]
        lab = scc_labels(n, s2, d2)
        cyc = nontrivial_sccs(n, s2, d2, lab) & ~fin[i]
        hit = np.zeros(int(lab.max()) + 1, dtype=bool)
        hit[lab[cyc & inf[i]]] = True
        out[row] = cyc & hit[lab]
    return out if pair is None else out[0]


def nonempty_states(dra) -> np.ndarray:
    """The states from which some word is accepted.

    These are the states that can reach, in the automaton graph, a state of
    :func:`accepting_cycle_states` of some pair.

    Parameters
    ----------
    dra : DRA

    Returns
    -------
    bool array of shape (Q,)

    Examples
    --------
    >>> from pmc_kit.automata import nonempty_states, translate
    >>> dra = translate("a U b")
    >>> int(nonempty_states(dra).sum()) == dra.num_states - 1     # all but the sink
    True
    """
    src, dst = table_edges(np.asarray(dra.delta))
    good = accepting_cycle_states(dra, edges=(src, dst)).any(axis=0)
    return backward_reachable(len(good), src, dst, good)
