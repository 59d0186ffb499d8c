"""LTL: formulas, parsing, printing, rewriting, and the lasso semantics oracle.

* :class:`Formula` and its constructors (:func:`Ap`, :func:`Not`, :func:`And`, :func:`Or`,
  :func:`Xor`, :func:`Implies`, :func:`Equiv`, :func:`X`, :func:`F`, :func:`G`, :func:`U`,
  :func:`R`, :func:`W`, :func:`M`, the constants :data:`TRUE` and :data:`FALSE`):
  immutable, hash-consed formulas that normalise on the way in (:mod:`.formula`);
* :func:`parse_ltl`: Spot's syntax plus the Unicode symbols (:mod:`.parse`);
* :func:`to_spot`, :func:`to_prism`, :func:`to_latex`, :func:`to_string`: printers
  (:mod:`.printing`);
* :func:`nnf`, :func:`simplify`: rewrites (:mod:`.rewrite`);
* :func:`holds`: the exact truth value on a lasso word (:mod:`.semantics`).

:func:`parse_ltl` (lark) and :func:`holds` (numpy) are imported on first use, so
``import pmc_kit.ltl`` stays light.

Examples
--------
>>> from pmc_kit.ltl import parse_ltl, F, Ap, And
>>> parse_ltl("◇(A ∧ ◇T)") is F(And(Ap("A"), F(Ap("T"))))
True
"""

from __future__ import annotations

from .._lazy import lazy_names
from .formula import (FALSE, TRUE, And, Ap, Equiv, F, Formula, G, Implies, M, Not, Or, R, U,
                      W, X, Xor)
from .printing import to_latex, to_prism, to_spot, to_string

__all__ = [
    "Formula", "TRUE", "FALSE", "Ap", "Not", "And", "Or", "Xor", "Implies", "Equiv",
    "X", "F", "G", "U", "R", "W", "M", "parse_ltl", "to_spot", "to_prism", "to_latex",
    "to_string", "nnf", "simplify", "holds",
]

__getattr__, __dir__ = lazy_names(__name__, {
    "parse_ltl": (".parse", "parse_ltl"), "holds": (".semantics", "holds"),
    "nnf": (".rewrite", "nnf"), "simplify": (".rewrite", "simplify"),
}, globals())
