"""The optimal scheduler of a Rabin product as a policy object.

:meth:`CheckResult.policy() <pmc_kit.checker.ltl_check.CheckResult.policy>` returns a
:class:`ProductPolicy`: a :class:`~pmc_kit.checker.memory.FiniteMemoryPolicy` whose
memory is the product's automaton and whose table gives the model choice in every
reachable pair (model state, automaton state), which also keeps the product and its
choices, so that :func:`~pmc_kit.checker.policy_file.write_policy` writes the rows of
the scheduler file in the product's order.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .memory import ChoiceTable, FiniteMemoryPolicy
from .product import Product

__all__ = ["ProductPolicy"]


@dataclass(frozen=True, eq=False)
class ProductPolicy(FiniteMemoryPolicy):
    """A policy read off a scheduler on a product (see the module docstring).

    Attributes
    ----------
    product : Product
        The product the scheduler was computed on; ``automaton`` is its automaton.
    choices : int32[N]
        The product choice taken in every product state.
    """

    product: Product | None = None
    choices: np.ndarray | None = None

    @classmethod
    def of(cls, product: Product, choices, *, formula: str | None = None,
           query: str | None = None) -> "ProductPolicy":
        """The policy of the product choices ``choices`` (``int[N]``) on ``product``."""
        ch = np.asarray(choices, dtype=np.int64)
        table = ChoiceTable(product.orig_s, product.orig_q, product.orig_choice[ch],
                            product.dra.num_states)
        return cls(table=table, automaton=product.dra, formula=formula, query=query,
                   product=product, choices=np.asarray(choices, dtype=np.int32))
