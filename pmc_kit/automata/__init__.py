"""pmc_kit.automata: omega-automata for LTL tasks.

* :class:`DRA` — complete deterministic Rabin automata (state-based);
* :class:`NBA` — transition-based generalised Büchi automata;
* :func:`translate` / :func:`translate_nba` — LTL to DRA / TGBA;
* :func:`to_hoa` / :func:`parse_hoa` — HOA v1 I/O; :func:`to_dot` — GraphViz.
"""

from .boolean import dra_complement, dra_intersection, dra_union
from .dot import to_dot
from .dra import DRA
from .hoa import parse_hoa, to_hoa
from .ltl2nba import ltl_to_tgba
from .nba import NBA
from .translate import determinize, translate, translate_nba

__all__ = ["DRA", "NBA", "translate", "translate_nba", "to_hoa", "parse_hoa", "to_dot",
           "ltl_to_tgba", "determinize", "dra_union", "dra_intersection", "dra_complement"]
