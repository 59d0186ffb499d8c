"""Array helpers shared by all layers (numpy only).

:func:`unique` is a drop-in for ``np.unique`` on 1-D integer arrays.  numpy 2.4's
``np.unique`` without flags goes through a hash table that is one to two orders of
magnitude slower than sorting on large integer arrays (1.7 s against 0.02 s for
2 million int64 on our machine), and its ``return_index`` uses a stable argsort; these
sort once with the fastest sort and derive the rest.
"""

from __future__ import annotations

import numpy as np

__all__ = ["unique"]


def unique(x, return_index: bool = False, return_inverse: bool = False,
           return_counts: bool = False):
    """Sorted distinct values of ``x`` (flattened), like ``np.unique``, with the same
    optional outputs: ``return_index`` (first occurrence of each value),
    ``return_inverse`` (``u[inverse] == x``) and ``return_counts``."""
    x = np.asarray(x).ravel()
    if not (return_index or return_inverse):
        s = np.sort(x)
        order = None
    else:
        order = np.argsort(x)
        s = x[order]
    flag = np.empty(len(s), bool)
    if len(s):
        flag[0] = True
        np.not_equal(s[1:], s[:-1], out=flag[1:])
    u = s[flag]
    out = [u]
    starts = np.flatnonzero(flag) if (return_index or return_counts) else None
    if return_index:
        # the argsort is not stable: the first occurrence is the least index of a run
        out.append(np.minimum.reduceat(order, starts) if len(starts) else
                   np.zeros(0, np.intp))
    if return_inverse:
        inv = np.empty(len(x), np.intp)
        inv[order] = np.cumsum(flag) - 1
        out.append(inv)
    if return_counts:
        out.append(np.diff(np.append(starts, len(s))))
    return out[0] if len(out) == 1 else tuple(out)
