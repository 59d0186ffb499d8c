"""Step-dependent schedulers (for step-bounded properties) and their files.

An optimal scheduler for ``Pmax=? [ F<=k goal ]`` on an MDP must know how many
steps remain, so it is a function of the model state and the step count ``t``
(the number of transitions taken so far; the initial state is step 0).  Its
decisions change at a few steps only, so a :class:`StepScheduler` stores, per
model state, the *switch points* ``(from_step, choice)``: at step ``t`` the state
takes the choice of its last switch point with ``from_step <= t``.  The first
switch point of every state is at step 0.  From step ``bound`` on (the last step
the property constrains: ``hi`` of the window, or ``lo`` when the window is
unbounded above) the decisions are stationary.

File format (JSON, written by :func:`write_step_scheduler`)::

    {"format": "pmc_kit-scheduler", "version": 2,
     "property": "Pmax=? [ F<=100 \\"A\\" ]",
     "memory": {"kind": "steps", "bound": 100},
     "model": {"states": 100, "choices": 500},
     "variables": ["x", "y"],
     "states": [{"index": 0, "state": {"x": 0, "y": 0},
                 "decisions": [[0, "UP"], [37, "RIGHT"]]}, ...]}

``decisions`` lists the switch points of the state in increasing ``from_step``;
an action is its name when the name is unique among the state's choices, else
the index of the choice within the state (an ``int``).  ``state`` gives the
variable values for a reader's convenience (``index`` is authoritative).

CSV (a file name ending in ``.csv``): one row per switch point with the columns
``index``, the model's variables, ``from_step``, ``action`` and ``choice`` (the
index of the choice within the state); the bound is not stored.
"""

from __future__ import annotations

import csv
import io
import json
from dataclasses import dataclass

import numpy as np

from ..errors import ModelError

__all__ = ["StepScheduler", "write_step_scheduler", "read_step_scheduler",
           "SCHEDULER_FORMAT", "STEP_SCHEDULER_VERSION"]

SCHEDULER_FORMAT = "pmc_kit-scheduler"
STEP_SCHEDULER_VERSION = 2


@dataclass(frozen=True, eq=False)
class StepScheduler:
    """Per-state switch points: the switch points of state ``s`` are the entries
    ``ptr[s] <= i < ptr[s+1]`` of ``steps`` (increasing, the first 0) and
    ``choices`` (global choice indices of the model).

    ``bound``: from this step on the decisions are stationary (the property's
    last constrained step).
    """

    ptr: np.ndarray
    steps: np.ndarray
    choices: np.ndarray
    bound: int

    @property
    def num_states(self) -> int:
        return len(self.ptr) - 1

    @property
    def num_switches(self) -> int:
        """Number of switch points (at least one per state)."""
        return len(self.steps)

    def choices_at(self, t: int) -> np.ndarray:
        """``int64[n]``: the choice of every state at step ``t``."""
        starts = self.ptr[:-1]
        flag = (self.steps <= t).astype(np.int64)
        count = np.add.reduceat(flag, starts) if len(flag) else np.zeros(0, np.int64)
        return self.choices[starts + count - 1]

    def switch_steps(self) -> np.ndarray:
        """The sorted distinct steps at which some state switches (including 0)."""
        return np.unique(self.steps)

    @classmethod
    def from_events(cls, n: int, steps, states, choices, bound: int) -> "StepScheduler":
        """Build from unordered switch points ``(steps[i], states[i], choices[i])``;
        every state needs one at step 0, and a state's steps must be distinct."""
        steps = np.asarray(steps, np.int64)
        states = np.asarray(states, np.int64)
        choices = np.asarray(choices, np.int64)
        order = np.lexsort((steps, states))
        steps, states, choices = steps[order], states[order], choices[order]
        ptr = np.zeros(n + 1, np.int64)
        np.cumsum(np.bincount(states, minlength=n), out=ptr[1:])
        if np.any(np.diff(ptr) == 0) or np.any(steps[ptr[:-1]] != 0):
            raise ModelError("a step scheduler needs a decision from step 0 in every state")
        same = (states[1:] == states[:-1]) & (steps[1:] == steps[:-1])
        if np.any(same):
            i = int(np.argmax(same))
            raise ModelError(f"state {int(states[i])} has two switch points at step "
                             f"{int(steps[i])}")
        return cls(ptr=ptr, steps=steps, choices=choices, bound=int(bound))

    def check(self, model) -> None:
        """Raise :class:`ModelError` unless this is a scheduler for ``model``."""
        rg = np.asarray(model.row_group_start)
        if self.num_states != model.num_states:
            raise ModelError(f"the scheduler has {self.num_states} states, the model "
                             f"{model.num_states}")
        own = np.repeat(np.arange(self.num_states), np.diff(self.ptr))
        bad = (self.choices < rg[own]) | (self.choices >= rg[own + 1])
        if bad.any():
            i = int(np.argmax(bad))
            raise ModelError(f"the scheduler picks choice {int(self.choices[i])} in state "
                             f"{int(own[i])}, whose choices are {int(rg[own[i]])}.."
                             f"{int(rg[own[i] + 1]) - 1}")


