"""Quantitative reachability on sparse MDPs and DTMCs: ``Pmax`` / ``Pmin`` of ``stay U target``.

Methods
-------
``"interval"`` (default)
    Interval iteration (Haddad & Monmege 2014/2018; Baier et al., CAV 2017):
    after the qualitative precomputations (:mod:`.graph`), a lower bound
    (from 0) and an upper bound (from 1) are iterated together until they are
    ``2 * precision`` apart, so the returned midpoint is within ``precision``
    (absolute) of the true value.  For ``Pmax`` the maximal end components
    inside the undecided states are collapsed (each MEC keeps only the choices
    leaving it), which makes the fixpoint unique and the upper bound converge;
    for ``Pmin`` no collapsing is needed (an end component of undecided states
    would have ``Pmin = 0``).  The iteration runs on the quotient only (one
    value per undecided state or collapsed MEC, constant columns folded into
    a vector).  The bound holds in exact arithmetic; in floating point up to a
    few ulps.  If the bounds stop moving before meeting (precision below the
    floating-point resolution), ``max_iterations`` is exhausted or the gap shrinks
    so slowly that it would need more than ten times the iterations done so far
    (checked at iterations 256, 512, ...), the quotient is solved exactly instead
    (:mod:`.exact`: sparse LU for a DTMC, policy iteration with exact evaluations
    for an MDP), and the solution is checked against the bounds reached;
    ``fallback=False`` raises :class:`~pmc_kit.errors.LimitExceeded` instead.
``"optimistic"``
    Optimistic value iteration (Hartmanns & Kaminski, CAV 2020) on the same
    quotient: the lower bound is iterated alone, then an upper bound is guessed
    and *verified* to be a pre-fixpoint, and interval iteration finishes from
    there.  Same guarantee as ``"interval"``, usually about half the work.
``"topological"``
    Topological sound iteration (:mod:`.topo`) on the same quotient: its strongly
    connected components are solved level by level in reverse topological order,
    with the solved successors' lower and upper bounds as constants (trivial
    components exactly in one vectorised pass per level); large components by
    policy iteration with sparse LU solves whose values are then *verified* to be a
    lower and an upper bound (falling back to interval iteration from the verified
    bounds), small ones by interval iteration.  Same guarantee as ``"interval"``;
    much faster on large models with long paths (grid worlds), where value
    iteration needs thousands of sweeps.  A level whose interval iteration stalls or
    converges too slowly is solved exactly (:mod:`.exact`); with ``fallback=False``
    the whole quotient goes to ``"optimistic"`` instead.
``"policy"``
    Policy iteration with exact sparse LU solves (``scipy.sparse.linalg.spsolve``)
    starting from a proper policy (value-iteration warm start, repaired to be
    proper) and switching only on strict improvement.
``"linear"``
    For DTMCs (one choice per state): one sparse linear solve.

With ``scheduler=True`` (the default) the result carries an optimal memoryless
scheduler (one choice index per state) that makes progress: among the choices that
keep the optimal probability it minimises the expected number of steps until the
outcome is decided, that is until a target state or a state of value 0 is entered
(where the target is reached almost surely: the expected number of steps to the
target), so it never idles in an end component (:mod:`.schedulers`).  This costs a
stochastic shortest path solve on top of the probabilities; ``scheduler=False``
skips it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ..errors import ModelError
from .graph import (_mask, all_successors_in, choices_of_states, exists_reach,
                    prob0a, prob0e, prob1a, prob1e, structure)
from .iterate import interval_iteration, topological_iteration
from .policyiter import compact_matrix, group_offsets, policy_iteration
from .schedulers import reach_scheduler

__all__ = [
    "ReachResult",
    "state_set",
    "reach_prob",
    "pmax",
    "pmin",
    "bounded_reach",
    "expected_reward",
    "DEFAULT_PRECISION",
    "SOUND_METHODS",
]

DEFAULT_PRECISION = 1e-10
#: Methods returning sound bounds within ``precision``.
SOUND_METHODS = ("interval", "optimistic", "topological")
#: Error allowed for the values of the exact methods when extracting schedulers.
EXACT_SLACK = 1e-14


@dataclass(frozen=True, eq=False)
class ReachResult:
    """Values of a reachability (or reward) query for every state.

    Attributes
    ----------
    values : float64[n]
        The computed values (midpoint of ``lower`` and ``upper`` for interval
        iteration; ``inf`` for infinite expected rewards).
    lower, upper : float64[n]
        Sound bounds (interval iteration); equal to ``values`` for the exact methods.
    bound : float
        ``max(upper - lower) / 2``: the guaranteed absolute error of ``values``;
        ``nan`` for the exact methods (``policy``/``linear``, whose error is the
        floating-point error of the LU solve).
    iterations : int
        Iterations (interval iteration) or policy evaluations (policy iteration).
    scheduler : int32[n] or None
        An optimal memoryless scheduler: a choice index (into the model's
        choices, ``row_group_start[s] <= scheduler[s] < row_group_start[s+1]``)
        for every state.
    method : str
        The method that answered: the one asked for, or after a fallback the exact
        solver and why, e.g. ``"sparse LU (interval iteration stalled)"`` or
        ``"topological, policy iteration on 1 of 3 levels (interval iteration converged
        too slowly)"``.
    maximize : bool
    scheduler_seconds : float
        Time spent computing ``scheduler`` (included in the caller's total).
    fallback : str or None
        After a fallback, what answered and why, as a phrase (``"sparse LU after
        interval iteration stalled"``); ``None`` otherwise.
    """

    values: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    bound: float
    iterations: int
    scheduler: np.ndarray | None
    method: str
    maximize: bool = True
    scheduler_seconds: float = 0.0
    fallback: str | None = None

    def at(self, state: int) -> float:
        return float(self.values[state])


def state_set(model, spec, *, default: bool | None = None) -> np.ndarray:
    """A ``bool[n]`` mask from a mask, an index sequence, a label name or ``None``."""
    n = len(model.row_group_start) - 1
    if spec is None:
        if default is None:
            raise ValueError("a state set is required")
        return np.full(n, default, bool)
    if isinstance(spec, str):
        labels = getattr(model, "labels", {})
        if spec not in labels:
            known = ", ".join(sorted(labels)) or "none"
            raise ModelError(f"unknown label {spec!r} (known labels: {known})")
        return np.asarray(labels[spec], dtype=bool)
    return _mask(spec, n, False)


# --------------------------------------------------------------------------- helpers
def _check_method(S, method: str) -> None:
    if method not in SOUND_METHODS + ("policy", "linear"):
        raise ValueError(f"unknown method {method!r} (use 'interval', 'optimistic', "
                         f"'topological', 'policy' or 'linear')")
    if method == "linear" and S.c != S.n:
        raise ValueError("method 'linear' needs a DTMC (exactly one choice per state)")


# --------------------------------------------------------------------------- public API
def reach_prob(model, target, stay=None, *, maximize: bool = True, method: str = "interval",
               precision: float = DEFAULT_PRECISION, max_iterations: int = 1_000_000,
               scheduler: bool = True, collapse_mecs: bool = True,
               warm_start: int = 1000, fallback: bool = True) -> ReachResult:
    """``Pmax`` (``maximize=True``) or ``Pmin`` of ``stay U target`` for every state.

    Parameters
    ----------
    model : SparseMDP-like
        Anything with ``row_group_start``, ``row_start``, ``col``, ``prob``
        (and ``labels`` if label names are used).
    target, stay : bool[n] mask, index array or label name; ``stay=None`` means
        all states (plain eventually, ``F target``).
    method : ``"interval"`` | ``"optimistic"`` | ``"topological"`` | ``"policy"`` |
        ``"linear"`` (DTMCs only).  The first three return sound bounds within ``precision``.
    precision : float
        Absolute error bound guaranteed by the sound methods.
    max_iterations : int
        Iteration budget of the sound methods (and of policy iteration).
    fallback : bool
        When a sound method stalls in floating point, exhausts ``max_iterations`` or
        converges so slowly that it would need many times the iterations done so far
        (:class:`~pmc_kit.checker.exact.ConvergenceWatch`), answer by an exact solve
        instead (:func:`~pmc_kit.checker.exact.solve_quotient`: sparse LU for a DTMC,
        policy iteration with exact evaluations for an MDP), checked against the sound
        bounds reached so far.  ``"interval"`` and ``"optimistic"`` then return the exact
        values (``bound`` is ``nan``); ``"topological"`` solves only the levels concerned
        and keeps sound bounds.  :attr:`ReachResult.method` names the solver that
        answered.  ``False``: raise :class:`~pmc_kit.errors.LimitExceeded` instead.
    scheduler : bool
        Compute an optimal memoryless scheduler (lexicographically: the optimal
        probability, then the least expected number of steps until the target or a
        state of value 0 is entered; see :mod:`.schedulers`).
    collapse_mecs : bool
        Collapse MECs for ``Pmax`` (needed for the upper bound to converge when
        the model has end components; only switch off for testing).
    warm_start : int
        ``method="policy"``: at most this many value-iteration rounds to find a
        good starting policy (0: start from the attractor policy).
    """
    S = structure(model)
    _check_method(S, method)
    if not precision > 0:
        raise ValueError("precision must be positive")
    tgt = state_set(model, target)
    sty = state_set(model, stay, default=True)
    if maximize:
        zero = prob0a(S, tgt, sty)
        one = prob1e(S, tgt, sty, reach=~zero)
    else:
        zero = prob0e(S, tgt, sty)
        one = prob1a(S, tgt, sty, pmin_zero=zero)
    maybe = ~zero & ~one
    ms = np.flatnonzero(maybe)
    note = None
    # the exact fallback needs the quotient without end components
    fallback = fallback and (collapse_mecs or not maximize)
    if method == "topological" and (collapse_mecs or not maximize):
        lower, upper, iters, bound, note = topological_iteration(
            S, ms, one, maximize, precision, max_iterations, fallback)
        values = 0.5 * (lower + upper)
    elif method in SOUND_METHODS:
        lower, upper, iters, bound, note = interval_iteration(
            S, ms, one, maximize, collapse_mecs, precision, max_iterations,
            optimistic=method == "optimistic", fallback=fallback)
        values = 0.5 * (lower + upper)
    else:
        const = one.astype(np.float64)
        chs = choices_of_states(S, ms)
        if maximize:
            # proper initial policy: move towards the Pmax=1 states
            _, ch = exists_reach(S, one, maybe, return_choices=True)
            init = ch[ms]
            if np.any(init < 0):
                raise RuntimeError("internal error: an undecided state cannot reach Pmax=1 states")
        else:
            init = S.rg[ms]  # every policy is proper on the undecided states
        if ms.size:
            values, _, iters = policy_iteration(S, ms, chs, const, None, maximize, init,
                                                max_iterations, warm_iterations=warm_start)
        else:
            values, iters = const, 0
        lower = upper = values
        bound = math.nan
    values = np.where(one, 1.0, np.where(zero, 0.0, values))
    sched = None
    t_sched = 0.0
    if scheduler:
        t0 = time.perf_counter()
        if method in SOUND_METHODS and bound == bound:  # sound bounds (not an exact solve)
            sched = reach_scheduler(S, tgt, zero, one, lower, upper, maximize, stay=sty)
        else:
            sched = reach_scheduler(S, tgt, zero, one, values, values, maximize, stay=sty,
                                    slack=EXACT_SLACK)
        t_sched = time.perf_counter() - t0
    answered = method
    if note is not None:
        solver, cause = note
        answered = (f"{solver} ({cause})" if method != "topological" else
                    f"topological, {solver} ({cause})")
    return ReachResult(values=values, lower=lower, upper=upper, bound=bound, iterations=iters,
                       scheduler=sched, method=answered, maximize=maximize,
                       scheduler_seconds=t_sched,
                       fallback=None if note is None else f"{note[0]} after {note[1]}")


def pmax(model, target, stay=None, **kw) -> ReachResult:
    """``Pmax(stay U target)``; see :func:`reach_prob`."""
    return reach_prob(model, target, stay, maximize=True, **kw)


def pmin(model, target, stay=None, **kw) -> ReachResult:
    """``Pmin(stay U target)``; see :func:`reach_prob`."""
    return reach_prob(model, target, stay, maximize=False, **kw)


def bounded_reach(model, target, steps: int, stay=None, *, maximize: bool = True) -> np.ndarray:
    """Max/min probability of reaching ``target`` within ``steps`` steps (``stay U<=steps target``).

    Backward value iteration with ``steps`` vectorised matrix-vector products on
    the choices of the ``stay & ~target`` states.  For a DTMC ``maximize`` is irrelevant.
    """
    if steps < 0:
        raise ValueError("steps must be non-negative")
    S = structure(model)
    tgt = state_set(model, target)
    sty = state_set(model, stay, default=True)
    x = tgt.astype(np.float64)
    act = np.flatnonzero(sty & ~tgt)
    if act.size == 0 or steps == 0:
        return x
    chs = choices_of_states(S, act)
    pos = np.full(S.n, -1, np.int64)
    pos[act] = np.arange(len(act))
    B, b = compact_matrix(S.matrix, chs, pos, len(act), x)
    y = np.zeros(len(act))
    if len(chs) == len(act):
        for _ in range(steps):
            y = B @ y + b
    else:
        offs = group_offsets(S.choice_state[chs])
        red = np.maximum.reduceat if maximize else np.minimum.reduceat
        for _ in range(steps):
            y = red(B @ y + b, offs)
    x[act] = y
    return x


def expected_reward(model, target, state_reward=None, choice_reward=None, *,
                    maximize: bool = False, max_iterations: int = 100_000,
                    scheduler: bool = True, warm_start: int = 1000) -> ReachResult:
    """Min/max expected reward accumulated until reaching ``target`` (Storm's ``R=? [F target]``).

    ``state_reward`` (``float[n]``, earned when leaving a state) and
    ``choice_reward`` (``float[c]``) must be non-negative.  States from which the
    target is not reached almost surely under the optimising scheduler get
    ``inf`` (for ``Rmin``: ``Pmax < 1``; for ``Rmax``: ``Pmin < 1``), as in Storm.
    Solved by policy iteration with exact sparse solves, starting from a proper
    policy (which strict improvement keeps proper), so zero-reward end components
    are handled; the start is improved by up to ``warm_start`` rounds of value
    iteration (then repaired to be proper).  For a DTMC this is a single linear solve.
    """
    S = structure(model)
    tgt = state_set(model, target)
    r = np.zeros(S.c)
    if state_reward is not None:
        r += np.asarray(state_reward, dtype=np.float64)[S.choice_state]
    if choice_reward is not None:
        r += np.asarray(choice_reward, dtype=np.float64)
    if np.any(r < 0) or not np.all(np.isfinite(r)):
        raise ModelError("rewards must be finite and non-negative")
    if maximize:
        finite = prob1a(S, tgt)
        pchoices = None
    else:
        finite, pchoices = prob1e(S, tgt, return_choices=True)
    ms = np.flatnonzero(finite & ~tgt)
    allowed = all_successors_in(S, finite)
    chs = choices_of_states(S, ms)
    chs = chs[allowed[chs]]
    if maximize:
        init = chs[group_offsets(S.choice_state[chs])] if ms.size else np.zeros(0, np.int64)
    else:
        init = pchoices[ms]
    const = np.zeros(S.n)
    if ms.size:
        values, pol, iters = policy_iteration(S, ms, chs, const, r, maximize, init,
                                               max_iterations, warm_iterations=warm_start)
    else:
        values, pol, iters = const, np.zeros(0, np.int64), 0
    values = np.where(finite, values, np.inf)
    sched = None
    if scheduler:
        sched = S.rg[:-1].astype(np.int32)
        sched[ms] = pol
    return ReachResult(values=values, lower=values, upper=values, bound=math.nan,
                       iterations=iters, scheduler=sched, method="policy", maximize=maximize)
