"""Graph algorithms on sparse MDPs (Storm's layout), vectorised with numpy/scipy: one
namespace for the modules that hold them.

* :mod:`.structure` - :class:`ModelStructure` (derived index arrays, cached on the model),
  :func:`structure`, :func:`choices_of_states`;
* :mod:`.scc` - :func:`state_graph`, :func:`scc`, :func:`bottom_sccs`;
* :mod:`.search` - :func:`exists_reach`, :func:`forall_reach`, :func:`all_successors_in`;
* :mod:`.prob01` - the qualitative precomputations :func:`prob0a`, :func:`prob0e`,
  :func:`prob1e`, :func:`prob1a`;
* :mod:`.segments` - the array helpers they share.

State sets are ``bool[n]`` masks, choice sets ``bool[c]`` masks; only transitions with a
positive probability are edges.
"""

from __future__ import annotations

from .prob01 import prob01_max, prob01_min, prob0a, prob0e, prob1a, prob1e
from .scc import bottom_sccs, scc, state_graph
from .search import all_successors_in, exists_reach, forall_reach
from .structure import (ModelStructure, choices_of_states, concat_ranges, seed_state_graph,
                        structure)

__all__ = [
    "ModelStructure",
    "structure",
    "seed_state_graph",
    "concat_ranges",
    "choices_of_states",
    "state_graph",
    "scc",
    "bottom_sccs",
    "exists_reach",
    "forall_reach",
    "all_successors_in",
    "prob0a",
    "prob0e",
    "prob1e",
    "prob1a",
    "prob01_max",
    "prob01_min",
]
