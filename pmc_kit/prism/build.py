"""Building a PRISM program into an explicit :class:`~pmc_kit.explicit.SparseMDP`.

:func:`build` compiles the program with its constants
(:class:`~pmc_kit.prism.semantics.Semantics`), explores its reachable state space
(:func:`~pmc_kit.prism.explore.explore`, whose :class:`~pmc_kit.prism.explore.ExploreOptions`
choose how; the model is the same for all) and evaluates the labels on the states
found.  Choices of a state: first the unlabelled commands (in module and command
order), then the actions in order of first appearance, and for each action the
combinations of the modules' commands in lexicographic order.  States are in
breadth-first order from the initial states (see :mod:`pmc_kit.prism.explore`).
"""

from __future__ import annotations

import logging
import time
import warnings
from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from .._arrays import unique
from ..explicit.mdp import SparseMDP
from . import ast as A
from .explore import ExploreOptions, explore
from .expressions import evaluate
from .overlap import overlap_warning
from .semantics import Semantics

__all__ = ["build_model", "build", "BuildResult"]

log = logging.getLogger(__name__)


@dataclass
class BuildResult:
    """The model plus what happened while building it."""

    model: SparseMDP
    deadlocks: int = 0
    seconds: float = 0.0
    constants: dict = field(default_factory=dict)


def build(program: A.Program, constants: Mapping[str, object] | None = None, *,
          fix_deadlocks: bool = True, max_states: int | None = None,
          options: ExploreOptions | None = None) -> BuildResult:
    """Build ``program`` and return the model with build information (see
    :func:`build_model`); ``seconds`` is the time from the compiled program to the
    model (initial states, exploration, labels)."""
    sem = Semantics(program, constants)
    t0 = time.perf_counter()
    init_codes = unique(sem.initial_codes())
    ex = explore(sem, init_codes, fix_deadlocks=fix_deadlocks, max_states=max_states,
                 options=options)
    if sem.kind == "dtmc" and ex.overlap is not None:
        warnings.warn(overlap_warning(sem, ex.overlap, ex.overlaps - 1))
    n, n_init = len(ex.row_group_start) - 1, len(init_codes)
    labels = {}
    for name, c in sem.labels:
        labels[name] = evaluate(c, ex.states, n)
    init_mask = np.zeros(n, dtype=bool)
    init_mask[:n_init] = True
    labels["init"] = init_mask
    labels["deadlock"] = ex.deadlock
    model = SparseMDP._adopt(ex.row_group_start, ex.row_start, ex.col, ex.prob,
                             ex.choice_action, sem.action_names, labels,
                             np.arange(n_init, dtype=np.int32), sem.kind,
                             tuple(v.name for v in sem.variables), ex.states.T,
                             variable_types=sem.types, validate=False)
    ndead = int(ex.deadlock.sum())
    if ndead:
        log.warning("%d deadlock state(s) fixed with self-loops (label \"deadlock\")", ndead)
    return BuildResult(model, ndead, time.perf_counter() - t0,
                       {k: v[1] for k, v in sem.constants.items()})


def build_model(program: A.Program, constants: Mapping[str, object] | None = None, *,
                fix_deadlocks: bool = True, max_states: int | None = None,
                options: ExploreOptions | None = None) -> SparseMDP:
    """Build the reachable state space of ``program`` as a :class:`SparseMDP`.

    ``constants`` gives values for the undefined constants (``{"N": 10, "p": 0.3}``,
    ``{"N": "10"}`` or the text ``"N=10,p=0.3"``; see :mod:`pmc_kit.prism.constants`:
    constants that the model defines cannot be given).  Deadlock states get a self-loop
    and the label ``deadlock`` (``fix_deadlocks=False`` raises ModelError
    instead).  Labels ``init`` and ``deadlock`` are always present.  ``options``
    choose how the state space is explored (:class:`~pmc_kit.prism.explore.ExploreOptions`;
    the model is the same for all).
    """
    return build(program, constants, fix_deadlocks=fix_deadlocks, max_states=max_states,
                 options=options).model