# ------------------------------------------------------------------ files
def _action_cells(model, sched: StepScheduler) -> tuple[list, np.ndarray]:
    """Per switch point: the action name when unique in its state, else the local index."""
    rg = np.asarray(model.row_group_start)
    own = np.repeat(np.arange(sched.num_states), np.diff(sched.ptr))
    local = sched.choices - rg[own]
    ca = np.asarray(model.choice_action)
    names = model.action_names
    # a name is ambiguous in a state when two of its choices carry it
    cs = np.repeat(np.arange(model.num_states), np.diff(rg))
    key = cs.astype(np.int64) * (len(names) + 1) + ca
    uniq, counts = np.unique(key, return_counts=True)
    amb = set(uniq[counts > 1].tolist())
    chosen_key = own.astype(np.int64) * (len(names) + 1) + ca[sched.choices]
    cells = [int(lc) if k in amb else names[a]
             for k, a, lc in zip(chosen_key.tolist(), ca[sched.choices].tolist(), local.tolist())]
    return cells, local


def _state_dict(model, s: int) -> dict:
    if model.valuations is not None and model.variables:
        return {v: int(x) for v, x in zip(model.variables, model.valuations[s])}
    return {"s": s}


def write_step_scheduler(path: str, model, sched: StepScheduler, *, property_text: str = "",
                         fmt: str | None = None) -> None:
    """Write a step-dependent scheduler as JSON (default) or CSV (``.csv``), atomically."""
    from .._io import atomic_write
    fmt = fmt or ("csv" if str(path).endswith(".csv") else "json")
    cells, local = _action_cells(model, sched)
    steps = sched.steps.tolist()
    ptr = sched.ptr.tolist()
    names = model.action_names
    ca = np.asarray(model.choice_action)[sched.choices].tolist()
    if fmt == "csv":
        buf = io.StringIO()
        var = list(model.variables) if model.valuations is not None and model.variables else []
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["index"] + var + ["from_step", "action", "choice"])
        vals = model.valuations.tolist() if var else None
        for s in range(sched.num_states):
            head = [s] + (vals[s] if var else [])
            for i in range(ptr[s], ptr[s + 1]):
                w.writerow(head + [steps[i], names[ca[i]], int(local[i])])
        text = buf.getvalue()
    elif fmt == "json":
        states = []
        for s in range(sched.num_states):
            states.append({"index": s, "state": _state_dict(model, s),
                           "decisions": [[steps[i], cells[i]] for i in range(ptr[s], ptr[s + 1])]})
        doc = {"format": SCHEDULER_FORMAT, "version": STEP_SCHEDULER_VERSION,
               "property": property_text,
               "memory": {"kind": "steps", "bound": sched.bound},
               "model": {"states": model.num_states, "choices": model.num_choices},
               "variables": list(model.variables or ()),
               "states": states}
        text = json.dumps(doc, separators=(",", ":")) + "\n"
    else:
        raise ValueError(f"fmt: got {fmt!r}, expected one of ('json', 'csv')")
    atomic_write(path, text)


