"""The product-based planner (PMC) of DIQL (Gao, Pajic & Zavlanos).

* :func:`plan`: the run for a task on a model, in one call (what ``pmckit plan`` prints);
* :func:`synthesize`: an optimal accepting run (prefix and cycle) of a Rabin product
  automaton ``T x R`` (:func:`~pmc_kit.checker.product.build_rpa`), minimising
  ``cost(prefix) + beta * cost(cycle)``, without end components;
* :func:`rabin_sequence`, :func:`unique`: the optimal Rabin sequence (Algorithm 3);
* :class:`PMCExpert`: the expert of Algorithm 2, literal and fast.

The package sits between the checker (whose products it uses) and the learning
agents (which use its expert).
"""

from ..checker.product import ProductAutomaton, build_rpa
from ..errors import NoAcceptingRun
from .expert import PMCExpert, letters_between, letters_formula
from .plan import plan
from .runs import AcceptingRun, rabin_sequence, synthesize, unique

__all__ = ["AcceptingRun", "NoAcceptingRun", "PMCExpert", "ProductAutomaton", "build_rpa",
           "letters_between", "letters_formula", "plan", "rabin_sequence", "synthesize", "unique"]
