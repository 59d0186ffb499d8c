"""DTMCs: induced chains of memoryless schedulers, their reachability and rewards.

A DTMC is a :class:`~pmc_kit.explicit.SparseMDP` with one choice per state, so
:func:`~pmc_kit.checker.reach.reach_prob`, :func:`~pmc_kit.checker.reach.bounded_reach`
and :func:`~pmc_kit.checker.reach.expected_reward` apply directly; this module
adds the scheduler-induced chain and convenience wrappers.
"""

from __future__ import annotations

import numpy as np

from ..errors import ModelError
from ..explicit.mdp import SparseMDP
from .scc import bottom_sccs
from .structure import concat_ranges, structure
from .reach import ReachResult, bounded_reach, expected_reward, reach_prob

__all__ = ["induced_dtmc", "dtmc_reach", "scheduler_reach", "scheduler_bounded_reach",
           "scheduler_reward", "bsccs"]


def _check_scheduler(S, scheduler) -> np.ndarray:
    sched = np.asarray(scheduler, dtype=np.int64)
    if sched.shape != (S.num_states,):
        raise ModelError(f"a scheduler needs one choice per state ({S.num_states}), got shape {sched.shape}")
    bad = (sched < S.row_group_start[:-1]) | (sched >= S.row_group_start[1:])
    if bad.any():
        s = int(np.argmax(bad))
        raise ModelError(f"scheduler picks choice {int(sched[s])} in state {s}, which has choices "
                         f"{int(S.row_group_start[s])}..{int(S.row_group_start[s + 1]) - 1}")
    return sched


def induced_dtmc(model, scheduler) -> SparseMDP:
    """The DTMC induced by a memoryless scheduler (``scheduler[s]`` = choice index of ``s``).

    Labels, initial states, valuations and the chosen actions are kept.
    """
    S = structure(model)
    sched = _check_scheduler(S, scheduler)
    lo, hi = S.row_start[sched], S.row_start[sched + 1]
    entries = concat_ranges(lo, hi)
    row_start = np.zeros(S.num_states + 1, np.int64)
    np.cumsum(hi - lo, out=row_start[1:])
    ca = getattr(model, "choice_action", None)
    names = getattr(model, "action_names", ("",))
    return SparseMDP(
        row_group_start=np.arange(S.num_states + 1, dtype=np.int64),
        row_start=row_start,
        col=S.col[entries],
        prob=S.prob[entries],
        choice_action=(np.asarray(ca)[sched] if ca is not None else np.zeros(S.num_states, np.int32)),
        action_names=names if ca is not None else ("",),
        labels=dict(getattr(model, "labels", {})),
        initial=getattr(model, "initial", np.zeros(1, np.int32)),
        kind="dtmc",
        variables=getattr(model, "variables", ()),
        valuations=getattr(model, "valuations", None),
        validate=False,
    )


def dtmc_reach(dtmc, target, stay=None, *, method: str = "linear", **kw) -> ReachResult:
    """``P(stay U target)`` in a DTMC (``method="linear"``: one sparse solve, or ``"interval"``)."""
    return reach_prob(dtmc, target, stay, maximize=True, method=method, **kw)


def scheduler_reach(model, scheduler, target, stay=None, *, method: str = "linear",
                    **kw) -> ReachResult:
    """``P(stay U target)`` under a memoryless scheduler (via its induced DTMC)."""
    return dtmc_reach(induced_dtmc(model, scheduler), target, stay, method=method, **kw)


def scheduler_bounded_reach(model, scheduler, target, steps: int, stay=None) -> np.ndarray:
    """``P(stay U<=steps target)`` under a memoryless scheduler."""
    return bounded_reach(induced_dtmc(model, scheduler), target, steps, stay)


def scheduler_reward(model, scheduler, target, state_reward=None, choice_reward=None) -> ReachResult:
    """Expected reward until ``target`` under a memoryless scheduler (``inf`` if not reached a.s.)."""
    S = structure(model)
    sched = _check_scheduler(S, scheduler)
    cr = None if choice_reward is None else np.asarray(choice_reward, dtype=np.float64)[sched]
    return expected_reward(induced_dtmc(model, sched), target, state_reward, cr)


def bsccs(dtmc) -> tuple[int, np.ndarray]:
    """Bottom SCCs of a DTMC (or of the graph of all choices of an MDP): ``(k, label int32[n])``."""
    return bottom_sccs(dtmc)
