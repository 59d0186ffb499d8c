"""Sound value iteration on the MEC quotient of the undecided states.

The engines behind :func:`~pmc_kit.checker.reach.reach_prob`'s sound methods:
:func:`quotient` builds the iteration system (one value per undecided state or, for
``Pmax``, per collapsed maximal end component), :func:`interval_iteration` runs interval
iteration (optionally optimistic, :func:`optimistic_phase`) on it and
:func:`topological_iteration` the topological solver of :mod:`.topo`.  Each returns
``(lower, upper, iterations, bound)`` over all states.
"""

from __future__ import annotations

import numpy as np

from ..errors import LimitExceeded
from .graph import choices_of_states
from .mec import mec_decomposition
from .policyiter import compact_matrix, group_offsets
from .topo import topological_bounds

__all__ = ["quotient", "topological_iteration", "interval_iteration", "optimistic_phase"]


def quotient(S, ms: np.ndarray, one: np.ndarray, maximize: bool, collapse: bool):
    """The iteration system on the undecided states ``ms`` (MECs collapsed for ``Pmax``).

    Returns ``(group, B, b, offs, num_groups)``: ``group[s]`` is the quotient state of
    ``s`` (``-1`` outside ``ms``), ``B`` (``rows x num_groups``) and ``b`` the choices
    kept (sorted by group, group ``g`` owning rows ``offs[g]:offs[g+1]``) with the
    constant columns folded into ``b``.
    """
    n = S.n
    chs = choices_of_states(S, ms)
    cst = S.choice_state[chs]
    group = np.full(n, -1, np.int64)
    dec = None
    if maximize and collapse and S.c != S.n:  # a DTMC has no end component among them
        maybe = np.zeros(n, bool)
        maybe[ms] = True
        dec = mec_decomposition(S, state_mask=maybe)
    if dec is not None and dec.num_mecs:
        # quotient: a MEC is one state whose choices are those leaving it
        k = dec.num_mecs
        in_mec = dec.mec_of_state[ms] >= 0
        group[ms[in_mec]] = dec.mec_of_state[ms[in_mec]]
        group[ms[~in_mec]] = k + np.arange(int((~in_mec).sum()))
        keep = ~dec.choice_mask[chs]
        chs, cst = chs[keep], cst[keep]
        gch = group[cst]
        order = np.argsort(gch, kind="stable")
        chs, gch = chs[order], gch[order]
        num_groups = k + int((~in_mec).sum())
    else:
        group[ms] = np.arange(len(ms))
        gch = group[cst]
        num_groups = len(ms)
    offs = group_offsets(gch)
    if len(offs) != num_groups:
        raise RuntimeError("internal error: an end component without leaving choice "
                           "among the undecided states")
    B, b = compact_matrix(S.matrix, chs, group, num_groups, one.astype(np.float64))
    return group, B, b, offs, num_groups


def topological_iteration(S, ms: np.ndarray, one: np.ndarray, maximize: bool,
                           precision: float, max_iterations: int):
    """Topological sound iteration (:mod:`.topo`); returns ``(lower, upper, iters, bound)``."""
    lower = np.zeros(S.n)
    lower[one] = 1.0
    upper = lower.copy()
    if ms.size == 0:
        return lower, upper, 0, 0.0
    group, B, b, offs, _ = quotient(S, ms, one, maximize, True)
    try:
        lo, up, it, bound = topological_bounds(B, b, offs, maximize, precision, max_iterations)
    except LimitExceeded:
        # a level stalled in floating point below its (tighter) share of the precision:
        # plain optimistic interval iteration on the whole quotient decides
        return interval_iteration(S, ms, one, maximize, True, precision, max_iterations,
                                   optimistic=True)
    gs = group[ms]
    lower[ms] = lo[gs]
    upper[ms] = up[gs]
    return lower, upper, it, bound


def interval_iteration(S, ms: np.ndarray, one: np.ndarray, maximize: bool, collapse: bool,
                        precision: float, max_iterations: int, optimistic: bool = False):
    """Interval iteration on the undecided states ``ms``; returns ``(lower, upper, iters, bound)``."""
    n = S.n
    lower = np.zeros(n)
    lower[one] = 1.0
    upper = lower.copy()
    if ms.size == 0:
        return lower, upper, 0, 0.0
    group, B, b, offs, num_groups = quotient(S, ms, one, maximize, collapse)
    single = B.shape[0] == num_groups
    red = np.maximum.reduceat if maximize else np.minimum.reduceat

    def bellman(x):
        q = B @ x
        q += b
        return q if single else red(q, offs)

    lo = np.zeros(num_groups)
    up = np.ones(num_groups)
    it = 0
    if optimistic:
        lo, up, it = optimistic_phase(bellman, lo, precision, max_iterations)
    gap = 1.0
    while it < max_iterations:
        it += 1
        ql = bellman(lo)
        qu = bellman(up)
        if not (np.any(ql > lo) or np.any(qu < up)):
            gap = float(np.max(up - lo))
            if gap > 2 * precision:  # a fixpoint in floating point: it would never move again
                why = (f"precision {precision:g} is below the floating-point resolution"
                       if collapse or not maximize else
                       "the upper bound is stuck in an end component (collapse_mecs=False)")
                raise LimitExceeded(f"interval iteration stalled after {it} iterations at "
                                    f"bound {gap / 2:.3g}: {why}")
        np.maximum(ql, lo, out=lo)  # monotone in exact arithmetic; keeps bounds sound
        np.minimum(qu, up, out=up)
        gap = float(np.max(up - lo))
        if gap <= 2 * precision:
            gs = group[ms]
            lower[ms] = lo[gs]
            upper[ms] = up[gs]
            return lower, upper, it, gap / 2
    raise LimitExceeded(
        f"interval iteration did not reach precision {precision:g} within {max_iterations} "
        f"iterations (achieved bound {gap / 2:.3g}); raise max_iterations or precision")


def optimistic_phase(bellman, lo, precision, max_iterations):
    """Optimistic value iteration (Hartmanns & Kaminski, CAV 2020) to find an upper bound.

    Iterates the lower bound alone until it changes by at most ``delta``, then
    guesses ``up = lo + precision`` and iterates the guess: as soon as
    ``bellman(up) <= up`` everywhere, ``up`` is a pre-fixpoint and hence (the
    fixpoint on the quotient being unique) a sound upper bound.  If the guess
    falls below the lower bound or does not verify within a budget, ``delta`` is
    halved and the lower iteration resumes.  Returns ``(lo, up, iterations)``;
    ``up`` is all ones if no guess could be verified (plain interval iteration
    then takes over).
    """
    it = 0
    delta = precision
    while it < max_iterations and delta > 1e-300:
        while it < max_iterations:
            it += 1
            nl = bellman(lo)
            np.maximum(nl, lo, out=nl)
            diff = float(np.max(nl - lo))
            lo = nl
            if diff <= delta:
                break
        up = np.minimum(lo + precision, 1.0)
        for _ in range(max(16, it // 10)):
            if it >= max_iterations:
                break
            it += 1
            nl = bellman(lo)
            np.maximum(nl, lo, out=lo)
            nu = bellman(up)
            if np.all(nu <= up):
                return lo, np.minimum(nu, 1.0), it
            if np.any(nu < lo):
                break
            up = nu
        delta /= 2
    return lo, np.ones_like(lo), it
