"""Accepting end components of a Rabin product, as a named result.

For every Rabin pair ``(Fin_i, Inf_i)`` the product restricted to the states outside
``Fin_i`` (and on an automaton cycle through ``Inf_i`` that avoids ``Fin_i``) is
decomposed into maximal end components (for a DTMC: bottom SCCs that are closed in
the chain); those that contain an ``Inf_i`` state are *accepting*: a scheduler can
stay in one forever and visit ``Inf_i`` infinitely often.  ``Pmax`` of the formula is
the maximal probability of reaching their union ([BK08, sect. 10.6.4]).

The result is computed once per product MDP and kept (weakly, with the MDP).
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np

from ..._arrays import unique
from ...automata.emptiness import accepting_cycle_states
from ..scc import bottom_sccs
from ..structure import structure
from ..mec import mec_decomposition

__all__ = ["AcceptingComponents", "PairComponents", "find_accepting_components"]


@dataclass(frozen=True, eq=False)
class PairComponents:
    """The accepting components of one Rabin pair.

    Attributes
    ----------
    pair : int
        The pair ``i``.
    states : bool[N]
        States in an accepting component of pair ``i``.
    choices : bool[C] or None
        Choices that stay inside their component (``None`` for a DTMC: every choice).
    inf : bool[N]
        ``Inf_i`` on product states.
    count : int
        Number of accepting components of this pair.
    """

    pair: int
    states: np.ndarray
    choices: np.ndarray | None
    inf: np.ndarray
    count: int


@dataclass(frozen=True, eq=False)
class AcceptingComponents:
    """The accepting end components (MDP) or bottom SCCs (DTMC) of a Rabin product.

    Attributes
    ----------
    states : bool[N]
        States in some accepting component (the product's label ``acc``).
    count : int
        Number of accepting components, counted per pair.
    pairs : tuple of PairComponents
        The components of every pair that has some, in pair order.
    """

    states: np.ndarray
    count: int
    pairs: tuple[PairComponents, ...]

    def __repr__(self) -> str:
        return (f"AcceptingComponents({self.count} component{'s' * (self.count != 1)}, "
                f"{int(self.states.sum())} states, pairs={[p.pair for p in self.pairs]})")


_CACHE: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def find_accepting_components(mdp, dra, orig_q: np.ndarray, inf: np.ndarray
                              ) -> AcceptingComponents:
    """The accepting components of the product MDP ``mdp`` (cached per ``mdp``).

    Parameters
    ----------
    mdp : SparseMDP
        The product in Storm's layout (an MDP or a DTMC).
    dra : DRA
        The product's automaton.
    orig_q : int32[N]
        The automaton state of every product state.
    inf : bool[p, N]
        The pairs' ``Inf`` sets on product states.

    Returns
    -------
    AcceptingComponents
    """
    try:
        hit = _CACHE.get(mdp)
    except TypeError:
        hit = None
    if hit is not None:
        return hit
    S = structure(mdp)
    N = mdp.num_states
    acc = np.zeros(N, bool)
    parts = []
    count = 0
    for i in range(np.asarray(dra.fin).shape[0]):
        # no Fin_i state, and an automaton state on a cycle through Inf_i avoiding Fin_i
        allowed = accepting_cycle_states(dra, i)[orig_q]
        if not allowed.any():
            continue
        if mdp.kind == "dtmc":
            k, lab = bottom_sccs(S, allowed)
            # a BSCC of the restricted graph is accepting only if it is closed in the chain
            choice_mask = None
            closed = np.ones(k, bool)
            if k:
                src = S.entry_state
                leave = (lab[src] >= 0) & (lab[S.graph_col] != lab[src])
                closed[unique(lab[src[leave]])] = False
            member = lab
        else:
            dec = mec_decomposition(S, allowed)
            k, member, choice_mask = dec.num_mecs, dec.mec_of_state, dec.choice_mask
            closed = np.ones(k, bool)
        if k == 0:
            continue
        hit_k = np.zeros(k, bool)
        infs = inf[i] & (member >= 0)
        hit_k[member[infs]] = True
        good = hit_k & closed
        in_acc = (member >= 0) & good[np.maximum(member, 0)]
        if not in_acc.any():
            continue
        count += int(good.sum())
        acc |= in_acc
        in_acc.flags.writeable = False
        parts.append(PairComponents(pair=i, states=in_acc, choices=choice_mask, inf=inf[i],
                                    count=int(good.sum())))
    acc.flags.writeable = False
    res = AcceptingComponents(states=acc, count=count, pairs=tuple(parts))
    try:
        _CACHE[mdp] = res
    except TypeError:
        pass
    return res
