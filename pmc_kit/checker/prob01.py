"""Qualitative precomputations of reachability: the states of probability 0 and 1.

Following [BK08, ch. 10.6] and Storm's naming, for the constrained until ``stay U target``:

* :func:`prob0a` - states with ``Pmax = 0`` (probability 0 for *all* schedulers);
* :func:`prob0e` - states with ``Pmin = 0`` (probability 0 for *some* scheduler);
* :func:`prob1e` - states with ``Pmax = 1`` (probability 1 for *some* scheduler);
* :func:`prob1a` - states with ``Pmin = 1`` (probability 1 for *all* schedulers).
"""

from __future__ import annotations

import numpy as np

from .search import exists_reach, forall_reach, remove_states
from .segments import as_mask, segment_any
from .structure import structure

__all__ = ["prob0a", "prob0e", "prob1e", "prob1a", "prob01_max", "prob01_min"]


def prob0a(model, target, stay=None) -> np.ndarray:
    """States with ``Pmax(stay U target) = 0`` (probability 0 under all schedulers)."""
    return ~exists_reach(model, target, stay)


def prob0e(model, target, stay=None) -> np.ndarray:
    """States with ``Pmin(stay U target) = 0`` (probability 0 under some scheduler)."""
    return ~forall_reach(model, target, stay)


def prob1e(model, target, stay=None, *, return_choices: bool = False, reach=None):
    """States with ``Pmax(stay U target) = 1`` (nested fixpoint of [BK08, Alg. 45]).

    The outer greatest fixpoint removes states that cannot reach the target
    with choices staying in the candidate set; between two searches the removal
    is propagated locally (choices entering removed states, states left without
    choices), which saves most outer rounds.

    With ``return_choices=True`` also returns ``int32[n]``: for each such
    non-target state a choice that stays in the set and moves closer to the
    target (a memoryless scheduler achieving probability 1); ``-1`` elsewhere.
    ``reach`` may pass the already computed complement of :func:`prob0a`.
    """
    S = structure(model)
    n = S.num_states
    target = as_mask(target, n, False)
    stay = as_mask(stay, n, True)
    u = exists_reach(S, target, stay) if reach is None else as_mask(reach, n, False)
    cand = u & ~target
    if not cand.any():
        return (target.copy(), np.full(n, -1, np.int32)) if return_choices else target.copy()
    alive = cand[S.choice_state]
    # only states with an edge leaving u can have choices that leave it
    sptr, sind = S.state_successors
    sus = np.flatnonzero(cand & segment_any(~u[sind], sptr))
    alive[S.choices_leaving(sus, u.astype(np.int8))] = False
    cnt = np.bincount(S.choice_state[alive], minlength=n).astype(np.int64)
    remove_states(S, alive, cnt, cand, np.flatnonzero(cand & (cnt == 0)))
    while True:
        res = exists_reach(S, target, cand, alive, return_choices=return_choices)
        r = res[0] if return_choices else res
        removed = cand & ~r
        if not removed.any():
            return res
        remove_states(S, alive, cnt, cand, np.flatnonzero(removed))


def prob1a(model, target, stay=None, *, pmin_zero=None) -> np.ndarray:
    """States with ``Pmin(stay U target) = 1`` (probability 1 under all schedulers).

    ``pmin_zero`` may pass the already computed :func:`prob0e` set.
    """
    S = structure(model)
    n = S.num_states
    target = as_mask(target, n, False)
    stay = as_mask(stay, n, True)
    bad = prob0e(S, target, stay) if pmin_zero is None else as_mask(pmin_zero, n, False)
    return ~exists_reach(S, bad, stay & ~target)


def prob01_max(model, target, stay=None) -> tuple[np.ndarray, np.ndarray]:
    """``(Pmax = 0, Pmax = 1)`` masks."""
    return prob0a(model, target, stay), prob1e(model, target, stay)


def prob01_min(model, target, stay=None) -> tuple[np.ndarray, np.ndarray]:
    """``(Pmin = 0, Pmin = 1)`` masks."""
    zero = prob0e(model, target, stay)
    return zero, prob1a(model, target, stay, pmin_zero=zero)
