"""Sound value iteration on the MEC quotient of the undecided states.

The engines behind :func:`~pmc_kit.checker.reach.reach_prob`'s sound methods:
:func:`.quotient.quotient` builds the iteration system (one value per undecided state or,
for ``Pmax``, per collapsed maximal end component), :func:`interval_iteration` runs interval
iteration (optionally optimistic, :func:`optimistic_phase`) on it and
:func:`topological_iteration` the topological solver of :mod:`.topo`.  Each returns
``(lower, upper, iterations, bound, note)`` over all states; with ``fallback`` an
iteration that stalls or converges too slowly is replaced by an exact solve
(:mod:`.exact`), which ``note`` reports as ``(solver, reason)``.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import LimitExceeded
from .exact import ConvergenceWatch, solve_quotient
from .options import SolverOptions
from .quotient import quotient
from .topo import topological_bounds

__all__ = ["topological_iteration", "interval_iteration", "optimistic_phase"]


def topological_iteration(S, ms: np.ndarray, one: np.ndarray, maximize: bool,
                          options: SolverOptions, fallback: bool = False):
    """Topological sound iteration (:mod:`.topo`); returns ``(lower, upper, iters, bound,
    note)``.  With ``fallback`` a level whose iteration stalls or converges too slowly is
    solved exactly (:func:`.exact.solve_quotient`); ``note`` then says so (else ``None``)."""
    lower = np.zeros(S.num_states)
    lower[one] = 1.0
    upper = lower.copy()
    if ms.size == 0:
        return lower, upper, 0, 0.0, None
    group, B, b, offs, _ = quotient(S, ms, one, maximize, True)
    st: dict = {}
    try:
        lo, up, it, bound = topological_bounds(B, b, offs, maximize, options, stats=st,
                                               exact=fallback)
    except LimitExceeded:
        # a level stalled in floating point below its (tighter) share of the precision:
        # plain optimistic interval iteration on the whole quotient decides
        return interval_iteration(S, ms, one, maximize, options, collapse=True,
                                  optimistic=True)
    note = None
    if st.get("exact"):
        n, J = st["exact"], st["levels"]
        where = "the quotient" if J == 1 else f"{n} of {J} levels"
        note = (f"{st['exact_solver']} on {where}", st["exact_cause"])
    gs = group[ms]
    lower[ms] = lo[gs]
    upper[ms] = up[gs]
    return lower, upper, it, bound, note


def interval_iteration(S, ms: np.ndarray, one: np.ndarray, maximize: bool,
                       options: SolverOptions, *, collapse: bool, optimistic: bool = False,
                       fallback: bool = False):
    """Interval iteration on the undecided states ``ms``; returns ``(lower, upper, iters,
    bound, note)``.

    When the bounds stall, ``max_iterations`` is exhausted or (``fallback``) the gap
    shrinks too slowly to reach ``2 * precision`` soon (:class:`.exact.ConvergenceWatch`),
    raises :class:`LimitExceeded`, or with ``fallback`` solves the quotient exactly
    (:func:`.exact.solve_quotient`, checked against the bounds reached): then
    ``lower == upper`` is that solution, ``bound`` is ``nan`` and ``note`` is ``(solver,
    reason)``; otherwise ``note`` is ``None``.  ``options`` gives ``precision`` and
    ``max_iterations``; ``collapse``: collapse the MECs for ``Pmax``.
    """
    precision, max_iterations = options.precision, options.max_iterations
    n = S.num_states
    lower = np.zeros(n)
    lower[one] = 1.0
    upper = lower.copy()
    if ms.size == 0:
        return lower, upper, 0, 0.0, None
    group, B, b, offs, num_groups = quotient(S, ms, one, maximize, collapse)
    single = B.shape[0] == num_groups
    red = np.maximum.reduceat if maximize else np.minimum.reduceat
    name = "optimistic value iteration" if optimistic else "interval iteration"

    def bellman(x):
        q = B @ x
        q += b
        return q if single else red(q, offs)

    def exact(lo, up, cause):
        x, solver, _ = solve_quotient(B, b, offs, maximize, lo, up)
        gs = group[ms]
        lower[ms] = upper[ms] = x[gs]
        return lower, upper.copy(), it, math.nan, (solver, f"{name} {cause}")

    lo = np.zeros(num_groups)
    up = np.ones(num_groups)
    it = 0
    if optimistic:
        lo, up, it, slow = optimistic_phase(bellman, lo, precision, max_iterations,
                                            watch=fallback)
        if slow:
            return exact(lo, up, "converged too slowly")
    watch = ConvergenceWatch(2 * precision) if fallback else None
    start = it
    gap = 1.0
    while it < max_iterations:
        it += 1
        ql = bellman(lo)
        qu = bellman(up)
        if not (np.any(ql > lo) or np.any(qu < up)):
            gap = float(np.max(up - lo))
            if gap > 2 * precision:  # a fixpoint in floating point: it would never move again
                if fallback:
                    return exact(lo, up, "stalled")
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
            return lower, upper, it, gap / 2, None
        if watch is not None and watch.too_slow(it - start, gap):
            return exact(lo, up, "converged too slowly")
    if fallback:
        return exact(lo, up, "reached max_iterations")
    raise LimitExceeded(
        f"interval iteration did not reach precision {precision:g} within {max_iterations} "
        f"iterations (achieved bound {gap / 2:.3g}); raise max_iterations or precision")


def optimistic_phase(bellman, lo, precision, max_iterations, watch: bool = False):
    """Optimistic value iteration (Hartmanns & Kaminski, CAV 2020) to find an upper bound.

    Iterates the lower bound alone until it changes by at most ``delta``, then
    guesses ``up = lo + precision`` and iterates the guess: as soon as
    ``bellman(up) <= up`` everywhere, ``up`` is a pre-fixpoint and hence (the
    fixpoint on the quotient being unique) a sound upper bound.  If the guess
    falls below the lower bound or does not verify within a budget, ``delta`` is
    halved and the lower iteration resumes.  Returns ``(lo, up, iterations, slow)``;
    ``up`` is all ones if no guess could be verified (plain interval iteration
    then takes over); ``slow`` (only with ``watch``) says that the lower bound's steps
    shrink too slowly to reach ``delta`` soon (:class:`.exact.ConvergenceWatch`).
    """
    it = 0
    delta = precision
    while it < max_iterations and delta > 1e-300:
        rate = ConvergenceWatch(delta) if watch else None
        start = it
        while it < max_iterations:
            it += 1
            nl = bellman(lo)
            np.maximum(nl, lo, out=nl)
            diff = float(np.max(nl - lo))
            lo = nl
            if diff <= delta:
                break
            if rate is not None and rate.too_slow(it - start, diff):
                return lo, np.ones_like(lo), it, True
        up = np.minimum(lo + precision, 1.0)
        for _ in range(max(16, it // 10)):
            if it >= max_iterations:
                break
            it += 1
            nl = bellman(lo)
            np.maximum(nl, lo, out=lo)
            nu = bellman(up)
            if np.all(nu <= up):
                return lo, np.minimum(nu, 1.0), it, False
            if np.any(nu < lo):
                break
            up = nu
        delta /= 2
    return lo, np.ones_like(lo), it, False