def _resolve(model, path: str, s: int, action, where: str) -> int:
    rg = model.row_group_start
    lo, hi = int(rg[s]), int(rg[s + 1])
    if isinstance(action, bool):
        action = str(action)
    if isinstance(action, int):
        if 0 <= action < hi - lo:
            return lo + action
        raise ModelError(f"{path}: {where}: choice {action} out of range (the state has "
                         f"{hi - lo} choices)")
    names = [model.action_names[a] for a in model.choice_action[lo:hi]]
    if names.count(action) == 1:
        return lo + names.index(action)
    if action in names:
        raise ModelError(f"{path}: {where}: action {action!r} is ambiguous in this state "
                         "(give the choice index)")
    raise ModelError(f"{path}: {where}: unknown action {action!r} (the state has: "
                     f"{', '.join(repr(x) for x in names)})")


def read_step_scheduler(path: str, model) -> StepScheduler:
    """Read a file written by :func:`write_step_scheduler` (JSON or CSV) for ``model``."""
    text = open(path, encoding="utf-8").read()
    ev_t: list[int] = []
    ev_s: list[int] = []
    ev_c: list[int] = []
    n = model.num_states

    def index(v, where) -> int:
        try:
            s = int(v)
        except (TypeError, ValueError):
            raise ModelError(f"{path}: {where}: bad state index {v!r}") from None
        if not 0 <= s < n:
            raise ModelError(f"{path}: {where}: state index {s} is out of range for this "
                             f"model ({n} states)")
        return s

    bound = 0
    if str(path).endswith(".csv"):
        rd = csv.DictReader(io.StringIO(text))
        for k, r in enumerate(rd, start=2):
            where = f"line {k}"
            try:
                s = index(r["index"], where)
                t = int(r["from_step"])
                act = int(r["choice"]) if r.get("choice") not in (None, "") else r["action"]
            except (KeyError, ValueError, TypeError) as e:
                raise ModelError(f"{path}: {where}: not a pmc_kit step scheduler row ({e})") \
                    from None
            ev_t.append(t)
            ev_s.append(s)
            ev_c.append(_resolve(model, path, s, act, where))
            bound = max(bound, t)
    else:
        try:
            doc = json.loads(text)
        except json.JSONDecodeError as e:
            raise ModelError(f"{path}: not valid JSON (line {e.lineno}, column {e.colno}: "
                             f"{e.msg})") from None
        mem = doc.get("memory") if isinstance(doc, dict) else None
        if (not isinstance(doc, dict) or doc.get("format") != SCHEDULER_FORMAT
                or not isinstance(mem, dict) or mem.get("kind") != "steps"):
            raise ModelError(f"{path}: not a pmc_kit step scheduler (expected \"format\": "
                             f"\"{SCHEDULER_FORMAT}\" with \"memory\": {{\"kind\": \"steps\"}})")
        m = doc.get("model", {})
        if m and (m.get("states") != n or m.get("choices") != model.num_choices):
            raise ModelError(f"{path}: the scheduler was made for a model with "
                             f"{m.get('states')} states and {m.get('choices')} choices, but "
                             f"this model has {n} states and {model.num_choices} choices")
        bound = int(mem.get("bound", 0))
        for k, row in enumerate(doc.get("states", [])):
            where = f"states[{k}]"
            s = index(row.get("index"), where)
            for item in row.get("decisions", []):
                if not (isinstance(item, list) and len(item) == 2 and isinstance(item[0], int)):
                    raise ModelError(f"{path}: {where}: a decision is [from_step, action], "
                                     f"got {item!r}")
                ev_t.append(item[0])
                ev_s.append(s)
                ev_c.append(_resolve(model, path, s, item[1], where))
    if any(t < 0 for t in ev_t):
        raise ModelError(f"{path}: a switch point has a negative step")
    try:
        sched = StepScheduler.from_events(n, ev_t, ev_s, ev_c, bound)
    except ModelError as e:
        raise ModelError(f"{path}: {e}") from None
    return sched
