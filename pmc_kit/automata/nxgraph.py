"""Automata as networkx graphs (networkx is imported only here, and only when called).

* a :class:`~pmc_kit.automata.dra.DRA` becomes a ``networkx.DiGraph``: one edge
  ``q -> d`` per pair of states with some letter between them, carrying ``letters``
  (the sorted letters ``l`` with ``delta[q, l] == d``, bit ``i`` = ``aps[i]``) and
  ``guard`` (the same set as a Boolean formula, e.g. ``"a & !b"``); nodes carry
  ``initial``, ``fin`` and ``inf`` (the pairs whose set holds the state);
* an :class:`~pmc_kit.automata.nba.NBA` becomes a ``networkx.MultiDiGraph``: one edge
  per automaton edge ``(guard, dst, acc)``, carrying ``letters``, ``guard`` and
  ``acc`` (the sorted acceptance sets of the edge); nodes carry ``initial``.

Both graphs carry ``aps`` (and the DRA ``pairs``, the NBA ``num_acc``) as graph
attributes.
"""

from __future__ import annotations

from .alphabet import guard_letters, guard_to_text

__all__ = ["dra_to_networkx", "nba_to_networkx"]


def _text(g: int, aps) -> str:
    return guard_to_text(g, len(aps), list(aps), and_=" & ", or_=" | ", not_="!", true="true",
                         false="false")


def dra_to_networkx(dra):
    """The ``networkx.DiGraph`` of a DRA (see the module docstring).

    Examples
    --------
    >>> from pmc_kit.automata import translate
    >>> g = dra_to_networkx(translate("a U b"))
    >>> sorted((q, d, e["guard"]) for q, d, e in g.edges(data=True))
    [(0, 0, 'a & !b'), (0, 1, '!a & !b'), (0, 2, 'b'), (1, 1, 'true'), (2, 2, 'true')]
    >>> g.nodes[2]
    {'initial': False, 'fin': (), 'inf': (0,)}
    """
    import networkx as nx

    g = nx.DiGraph(aps=dra.aps, pairs=dra.num_pairs)
    for q in range(dra.num_states):
        g.add_node(q, initial=q == dra.init,
                   fin=tuple(i for i in range(dra.num_pairs) if dra.fin[i, q]),
                   inf=tuple(i for i in range(dra.num_pairs) if dra.inf[i, q]))
    for q in range(dra.num_states):
        by_dst: dict[int, int] = {}
        for l, d in enumerate(dra.delta[q].tolist()):
            by_dst[d] = by_dst.get(d, 0) | (1 << l)
        for d in sorted(by_dst):
            g.add_edge(q, d, letters=guard_letters(by_dst[d]), guard=_text(by_dst[d], dra.aps))
    return g


def nba_to_networkx(nba):
    """The ``networkx.MultiDiGraph`` of an NBA (see the module docstring).

    Examples
    --------
    >>> from pmc_kit.automata.ltl2nba import ltl_to_tgba
    >>> from pmc_kit.ltl import parse_ltl
    >>> g = nba_to_networkx(ltl_to_tgba(parse_ltl("G F a")))
    >>> g.graph["num_acc"], sorted(e["guard"] for _, _, e in g.edges(data=True))
    (1, ['!a', 'a'])
    """
    import networkx as nx

    g = nx.MultiDiGraph(aps=nba.aps, num_acc=nba.num_acc)
    init = set(nba.init)
    for q in range(nba.num_states):
        g.add_node(q, initial=q in init)
    for q in range(nba.num_states):
        for guard, d, acc in nba.edges[q]:
            g.add_edge(q, d, letters=guard_letters(guard), guard=_text(guard, nba.aps),
                       acc=tuple(j for j in range(nba.num_acc) if (acc >> j) & 1))
    return g
