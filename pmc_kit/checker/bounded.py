"""Step-bounded properties by bounded value iteration.

For a :class:`~pmc_kit.prism.steps.StepBounded` path ``[!] op[lo,hi]`` on state
formulas (``F<=k a``, ``a U[lo,hi] b``, ``G>=k a``, ...) the optimal probability
is computed backwards in time, step ``t`` being the state reached after ``t``
transitions.  Write ``W_t(s)`` for the optimal probability of meeting what is
left of the obligation from state ``s`` at step ``t``:

* *window* (steps ``lo..hi``): ``W_hi = [b]`` and
  ``W_t = 1`` on ``b`` states, ``opt_c sum_s' P(s,c,s') W_{t+1}(s')`` on ``a & !b``
  states, ``0`` elsewhere, for ``a U[lo,hi] b`` (``F``: ``a = true``); for
  ``G[lo,hi] a``: ``W_hi = [a]`` and ``W_t = [a] * opt P W_{t+1}``;
* *unbounded window* (``hi`` None): ``W_lo`` is the unbounded ``P(a U b)``
  (``P(G a) = 1 - P_opp(F !a)``), solved by the sound reachability solver of
  :mod:`.reach`, whose lower and upper bounds are carried through the remaining
  steps as two more columns (so the result keeps a guaranteed bound);
* *prefix* (steps ``0..lo-1``): ``W_t = [a] * opt P W_{t+1}`` for ``U`` (only
  ``opt P W_{t+1}`` for ``F`` and ``G``).

``opt`` is max or min over the choices (a DTMC has one).  A negated path is
``1 - P_opp``.  Each step is one sparse matrix-vector product on the choices of
the *relevant* states only (those that can still reach a positive value) and an
optimum per state (:mod:`.bounded_kernel`; a few microseconds per step on small
models).

Stopping early.  The step map ``W_{t+1} -> W_t`` of a phase is deterministic
(including its floating-point rounding), so once an iterate is bitwise equal to
the previous one, all further iterates of the phase are equal to it and the
phase ends there, the value being exact up to rounding; without a scheduler to
record, a repeated iterate of period ``p > 1`` (Brent's cycle detection, one
saved iterate) likewise skips all whole periods.  A monotone floating-point
sequence may creep for a very long time, though, so for large bounds two
certificates (:mod:`.bounded_stop`) end a phase with sound lower and upper bounds
within ``2 * precision`` of each other at every state: the gap between the
window's iterate and the unbounded value (the iterates of a window are monotone
and converge to it), and, for the homogeneous phases (``G`` windows, prefixes),
ratio bounds ``r_lo^R v <= T^R v <= r_hi^R v`` that hold for slowly mixing models
whose values after ``10^7`` steps are far from the limit.  The first check is
after 256 steps, later ones after every half as many more steps again (the
unbounded value is computed once, when at least as many steps remain as are
done); the value is then the midpoint
and ``bound`` half the gap, as for unbounded properties.  A prefix or window
that neither repeats nor meets a certificate (e.g. a model with parts that
converge at very different rates) iterates all its steps.

Schedulers.  An optimal scheduler depends on the step; it is recorded as per-state
switch points (:class:`~pmc_kit.checker.step_scheduler.StepScheduler`): the
decision at step ``t`` is an optimal choice for ``W_{t+1}`` (for the lower bound
when maximising, the upper one when minimising, once the values carry bounds),
the previous decision is kept whenever it is still optimal (bitwise), so
decisions change rarely.  After an early stop the remaining steps keep the last
computed decisions or, where the unbounded value is the bound, its optimal
stationary scheduler; either achieves the reported bound.
:func:`verify_step_scheduler` computes the value of any such scheduler by the same
backward iteration on the induced step-dependent chain.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from .bounded_phase import (Phase, Recorder, bounded_of, early_stop_for, operand_masks,
                            phases_of, run_phase, state_formula_mask, tail_values)
from .bounded_stop import EarlyStop, Rounding, U_DOUBLE, widen
from .bounded_kernel import gamma
from .structure import structure
from .options import DEFAULT_METHOD, DEFAULT_PRECISION, SOUND_METHODS
from .reach import reach_prob
from .step_scheduler import StepScheduler

__all__ = ["BoundedResult", "check_bounded", "verify_step_scheduler", "StepValue",
           "state_formula_mask"]


# ---------------------------------------------------------------- results
@dataclass(eq=False)
class BoundedResult:
    """The answer of :func:`check_bounded` (the fields the command line reads from a
    :class:`~pmc_kit.checker.ltl_check.CheckResult`, plus the per-state values).

    ``value``/``value_max``: min/max over the initial states; ``lower``/``upper``:
    bounds on ``value`` (equal to it when ``exact``: a bounded window iterated to
    its end or to a repeated iterate, exact up to rounding); ``bound``: half their
    gap; ``values``: ``float64[n]`` at every state at step 0; ``steps``: per phase,
    the steps computed and the steps asked for; ``stopped``: per phase that ended
    early with bounds, the certificate (``"vgap"`` or ``"ratio"``);
    ``scheduler``: a :class:`StepScheduler` or None.
    """

    value: float
    value_max: float
    initial_values: np.ndarray
    lower: float
    upper: float
    bound: float
    maximize: bool
    model: object
    values: np.ndarray
    exact: bool
    steps: dict
    scheduler: StepScheduler | None = None
    seconds: dict = field(default_factory=dict)
    stopped: dict = field(default_factory=dict)
    product = None  # no product automaton: the iteration runs on the model

    def sizes(self) -> dict:
        m = self.model
        return {"model": {"states": m.num_states, "choices": m.num_choices,
                          "transitions": m.num_transitions},
                "steps": dict(self.steps)}


def _finish(x: np.ndarray, rnd: Rounding, negated: bool, initial):
    """Per-state (values, lower, upper) at step 0 and the initial states' summary:
    bounds (three columns) are widened by the rounding of the steps after them."""
    x = np.clip(x, 0.0, 1.0)  # rounding may leave a probability a few ulps above 1
    vals = x[:, 0]
    if x.shape[1] > 1:
        g = Rounding.factor(rnd.total)
        lo_col = np.clip(x[:, 1] * widen(np.float64, g + U_DOUBLE, False), 0.0, 1.0)
        hi_col = np.clip(x[:, 2] * widen(np.float64, g / (1 - g) + U_DOUBLE, True), 0.0, 1.0)
    else:
        lo_col = hi_col = vals
    if negated:
        vals, lo_col, hi_col = 1.0 - vals, 1.0 - hi_col, 1.0 - lo_col
    init = np.asarray(initial, dtype=np.int64)
    iv = vals[init]
    i_min = int(np.argmin(iv))
    lower, upper = float(lo_col[init][i_min]), float(hi_col[init][i_min])
    return vals, iv, lower, upper


def check_bounded(model, prop, *, maximize: bool = True,
                  labels: Mapping[str, np.ndarray] | None = None, scheduler: bool = False,
                  method: str = DEFAULT_METHOD, precision: float = DEFAULT_PRECISION,
                  detect_cycles: bool = True, early_stop: bool = True) -> BoundedResult:
    """``Pmax``/``Pmin`` (DTMC: the probability) of a step-bounded path.

    ``prop`` is a :class:`~pmc_kit.prism.steps.StepBounded` or a
    :class:`~pmc_kit.prism.PropertySpec` with one (or with an unbounded ``F``, ``G``
    or ``U`` on state formulas, the window ``[0, inf)``); ``labels`` are masks of its
    propositions (from :func:`~pmc_kit.prism.property_labels`; the model's labels
    otherwise).  ``method``/``precision`` are those of the unbounded solver (used
    when the window is unbounded above, and for the early stop's unbounded value,
    with a sound method); ``precision`` is also the guaranteed absolute precision of
    an early stop (``early_stop=False``: iterate every step unless an iterate
    repeats).  ``scheduler=True`` records an optimal step-dependent scheduler (MDPs).
    """
    t_start = time.perf_counter()
    bp = bounded_of(prop)
    S = structure(model)
    n = S.num_states
    is_dtmc = model.kind == "dtmc"
    opt = bool(maximize) != bool(bp.negated) if not is_dtmc else True
    left, right = operand_masks(model, bp, labels)
    seconds: dict[str, float] = {}
    phases, top_one = phases_of(n, bp, left, right)
    record = scheduler and not is_dtmc
    tail_sched = None
    t0 = time.perf_counter()
    if bp.hi is None:
        x, tail_sched = tail_values(model, bp.op, left, right, opt, method, precision, record)
    else:
        x = top_one.astype(np.float64)[:, None]
    seconds["tail"] = time.perf_counter() - t0
    rec = Recorder(n, tail_sched) if record else None
    steps, stopped = {}, {}
    rnd = Rounding()
    t0 = time.perf_counter()
    for ph in phases:
        stop = (early_stop_for(ph, model, bp, left, right, opt, method, precision, record)
                if early_stop else None)
        rec_col = 0 if x.shape[1] == 1 else (1 if opt else 2)
        x, done, early = run_phase(S, x, ph, opt, rec, detect_cycles and rec is None, stop,
                                   rnd, rec_col)
        steps[ph.name] = [done, ph.steps]
        if early:
            stopped[ph.name] = stop.how
    seconds["iterate"] = time.perf_counter() - t0
    vals, iv, lower, upper = _finish(x, rnd, bp.negated, model.initial)
    sched = rec.scheduler(S, bp.horizon) if rec is not None else None
    if scheduler and is_dtmc:
        sched = StepScheduler.from_events(n, np.zeros(n, np.int64), np.arange(n),
                                          S.row_group_start[:-1], bp.horizon)
    seconds["total"] = time.perf_counter() - t_start
    return BoundedResult(value=float(iv.min()), value_max=float(iv.max()), initial_values=iv,
                         lower=lower, upper=upper, bound=max(0.0, (upper - lower) / 2),
                         maximize=bool(maximize) or is_dtmc, model=model, values=vals,
                         exact=x.shape[1] == 1, steps=steps, scheduler=sched,
                         seconds=seconds, stopped=stopped)


# ---------------------------------------------------------------- verification
@dataclass(frozen=True, eq=False)
class StepValue:
    """The value of a step-dependent scheduler: ``values`` at every state (step 0),
    ``value``/``value_max`` over the initial states; ``lower``/``upper``/``bound``
    as for :class:`BoundedResult` (``exact``: no early stop, exact up to rounding)."""

    value: float
    value_max: float
    initial_values: np.ndarray
    values: np.ndarray
    lower: float = 0.0
    upper: float = 0.0
    bound: float = 0.0
    exact: bool = True


#: a stretch of constant decisions at least this long runs with the early stop
LONG_STRETCH = 1024


def _induced_run(model, S, x: np.ndarray, ph: Phase, bottom: int, sched: StepScheduler,
                 switches: np.ndarray, stop_for, rnd: Rounding) -> np.ndarray:
    """Backward steps ``ph.top-1 .. bottom`` under ``sched`` (constant decisions
    between switch steps; a repeated iterate ends a stretch early, and so does a
    certificate on a long stretch, see :mod:`.bounded_stop`)."""
    from .dtmc import induced_dtmc
    win = ph.win[:, None]
    zero = (~ph.iterate & ~ph.win)[:, None]
    t = ph.top
    while t > bottom:
        # the decisions are constant on [start, t)
        k = int(np.searchsorted(switches, t - 1, side="right")) - 1
        start = max(bottom, int(switches[k]) if k >= 0 else 0)
        choices = sched.choices_at(t - 1)
        if stop_for is not None and t - start >= LONG_STRETCH:
            chain = induced_dtmc(model, choices)
            sub = Phase(ph.name, t, t - start, ph.iterate, ph.win)
            x, _, _ = run_phase(structure(chain), x, sub, True, None, True,
                                stop_for(sub, chain), rnd)
            t = start
            continue
        P = S.matrix[choices]
        gam = gamma(int(np.diff(P.indptr).max(initial=0)) + 1, U_DOUBLE)
        prev = None
        for _ in range(t - start):
            x = np.where(win, 1.0, np.where(zero, 0.0, P @ x))
            rnd.total += gam
            if prev is not None and np.array_equal(x, prev):
                break
            prev = x
        t = start
    return x


def verify_step_scheduler(model, prop, scheduler: StepScheduler, *,
                          labels: Mapping[str, np.ndarray] | None = None,
                          method: str = "linear",
                          precision: float = DEFAULT_PRECISION,
                          early_stop: bool = True) -> StepValue:
    """The probability that ``scheduler`` (step-dependent) satisfies the step-bounded
    ``prop`` (a StepBounded, or a PropertySpec with one) on ``model``.

    Backward iteration on the chain the scheduler induces, stretch by stretch
    between its switch steps; with a window unbounded above, the value from
    ``max(lo, last switch)`` on is that of the stationary chain (solved by
    ``method``: ``"linear"`` is an exact sparse solve up to rounding).  A stretch
    of at least :data:`LONG_STRETCH` constant steps may end early with sound bounds
    within ``2 * precision`` (``early_stop=False``: never); the value is then exact
    only within ``bound``.
    """
    bp = bounded_of(prop)
    scheduler.check(model)
    S = structure(model)
    n = S.num_states
    left, right = operand_masks(model, bp, labels)
    switches = scheduler.switch_steps()
    phases, top_one = phases_of(n, bp, left, right)
    rnd = Rounding()
    sound = method if method in SOUND_METHODS else DEFAULT_METHOD

    def stop_for(sub: Phase, chain) -> EarlyStop:
        if sub.name == "prefix":
            return EarlyStop("free", precision, structural=False)

        def tail(max_iterations: int):
            return tail_values(chain, bp.op, left, right, True, sound, precision / 4, False,
                               max_iterations)
        return EarlyStop("down" if bp.op == "G" else "up", precision, tail, structural=False,
                         ratio=bp.op == "G")

    use_stop = stop_for if early_stop else None
    if bp.hi is None:
        t_stat = max(bp.lo, int(switches[-1]))
        from .dtmc import induced_dtmc
        chain = induced_dtmc(model, scheduler.choices_at(t_stat))
        if bp.op == "G":
            r = reach_prob(chain, ~right, method=method, precision=precision, scheduler=False)
            x = 1.0 - r.values
        else:
            r = reach_prob(chain, right, left, method=method, precision=precision,
                           scheduler=False)
            x = r.values
        x = x[:, None]
        if t_stat > bp.lo:
            it, win = (right, np.zeros(n, bool)) if bp.op == "G" else (left & ~right, right)
            x = _induced_run(model, S, x, Phase("window", t_stat, t_stat - bp.lo, it, win),
                             bp.lo, scheduler, switches, use_stop, rnd)
        top = bp.lo
    else:
        x = top_one.astype(np.float64)[:, None]
        top = bp.hi
    for ph in phases:
        if ph.top != top:
            continue
        x = _induced_run(model, S, x, ph, ph.top - ph.steps, scheduler, switches, use_stop,
                         rnd)
        top = ph.top - ph.steps
    vals, iv, lower, upper = _finish(x, rnd, bp.negated, model.initial)
    return StepValue(value=float(iv.min()), value_max=float(iv.max()), initial_values=iv,
                     values=vals, lower=lower, upper=upper,
                     bound=max(0.0, (upper - lower) / 2), exact=x.shape[1] == 1)
