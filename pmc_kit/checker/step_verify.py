"""``pmckit verify`` for a step-dependent scheduler file: its value beside the optimum.

A step-dependent scheduler (written by ``pmckit check --scheduler`` for a
step-bounded property, ``"memory": {"kind": "steps"}``, see
:mod:`.step_scheduler`) decides by the state and the step count.  Its decisions
after its last switch point are stationary, so it is a scheduler for every step,
and its value is defined for any step-bounded property on state formulas
(``F``/``G``/``U`` with any window, possibly negated) and for an unbounded
``F``/``G``/``U`` on state formulas (also as an LTL formula such as ``F goal``):
:func:`verify_step_policy` computes it with
:func:`~pmc_kit.checker.bounded.verify_step_scheduler` (exact up to rounding, or
within a sound bound after an early stop on a long stretch of constant decisions)
and the optimum with :func:`~pmc_kit.checker.bounded.check_bounded`.  When the
property constrains more steps than the scheduler was made for, the result
carries a note that the scheduler keeps its last decisions.  Any other formula
(with nested temporal operators) is refused with a clear error: it would need the
step count as memory in a product automaton.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from ..errors import PolicyError
from .bounded import check_bounded, verify_step_scheduler
from .bounded_phase import step_bounded_of
from .options import DEFAULT_METHOD, DEFAULT_PRECISION
from .step_scheduler import read_step_scheduler

__all__ = ["StepPolicyResult", "verify_step_policy"]


@dataclass(frozen=True)
class StepPolicyResult:
    """The value of a step-dependent scheduler and the optimum (at the initial state,
    the minimum over several); ``*_bound``: half the gap of sound bounds (0: exact up
    to rounding); ``steps``: the scheduler's bound, ``horizon``: the property's (None:
    unbounded)."""

    value: float
    optimum: float
    query: str
    value_bound: float
    optimum_bound: float
    steps: int
    horizon: int | None
    note: str | None = None

    @property
    def ratio(self) -> float:
        if self.optimum == 0:
            return 1.0 if self.value == 0 else float("inf")
        return self.value / self.optimum

    def summary(self) -> str:
        """One line, e.g. ``policy 0.9000, Pmax 0.9000, 100.0%``."""
        def show(v, b):
            return f"{v:.4f}" + (f" (± {b:.1e})" if b else "")
        s = f"policy {show(self.value, self.value_bound)}, {self.query} " \
            f"{show(self.optimum, self.optimum_bound)}"
        if self.query != "Pmin" and np.isfinite(self.ratio):
            s += f", {100 * self.ratio:.1f}%"
        return s

    def as_dict(self) -> dict:
        d = {"value": self.value, "optimum": self.optimum, "query": self.query,
             "ratio": self.ratio, "memory": "steps", "steps": self.steps,
             "horizon": self.horizon, "bound": self.value_bound,
             "optimum_bound": self.optimum_bound}
        if self.note:
            d["note"] = self.note
        return d


def _made_for(path: str) -> str:
    """The property text a step scheduler file names ("" if none)."""
    from .._io import read_text
    text = read_text(path)
    if str(path).endswith(".csv"):
        for line in text.splitlines():
            if not line.startswith("#"):
                break
            key, _, val = line[1:].strip().partition(":")
            if key.strip() == "property":
                return val.strip()
        return ""
    try:
        doc = json.loads(text)
    except ValueError:
        return ""
    made = doc.get("property") if isinstance(doc, dict) else None
    return made if isinstance(made, str) else ""


def verify_step_policy(model, prop, path: str, *, formula: str = "",
                       labels: Mapping[str, np.ndarray] | None = None,
                       maximize: bool | None = None, method: str = DEFAULT_METHOD,
                       precision: float = DEFAULT_PRECISION) -> StepPolicyResult:
    """The value of the step-dependent scheduler in the file ``path`` for ``prop`` (a
    :class:`~pmc_kit.prism.PropertySpec`, or an LTL formula, text ``formula``) on
    ``model``, beside ``Pmax`` or ``Pmin`` (``maximize``; default: a PRISM
    property's direction, else the one the scheduler was made for).  Raises
    :class:`~pmc_kit.errors.PolicyError` for a formula that is not one step-bounded
    (or unbounded) ``F``, ``G`` or ``U`` on state formulas, and for a malformed file."""
    bp = step_bounded_of(prop) if prop is not None else None
    sched = read_step_scheduler(path, model)
    if bp is None:
        what = f"{formula!r} is" if formula else "the formula is"
        raise PolicyError(
            f"{path}: a step-dependent scheduler (made for {sched.bound} steps) is verified "
            f"against a step-bounded PRISM property on state formulas, such as "
            f"'Pmax=? [ F<={sched.bound} \"goal\" ]' (or an unbounded F, G or U); {what} "
            f"not one")
    if maximize is None:
        if hasattr(prop, "maximize_for"):
            maximize = prop.maximize_for(model)
        else:
            maximize = not _made_for(path).startswith("Pmin")
    is_dtmc = model.kind == "dtmc"
    query = "P" if is_dtmc else ("Pmax" if maximize else "Pmin")
    v = verify_step_scheduler(model, bp, sched, labels=labels, precision=precision)
    o = check_bounded(model, bp, maximize=maximize, labels=labels, method=method,
                      precision=precision)
    note = None
    last = int(sched.switch_steps()[-1])
    if bp.hi is None or bp.horizon > max(sched.bound, last + 1):
        upto = "every step" if bp.hi is None else f"{bp.horizon} steps"
        note = (f"the scheduler was made for {sched.bound} steps and the property constrains "
                f"{upto}: from step {last} on it keeps its last decisions")
    return StepPolicyResult(value=v.value, optimum=o.value, query=query,
                            value_bound=v.bound, optimum_bound=o.bound, steps=sched.bound,
                            horizon=bp.horizon if bp.hi is not None else None, note=note)
