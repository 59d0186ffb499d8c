"""Array helpers shared by all layers (numpy only).

* :func:`unique` is a drop-in for ``np.unique`` on 1-D integer arrays.  numpy 2.4's
  ``np.unique`` without flags goes through a hash table that is one to two orders of
  magnitude slower than sorting on large integer arrays (1.7 s against 0.02 s for
  2 million int64 on our machine), and its ``return_index`` uses a stable argsort;
  these sort once with the fastest sort and derive the rest.
* :func:`lexsort` is ``np.lexsort`` computed as one stable argsort of a combined
  integer key where the keys allow it (the same permutation, several times faster).
* :func:`ranks` numbers distinct values by their order.
* :func:`concat_ranges` concatenates many ``arange`` ranges at once (the entries of
  a set of rows of a CSR matrix).
"""

from __future__ import annotations

import numpy as np

__all__ = ["unique", "lexsort", "ranks", "concat_ranges"]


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


def lexsort(keys) -> np.ndarray:
    """``np.lexsort(keys)`` (the last key primary, stable), computed as one stable
    argsort of a combined integer key when all keys are integers and the key
    fits in 62 bits: the same permutation, several times faster."""
    n = len(keys[0])
    if n < 2:
        return np.lexsort(keys)
    combined = None
    total = 1
    for k in reversed(keys):  # the primary key first
        if not np.issubdtype(k.dtype, np.integer):
            return np.lexsort(keys)
        lo, hi = int(k.min()), int(k.max())
        span = hi - lo + 1
        total *= span
        if total >= 1 << 62:
            return np.lexsort(keys)
        kk = k.astype(np.int64)
        if lo:
            kk = kk - lo
        combined = kk if combined is None else combined * span + kk
    return np.argsort(combined, kind="stable")


def ranks(x: np.ndarray) -> np.ndarray:
    """0-based rank of each element of ``x`` (distinct values)."""
    r = np.empty(len(x), dtype=np.int64)
    r[np.argsort(x, kind="stable")] = np.arange(len(x))
    return r


def concat_ranges(starts: np.ndarray, ends: np.ndarray, dtype=np.int64) -> np.ndarray:
    """``np.concatenate([np.arange(a, b) for a, b in zip(starts, ends)])``, vectorised.

    One output allocation: ones with the jump to each range's start written at its
    first position, then a cumulative sum in place.  ``dtype`` (default int64) may be
    int32 when every index fits.
    """
    starts = np.asarray(starts, dtype=np.int64)
    ends = np.asarray(ends, dtype=np.int64)
    lens = ends - starts
    nz = lens > 0
    if not nz.all():
        starts, ends, lens = starts[nz], ends[nz], lens[nz]
    total = int(lens.sum())
    if total == 0:
        return np.zeros(0, dtype)
    out = np.ones(total, dtype)
    first = np.cumsum(lens) - lens
    jump = np.empty(len(starts), np.int64)
    jump[0] = starts[0]
    jump[1:] = starts[1:] - (ends[:-1] - 1)
    out[first] = jump
    np.cumsum(out, out=out)
    return out
