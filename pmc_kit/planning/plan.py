"""Plan an accepting run for an LTL task on a model, in one call."""

from __future__ import annotations

from typing import Literal

from ..automata import DRA, translate
from ..checker.product import build_rpa, state_letters
from ..explicit.mdp import SparseMDP
from ..explicit.ts import TransitionSystem
from ..ltl import Formula, parse_ltl
from .runs import AcceptingRun, synthesize

__all__ = ["plan"]


def plan(model: SparseMDP | TransitionSystem, formula: Formula | str, *, beta: float = 1.0,
         support: Literal["intended", "all"] = "intended", dra: DRA | None = None) -> AcceptingRun:
    """An optimal accepting run (prefix and cycle) for ``formula``, ignoring motion noise.

    The paper's product-based model checker (PMC): the model becomes a transition
    system (each action moves to its most likely successor, or to every successor with
    ``support="all"``), its product with the DRA of ``formula`` is built, and the run
    minimising ``cost(prefix) + beta * cost(cycle)`` is returned. This is what
    ``pmckit plan`` prints.

    Parameters
    ----------
    model : SparseMDP or TransitionSystem
        The model, with the labels that ``formula`` names.
    formula : Formula or str
        The task, as a formula or in Spot syntax.
    beta : float, default 1.0
        Weight of the cycle's cost.
    support : {"intended", "all"}, default "intended"
        How a model becomes a transition system (ignored for a transition system).
    dra : DRA, optional
        The automaton of ``formula``, if already translated.

    Returns
    -------
    AcceptingRun
        The run; :meth:`AcceptingRun.steps` lists its prefix and cycle step by step.

    Raises
    ------
    pmc_kit.errors.NoAcceptingRun
        When no run of the transition system satisfies ``formula``.
    pmc_kit.errors.ModelError
        When ``formula`` names a label the model does not have.

    Examples
    --------
    >>> import pmc_kit as pk
    >>> run = pk.plan(pk.load_prism("models/grid10.prism"), "F(A & F T)")
    >>> prefix, cycle = run.steps()
    >>> len(prefix), run.cost == run.prefix_cost + run.cycle_cost
    (15, True)
    """
    phi = parse_ltl(formula) if isinstance(formula, str) else formula
    if isinstance(model, TransitionSystem):
        ts = model
    else:
        state_letters(model, phi.aps())  # unknown labels: one clear error before translating
        ts = TransitionSystem.from_mdp(model, support=support)
    rpa = build_rpa(ts, translate(phi) if dra is None else dra)
    return synthesize(rpa, beta=beta)
