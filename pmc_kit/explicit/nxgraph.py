"""Models as networkx graphs (networkx is imported only here, and only when called).

A model becomes a ``networkx.MultiDiGraph`` whose nodes are its states and whose
edges are its transition entries: one edge ``s -> t`` per choice of ``s`` with a
successor ``t``, so that parallel edges keep apart the choices (actions) that lead
to the same state.

* node ``s``: ``name`` (the state printed, e.g. ``"(x=4, y=1)"``), ``labels``
  (the sorted tuple of the labels that hold in ``s``), ``initial`` (bool);
* edge ``(s, t, key)``: ``key`` and ``choice`` (the global choice index), ``action``
  (its action name, ``""`` for the unlabelled action) and ``prob``;
* graph: ``kind`` (``"mdp"`` or ``"dtmc"``).

The states of a choice and their probabilities are thus the out-edges of ``s`` with
that ``choice``; ``sum(prob)`` over them is 1.
"""

from __future__ import annotations

import numpy as np

__all__ = ["model_to_networkx"]


def model_to_networkx(model, *, node_name=None):
    """The ``networkx.MultiDiGraph`` of a model (see the module docstring).

    Parameters
    ----------
    model : SparseMDP-like
        Any object with the arrays of a :class:`~pmc_kit.explicit.mdp.SparseMDP`.
    node_name : callable, optional
        ``p -> str`` for the ``name`` attribute (default ``model.state_name``).

    Returns
    -------
    networkx.MultiDiGraph
    """
    import networkx as nx

    n = model.num_states
    name = node_name or model.state_name
    names = sorted(model.labels)
    lab_of: list[list[str]] = [[] for _ in range(n)]
    for nm in names:
        for s in np.flatnonzero(model.labels[nm]).tolist():
            lab_of[s].append(nm)
    init = np.zeros(n, bool)
    init[np.asarray(model.initial)] = True
    g = nx.MultiDiGraph(kind=model.kind)
    g.add_nodes_from((s, {"name": name(s), "labels": tuple(lab_of[s]), "initial": bool(init[s])})
                     for s in range(n))
    rs = np.asarray(model.row_start)
    ch = np.repeat(np.arange(model.num_choices), np.diff(rs))
    src = np.asarray(model.choice_state)[ch]
    acts = [model.action_names[a] for a in np.asarray(model.choice_action)[ch].tolist()]
    g.add_edges_from((s, t, c, {"choice": c, "action": a, "prob": p})
                     for s, t, c, a, p in zip(src.tolist(), np.asarray(model.col).tolist(),
                                              ch.tolist(), acts, np.asarray(model.prob).tolist()))
    return g
