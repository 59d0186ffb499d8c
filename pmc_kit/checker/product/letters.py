"""Letters of model states: the bitmask of the automaton's propositions that hold.

The one convention of every product in pmc_kit (PRISM's and Storm's, [BK08, Def.
10.50]): the automaton reads the label of the state being *entered*, starting with
the initial state's own label, so a product starts in ``(s0, delta(q0, L(s0)))`` and
a model step ``s -> s'`` is the product step ``(s, q) -> (s', delta(q, L(s')))``.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from ...errors import ModelError

__all__ = ["state_letters"]


def state_letters(model, aps, labels: Mapping[str, np.ndarray] | None = None) -> np.ndarray:
    """``int64[n]``: the letter (bitmask over ``aps``, bit ``i`` = ``aps[i]``) of every state.

    Parameters
    ----------
    model : SparseMDP or TransitionSystem
        Anything with ``labels`` and ``num_states`` (or ``num_regions``).
    aps : sequence of str
        The propositions, in the automaton's order.
    labels : mapping, optional
        Extra or overriding label masks (e.g. propositions defined by expressions).

    Returns
    -------
    int64[n]

    Raises
    ------
    ModelError
        If some proposition is not a label; the message lists the labels.

    Examples
    --------
    >>> from pmc_kit.prism import load_prism
    >>> m = load_prism("models/die.prism")
    >>> state_letters(m, ["done", "six"]).tolist()[7:]
    [1, 1, 1, 1, 1, 3]
    """
    n = model.num_states if hasattr(model, "num_states") else model.num_regions
    own = model.labels
    extra = labels or {}
    missing = [a for a in aps if a not in extra and a not in own]
    if missing:
        names = ", ".join(repr(x) for x in sorted(set(own) | set(extra))) or "none"
        which = ", ".join(repr(m) for m in missing)
        raise ModelError(f"unknown label{'s' if len(missing) > 1 else ''} {which} in the formula; "
                         f"the model has the labels {names}")
    letters = np.zeros(n, np.int64)
    for i, a in enumerate(aps):
        m = np.asarray(extra[a] if a in extra else own[a], dtype=bool)
        if m.shape != (n,):
            raise ModelError(f"label {a!r}: mask has shape {m.shape}, expected ({n},)")
        letters |= m.astype(np.int64) << i
    return letters
