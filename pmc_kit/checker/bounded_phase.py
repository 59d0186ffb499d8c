"""The phases of bounded value iteration (see :mod:`.bounded`) and their loop.

:func:`run_phase` runs one phase, ``Phase.steps`` backward steps of a
:class:`~.bounded_kernel.StepKernel`, recording decisions (:class:`Recorder`),
ending when an iterate repeats bitwise (or, without decisions to record, skipping
whole periods of a cycle), and, with an :class:`~.bounded_stop.EarlyStop`, when a
certificate bounds the rest of the phase; the iterate then becomes three columns,
value, lower and upper bound.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from ..errors import ModelError
from .bounded_kernel import StepKernel, gamma
from .bounded_stop import U_DOUBLE, U_LONG, EarlyStop, Rounding
from .search import exists_reach
from .options import DEFAULT_METHOD, SOUND_METHODS
from .reach import reach_prob
from .step_scheduler import StepScheduler

__all__ = ["Phase", "Recorder", "run_phase", "phases_of", "tail_values", "operand_masks",
           "bounded_of", "step_bounded_of", "state_formula_mask", "early_stop_for"]


def state_formula_mask(formula, masks: Mapping[str, np.ndarray], n: int) -> np.ndarray:
    """``bool[n]``: where a temporal-free formula holds, from proposition masks."""
    out: dict = {}
    stack = [(formula, False)]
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
    return out[formula]


def step_bounded_of(prop):
    """The :class:`~pmc_kit.prism.steps.StepBounded` of ``prop``: itself, a
    PropertySpec's bounded path, or an unbounded ``F``/``G``/``U`` on state formulas
    (possibly negated; a PropertySpec's path or an LTL formula) as the window
    ``[0, inf)``; else None."""
    if hasattr(prop, "lo") and hasattr(prop, "op"):
        return prop
    bp = getattr(prop, "bounded", None)
    if bp is not None:
        return bp
    from ..ltl import TRUE, Formula
    from ..prism.steps import StepBounded
    f, negated = prop if isinstance(prop, Formula) else getattr(prop, "path", None), False
    while f is not None and f.op == "!" and not f.is_boolean():
        f, negated = f.children[0], not negated
    if f is None or f.op not in ("F", "G", "U") or not all(c.is_boolean() for c in f.children):
        return None
    left = f.children[0] if f.op == "U" else TRUE
    return StepBounded(f.op, 0, None, f.children[-1], left, negated)


def bounded_of(prop):
    """:func:`step_bounded_of`, or a :class:`~pmc_kit.errors.ModelError`."""
    bp = step_bounded_of(prop)
    if bp is None:
        raise ModelError("not a step-bounded property (a single bounded F, G or U on state "
                         "formulas)")
    return bp


def operand_masks(model, bp, labels):
    """``(left, right)``: where the operands of ``bp`` hold."""
    known = dict(model.labels)
    if labels:
        known.update(labels)
    n = model.num_states
    return state_formula_mask(bp.left, known, n), state_formula_mask(bp.right, known, n)


@dataclass(frozen=True)
class Phase:
    name: str
    top: int             # the step of the vector the phase starts from
    steps: int           # how many steps back it goes
    iterate: np.ndarray  # states whose value is opt P x
    win: np.ndarray      # states whose value is 1


def phases_of(n: int, bp, left: np.ndarray, right: np.ndarray) -> tuple[list[Phase], np.ndarray]:
    """The phases of ``bp`` (window, prefix) and the states that are 1 at its top."""
    none = np.zeros(n, bool)
    if bp.op == "G":
        win, it = none, right
    else:
        win, it = right, left & ~right
    pre = left if bp.op == "U" else np.ones(n, bool)
    out = []
    if bp.hi is not None:
        out.append(Phase("window", bp.hi, bp.hi - bp.lo, it, win))
    out.append(Phase("prefix", bp.lo, bp.lo, pre, none))
    return out, right


def tail_values(model, op, left, right, maximize, method, precision, scheduler,
                max_iterations: int = 1_000_000):
    """Per-state (value, lower, upper) of the unbounded ``left U right`` (``G right``),
    and its scheduler (or None)."""
    if model.kind == "dtmc" and method == "policy":
        method = "linear"
    kw = {"method": method, "precision": precision, "scheduler": scheduler,
          "max_iterations": max_iterations}
    if op == "G":
        r = reach_prob(model, ~right, maximize=not maximize, **kw)
        cols = np.stack([1.0 - r.values, 1.0 - r.upper, 1.0 - r.lower], axis=1)
    else:
        r = reach_prob(model, right, left, maximize=maximize, **kw)
        cols = np.stack([r.values, r.lower, r.upper], axis=1)
    return np.clip(cols, 0.0, 1.0), r.scheduler


def early_stop_for(ph: Phase, model, bp, left, right, maximize: bool, method: str,
                   precision: float, scheduler: bool, structural: bool = True) -> EarlyStop:
    """The early stop of a phase of ``bp``: the V-gap test of a window computes ``V``
    with a sound method (``method`` if it is one) at a quarter of ``precision``,
    with its scheduler when that is the one the stopped phase keeps, and gives up
    when the solver needs more iterations than :class:`EarlyStop` allows."""
    if ph.name == "prefix":
        return EarlyStop("free", precision, structural=structural)
    kind = "down" if bp.op == "G" else "up"
    sound = method if method in SOUND_METHODS else DEFAULT_METHOD
    keep_v = scheduler and (maximize == (kind == "down"))

    def tail(max_iterations: int):
        return tail_values(model, bp.op, left, right, maximize, sound, precision / 4, keep_v,
                           max_iterations)
    return EarlyStop(kind, precision, tail, structural=structural)


class Recorder:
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
        cur[unset] = S.row_group_start[:-1][unset]
        n = S.num_states
        # in time order: the decisions from step 0, then the switches (recorded backwards)
        ts = [np.zeros(n, np.int64)] + self.t[::-1]
        ss = [np.arange(n, dtype=np.int64)] + self.s[::-1]
        cs = [cur] + self.c[::-1]
        return StepScheduler.from_events(n, np.concatenate(ts), np.concatenate(ss),
                                         np.concatenate(cs), bound)


def _record(rec: Recorder, K: StepKernel, t: int, q, best, col: int, loc):
    """Record the decisions at step ``t``: the previous choice while it is still
    optimal (bitwise), else the first optimal choice.  ``loc``: the row positions
    of the current decisions (None: unknown); returns them."""
    if K.kind == "single":
        if loc is None:
            rec.update(t, K.act, K.pos_choice)
        return True
    q0 = q if q.ndim == 1 else q[:, col]
    b = best if best.ndim == 1 else best[:, col]
    if loc is None:
        cur = rec.cur[K.act]
        have = cur >= 0
        loc = K.positions(np.where(have, cur - K.rg_act, 0))
        keep = have & (q0[loc] == b)
    else:
        keep = q0[loc] == b
    if keep.all():
        return loc
    idx = np.flatnonzero(~keep)
    new = K.first_optimal(q0, b, idx)
    rec.update(t, K.act[idx], K.pos_choice[new])
    loc[idx] = new
    return loc


def run_phase(S, x: np.ndarray, ph: Phase, maximize: bool, rec: Recorder | None,
              cycles: bool, stop: EarlyStop | None = None, rnd: Rounding | None = None,
              rec_col: int = 0) -> tuple[np.ndarray, int, bool]:
    """``ph.steps`` backward steps from ``x`` (``float64[n, k]``, the values at step
    ``ph.top``); returns the values at step ``ph.top - ph.steps`` (three columns
    after an early stop), the number of steps computed and whether it stopped early.
    ``rnd`` accumulates the rounding bound of the computed steps; ``rec_col``: the
    column whose optimal choices are recorded."""
    if ph.steps == 0:
        return x, 0, False
    positive = ph.win | np.any(x > 0, axis=1)
    act = np.flatnonzero(exists_reach(S, positive, ph.iterate) & ph.iterate & ~ph.win)
    fixed = np.zeros_like(x)
    fixed[ph.win] = 1.0
    if act.size == 0:
        return fixed, 1, False
    K = StepKernel(S, act, ph.win, maximize)
    na, ncol = K.na, x.shape[1]
    cols = (None, None) if ncol == 1 else (1, 2)
    dtype, u = np.float64, U_DOUBLE
    gam = gamma(K.terms, u)
    total = rnd.total if rnd is not None else 0.0
    matrix = K.matrix_for(dtype)
    q = K.first(x[:, 0] if ncol == 1 else x)
    K.release_first()
    reduce = K.reduce
    never = ph.steps + 1
    stop_at = stop.next_at if stop is not None else never
    # two buffers (and views of their iterate rows), alternating; y: the previous iterate
    a = K.buffer(ncol, dtype)
    b = K.buffer(ncol, dtype)
    y, y_new, v_new = None, a, a[:na]
    spare, v_spare = b, b[:na]
    done, remaining, t = 0, ph.steps, ph.top - 1
    saved, saved_at, power = None, 0, 1
    loc = None
    bounds = None
    while True:
        reduce(q, v_new)
        total += gam
        if rec is not None:
            loc = _record(rec, K, t, q, v_new, rec_col, loc)
        done += 1
        remaining -= 1
        if remaining == 0:
            break
        if y is not None and y_new.tobytes() == y.tobytes():
            break  # bitwise a fixed point: every later iterate is the same
        if cycles:  # iterates from the first on (where the other states are fixed)
            if saved is not None and y_new.tobytes() == saved:
                remaining %= done - saved_at  # a period: skip all whole periods
                cycles = False
                if remaining == 0:
                    break
            elif done == power:
                saved, saved_at, power = y_new.tobytes(), done, 2 * power
        if done >= stop_at and y is not None:
            r = stop.visit(done, remaining, act, v_spare, v_new, total - gam, total, gam,
                           u, K.min_prob, *cols)
            stop_at = stop.next_at
            if r is not None and r[0] == "stop":
                bounds = r[1], r[2]
                break
            if r is not None:  # into or out of extended precision
                if dtype == np.longdouble:
                    total += U_DOUBLE  # the iterate is rounded to double
                dtype, u = (np.longdouble, U_LONG) if r[1] else (np.float64, U_DOUBLE)
                gam = gamma(K.terms, u)
                matrix = K.matrix_for(dtype)
                a = K.buffer(ncol, dtype)
                a[:na] = v_new
                b = K.buffer(ncol, dtype)
                y_new, v_new, spare, v_spare = a, a[:na], b, b[:na]
                y = None
                saved, cycles = None, False
        # swap: the new iterate becomes the previous one (v_spare: its rows)
        y, y_new, spare = y_new, spare, y_new
        v_new, v_spare = v_spare, v_new
        t -= 1
        q = matrix @ y
    out = fixed
    if bounds is None:
        if v_new.dtype != np.float64:
            total += U_DOUBLE
        out[act] = v_new.astype(np.float64) if ncol > 1 else v_new.astype(np.float64)[:, None]
        if rnd is not None:
            rnd.total = total
        return out, done, False
    lo, hi = bounds
    out = np.zeros((len(x), 3))
    out[ph.win] = 1.0
    out[act, 1] = lo
    out[act, 2] = hi
    out[act, 0] = 0.5 * (lo + hi)
    if rnd is not None:
        rnd.total = 0.0
    if rec is not None and stop.how == "vgap" and stop.V_sched is not None:
        rec.update(t - 1, act, np.asarray(stop.V_sched, np.int64)[act])
    return out, done, True
