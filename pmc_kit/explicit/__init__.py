"""Explicit models: sparse MDPs and DTMCs (Storm's layout), grid worlds, exports.

* :class:`SparseMDP` (and :func:`DTMC`): MDPs and DTMCs as validated, read-only CSR
  arrays with row groups, as Storm stores them (:mod:`.mdp`);
* :class:`TransitionSystem`: the labelled transition system of an MDP, without
  probabilities (:mod:`.ts`);
* :class:`GridWorld`: grid worlds with the paper's motion noise or perpendicular slips,
  obstacles and labelled regions (:mod:`.gridworld`);
* :func:`to_prism`, :func:`to_tra_lab`, :func:`to_drn` and their ``write_`` variants:
  exports to PRISM, Storm's explicit ``.tra``/``.lab`` and DRN (:mod:`.export`).

Examples
--------
>>> from pmc_kit.explicit import GridWorld
>>> GridWorld(3, 2).build().num_states
6
"""

from .export import to_drn, to_prism, to_tra_lab, write_drn, write_prism, write_tra_lab
from .gridworld import ACTIONS, MOVES, GridWorld, noise_table
from .mdp import DTMC, SparseMDP
from .ts import TransitionSystem

__all__ = ["SparseMDP", "DTMC", "TransitionSystem", "GridWorld", "ACTIONS", "MOVES",
           "noise_table", "to_prism", "to_tra_lab", "to_drn", "write_prism", "write_tra_lab",
           "write_drn"]
