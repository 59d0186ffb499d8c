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
the *relevant* states only (those that can still reach a positive value), and
a maximum/minimum per row group (``numpy.maximum.reduceat``).

Early stop.  The step map ``W_{t+1} -> W_t`` of a phase is deterministic
(including its floating-point rounding), so once an iterate is bitwise equal to
the previous one, all further iterates of the phase are equal to it and the
phase ends there; without a scheduler to record, a repeated iterate of period
``p > 1`` (Brent's cycle detection, one saved iterate) likewise skips all whole
periods.  In the window the iterates are monotone (non-decreasing for ``F``/``U``,
non-increasing for ``G``, also in floating point, where rounding is monotone), so
they always settle; a bound of ``10^7`` on a model that mixes costs only the
steps until then.  The values are exact up to floating-point rounding for a
bounded window; with an unbounded window they carry the solver's bound.

Schedulers.  An optimal scheduler depends on the step; it is recorded as per-state
switch points (:class:`~pmc_kit.checker.step_scheduler.StepScheduler`): the
decision at step ``t`` is an optimal choice for ``W_{t+1}``, the previous
decision is kept whenever it is still optimal (bitwise), so decisions change
rarely.  :func:`verify_step_scheduler` computes the value of any such scheduler
by the same backward iteration on the induced step-dependent chain.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from ..errors import ModelError
from .graph import choices_of_states, exists_reach, structure
from .reach import DEFAULT_PRECISION, reach_prob
from .step_scheduler import StepScheduler

__all__ = ["BoundedResult", "check_bounded", "verify_step_scheduler", "StepValue",
           "state_formula_mask"]

_BIG = np.iinfo(np.int64).max


def state_formula_mask(formula, masks: Mapping[str, np.ndarray], n: int) -> np.ndarray:
    """``bool[n]``: where a temporal-free formula holds, from proposition masks."""
    return _eval_node(formula, {}, masks, n)


def _eval_node(f, out: dict, masks, n: int) -> np.ndarray:
    if f in out:
        return out[f]
    stack = [(f, False)]
    while stack:
        g, ready = stack.pop()
        if g in out:
            continue
        if not ready:
            stack.append((g, True))
            stack += [(c, False) for c in g.children if c not in out]
            continue
        ch = [out[c] for c in g.children]
        op = g.op
        if op == "tt":
            v = np.ones(n, bool)
        elif op == "ff":
            v = np.zeros(n, bool)
        elif op == "ap":
            if g.name not in masks:
                known = ", ".join(repr(k) for k in sorted(masks)) or "none"
                raise ModelError(f"unknown label {g.name!r} in the property; the model has "
                                 f"the labels {known}")
            v = np.asarray(masks[g.name], dtype=bool)
            if v.shape != (n,):
                raise ModelError(f"label {g.name!r}: mask has shape {v.shape}, expected ({n},)")
        elif op == "!":
            v = ~ch[0]
        elif op == "&":
            v = np.logical_and.reduce(ch)
        elif op == "|":
            v = np.logical_or.reduce(ch)
        elif op == "xor":
            v = ch[0] ^ ch[1]
        elif op == "->":
            v = ~ch[0] | ch[1]
        elif op == "<->":
            v = ch[0] == ch[1]
        else:
            raise ValueError(f"not a state formula: temporal operator {op}")
        out[g] = v
    return out[f]


# ---------------------------------------------------------------- results
@dataclass(eq=False)
class BoundedResult:
    """The answer of :func:`check_bounded` (the fields the command line reads from a
    :class:`~pmc_kit.checker.ltl.CheckResult`, plus the per-state values).

    ``value``/``value_max``: min/max over the initial states; ``lower``/``upper``:
    bounds on ``value`` (equal to it for a bounded window: exact up to rounding);
    ``bound``: half their gap; ``values``: ``float64[n]`` at every state at step 0;
    ``steps``: per phase, the steps computed (after the early stop) and the steps
    asked for; ``scheduler``: a :class:`StepScheduler` or None.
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
    product = None  # no product automaton: the iteration runs on the model

    def sizes(self) -> dict:
        m = self.model
        return {"model": {"states": m.num_states, "choices": m.num_choices,
                          "transitions": m.num_transitions},
                "steps": dict(self.steps)}


@dataclass(frozen=True)
class _Phase:
    name: str
    top: int             # the step of the vector the phase starts from
    steps: int           # how many steps back it goes
    iterate: np.ndarray  # states whose value is opt P x
    win: np.ndarray      # states whose value is 1


class _Recorder:
    """Switch points of the decisions, recorded while iterating backwards."""

    def __init__(self, n: int, start: np.ndarray | None):
        self.cur = np.full(n, -1, np.int64) if start is None else np.asarray(start, np.int64)
        self.t: list[np.ndarray] = []
        self.s: list[np.ndarray] = []
        self.c: list[np.ndarray] = []

    def update(self, t: int, states: np.ndarray, new: np.ndarray) -> None:
        """The decisions of ``states`` at step ``t`` are ``new``."""
        old = self.cur[states]
        ch = (old != new) & (old >= 0)
        if ch.any():
            self.t.append(np.full(int(ch.sum()), t + 1, np.int64))
            self.s.append(states[ch].astype(np.int64))
            self.c.append(old[ch])
        self.cur[states] = new

    def scheduler(self, S, bound: int) -> StepScheduler:
        cur = self.cur.copy()
        unset = cur < 0
        cur[unset] = S.rg[:-1][unset]
        n = S.n
        ts = self.t + [np.zeros(n, np.int64)]
        ss = self.s + [np.arange(n, dtype=np.int64)]
        cs = self.c + [cur]
        return StepScheduler.from_events(n, np.concatenate(ts), np.concatenate(ss),
                                         np.concatenate(cs), bound)


def _run_phase(S, x: np.ndarray, ph: _Phase, maximize: bool, rec: _Recorder | None,
               cycles: bool) -> tuple[np.ndarray, int]:
    """``ph.steps`` backward steps from ``x`` (``float64[n, k]``, the values at step
    ``ph.top``); returns the values at step ``ph.top - ph.steps`` and the number of
    steps computed."""
    if ph.steps == 0:
        return x, 0
    positive = ph.win | np.any(x > 0, axis=1)
    act = np.flatnonzero(exists_reach(S, positive, ph.iterate) & ph.iterate & ~ph.win)
    fixed = np.zeros_like(x)
    fixed[ph.win] = 1.0
    if act.size == 0:
        return fixed, 1
    chs = choices_of_states(S, act)
    M = S.matrix[chs]
    counts = (S.rg[act + 1] - S.rg[act]).astype(np.int64)
    offs = np.zeros(len(act), np.int64)
    np.cumsum(counts[:-1], out=offs[1:])
    several = len(chs) > len(act)
    red = np.maximum.reduceat if maximize else np.minimum.reduceat
    ar = np.arange(len(chs), dtype=np.int64)
    one_col = x.shape[1] == 1
    B = M[:, act]
    b = M @ fixed  # the contribution of the fixed (win) states
    if one_col:
        b = b[:, 0]
        y = x[act, 0]
        q = M @ x[:, 0]   # the first step reads the whole vector of step ph.top
    else:
        y = x[act]
        q = M @ x
    done = 0
    saved, saved_at, power = None, 0, 1
    t = ph.top - 1
    remaining = ph.steps
    while True:
        y_new = red(q, offs, axis=0) if several else q
        if rec is not None:
            _record(rec, S, t, act, chs, offs, counts, ar, q, y_new, several, one_col)
        done += 1
        remaining -= 1
        if remaining == 0:
            y = y_new
            break
        if done > 1 and y_new.tobytes() == y.tobytes():
            break  # bitwise a fixed point: every later iterate is the same
        if cycles:  # iterates from the first on (where the other states are fixed)
            if saved is not None and y_new.tobytes() == saved:
                remaining %= done - saved_at  # a period: skip all whole periods
                cycles = False
                if remaining == 0:
                    y = y_new
                    break
            elif done == power:
                saved, saved_at, power = y_new.tobytes(), done, 2 * power
        y = y_new
        t -= 1
        q = B @ y
        q += b
    if one_col:
        y = y[:, None]
    out = fixed
    out[act] = y
    return out, done


def _record(rec, S, t, act, chs, offs, counts, ar, q, y_new, several, one_col) -> None:
    """Record the decisions at step ``t``: the previous choice while it is still
    optimal (bitwise), else the first optimal choice."""
    if not several:
        rec.update(t, act, chs)
        return
    best = y_new if one_col else y_new[:, 0]
    q0 = q if one_col else q[:, 0]
    cur = rec.cur[act]
    loc = np.where(cur >= 0, offs + (cur - S.rg[act]), 0)
    keep = (cur >= 0) & (q0[loc] == best)
    if keep.all():
        return
    first = np.minimum.reduceat(np.where(q0 == np.repeat(best, counts), ar, _BIG), offs)
    rec.update(t, act, chs[np.where(keep, loc, first)])


def _tail(model, op, left, right, maximize, method, precision, scheduler):
    """Per-state (value, lower, upper) of the unbounded ``left U right`` (``G right``)."""
    if model.kind == "dtmc" and method == "policy":
        method = "linear"
    if op == "G":
        r = reach_prob(model, ~right, maximize=not maximize, method=method,
                       precision=precision, scheduler=scheduler)
        cols = np.stack([1.0 - r.values, 1.0 - r.upper, 1.0 - r.lower], axis=1)
    else:
        r = reach_prob(model, right, left, maximize=maximize, method=method,
                       precision=precision, scheduler=scheduler)
        cols = np.stack([r.values, r.lower, r.upper], axis=1)
    return np.clip(cols, 0.0, 1.0), r.scheduler


def _phases(n: int, bp, left: np.ndarray, right: np.ndarray) -> tuple[list[_Phase], np.ndarray]:
    """The phases of ``bp`` (window, prefix) and the states that are 1 at its top."""
    none = np.zeros(n, bool)
    if bp.op == "G":
        win, it = none, right
    else:
        win, it = right, left & ~right
    pre = left if bp.op == "U" else np.ones(n, bool)
    out = []
    if bp.hi is not None:
        out.append(_Phase("window", bp.hi, bp.hi - bp.lo, it, win))
    out.append(_Phase("prefix", bp.lo, bp.lo, pre, none))
    return out, right


def _masks(model, bp, labels):
    known = dict(model.labels)
    if labels:
        known.update(labels)
    n = model.num_states
    return state_formula_mask(bp.left, known, n), state_formula_mask(bp.right, known, n)


def _bounded_of(prop):
    bp = getattr(prop, "bounded", prop)
    if bp is None or not hasattr(bp, "lo"):
        raise ModelError("not a step-bounded property (a single bounded F, G or U on state "
                         "formulas)")
    return bp


def check_bounded(model, prop, *, maximize: bool = True,
                  labels: Mapping[str, np.ndarray] | None = None, scheduler: bool = False,
                  method: str = "topological", precision: float = DEFAULT_PRECISION,
                  detect_cycles: bool = True) -> BoundedResult:
    """``Pmax``/``Pmin`` (DTMC: the probability) of a step-bounded path.

    ``prop`` is a :class:`~pmc_kit.prism.steps.StepBounded` or a
    :class:`~pmc_kit.prism.PropertySpec` with one; ``labels`` are masks of its
    propositions (from :func:`~pmc_kit.prism.property_labels`; the model's labels
    otherwise).  ``method``/``precision`` are those of the unbounded solver (used
    only when the window is unbounded above).  ``scheduler=True`` records an
    optimal step-dependent scheduler (MDPs).
    """
    t_start = time.perf_counter()
    bp = _bounded_of(prop)
    S = structure(model)
    n = S.n
    is_dtmc = model.kind == "dtmc"
    opt = bool(maximize) != bool(bp.negated) if not is_dtmc else True
    left, right = _masks(model, bp, labels)
    seconds: dict[str, float] = {}
    phases, top_one = _phases(n, bp, left, right)
    record = scheduler and not is_dtmc
    tail_sched = None
    t0 = time.perf_counter()
    if bp.hi is None:
        x, tail_sched = _tail(model, bp.op, left, right, opt, method, precision, record)
    else:
        x = top_one.astype(np.float64)[:, None]
    seconds["tail"] = time.perf_counter() - t0
    rec = _Recorder(n, tail_sched) if record else None
    steps = {}
    t0 = time.perf_counter()
    for ph in phases:
        x, done = _run_phase(S, x, ph, opt, rec, detect_cycles and rec is None)
        steps[ph.name] = [done, ph.steps]
    seconds["iterate"] = time.perf_counter() - t0
    x = np.clip(x, 0.0, 1.0)  # rounding may leave a probability a few ulps above 1
    vals = x[:, 0]
    lo_col = x[:, 1] if x.shape[1] > 1 else vals
    hi_col = x[:, 2] if x.shape[1] > 1 else vals
    if bp.negated:
        vals, lo_col, hi_col = 1.0 - vals, 1.0 - hi_col, 1.0 - lo_col
    init = np.asarray(model.initial, dtype=np.int64)
    iv = vals[init]
    i_min = int(np.argmin(iv))
    lower, upper = float(lo_col[init][i_min]), float(hi_col[init][i_min])
    sched = rec.scheduler(S, bp.horizon) if rec is not None else None
    if scheduler and is_dtmc:
        sched = StepScheduler.from_events(n, np.zeros(n, np.int64), np.arange(n),
                                          S.rg[:-1], bp.horizon)
    seconds["total"] = time.perf_counter() - t_start
    return BoundedResult(value=float(iv.min()), value_max=float(iv.max()), initial_values=iv,
                         lower=lower, upper=upper, bound=max(0.0, (upper - lower) / 2),
                         maximize=bool(maximize) or is_dtmc, model=model, values=vals,
                         exact=bp.hi is not None, steps=steps, scheduler=sched,
                         seconds=seconds)


# ---------------------------------------------------------------- verification
@dataclass(frozen=True, eq=False)
class StepValue:
    """The value of a step-dependent scheduler: ``values`` at every state (step 0),
    ``value``/``value_max`` over the initial states."""

    value: float
    value_max: float
    initial_values: np.ndarray
    values: np.ndarray


def _induced_run(S, x: np.ndarray, top: int, bottom: int, iterate, win, sched: StepScheduler,
                 switches: np.ndarray) -> np.ndarray:
    """Backward steps ``top-1 .. bottom`` under ``sched`` (constant decisions between
    switch steps; a repeated iterate ends a stretch early)."""
    zero = ~iterate & ~win
    t = top
    while t > bottom:
        # the decisions are constant on [start, t)
        k = int(np.searchsorted(switches, t - 1, side="right")) - 1
        start = max(bottom, int(switches[k]) if k >= 0 else 0)
        P = S.matrix[sched.choices_at(t - 1)]
        prev = None
        for _ in range(t - start):
            x = np.where(win, 1.0, np.where(zero, 0.0, P @ x))
            if prev is not None and np.array_equal(x, prev):
                break
            prev = x
        t = start
    return x


def verify_step_scheduler(model, prop, scheduler: StepScheduler, *,
                          labels: Mapping[str, np.ndarray] | None = None,
                          method: str = "linear",
                          precision: float = DEFAULT_PRECISION) -> StepValue:
    """The probability that ``scheduler`` (step-dependent) satisfies the step-bounded
    ``prop`` (a StepBounded, or a PropertySpec with one) on ``model``.

    Backward iteration on the chain the scheduler induces, stretch by stretch
    between its switch steps; with a window unbounded above, the value from
    ``max(lo, last switch)`` on is that of the stationary chain (solved by
    ``method``: ``"linear"`` is an exact sparse solve up to rounding).
    """
    bp = _bounded_of(prop)
    scheduler.check(model)
    S = structure(model)
    n = S.n
    left, right = _masks(model, bp, labels)
    switches = scheduler.switch_steps()
    phases, top_one = _phases(n, bp, left, right)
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
        if t_stat > bp.lo:
            it, win = (right, np.zeros(n, bool)) if bp.op == "G" else (left & ~right, right)
            x = _induced_run(S, x, t_stat, bp.lo, it, win, scheduler, switches)
        top = bp.lo
    else:
        x = top_one.astype(np.float64)
        top = bp.hi
    for ph in phases:
        if ph.top != top:
            continue
        x = _induced_run(S, x, ph.top, ph.top - ph.steps, ph.iterate, ph.win, scheduler,
                         switches)
        top = ph.top - ph.steps
    x = np.clip(x, 0.0, 1.0)
    if bp.negated:
        x = 1.0 - x
    init = np.asarray(model.initial, dtype=np.int64)
    iv = x[init]
    return StepValue(value=float(iv.min()), value_max=float(iv.max()), initial_values=iv,
                     values=x)
