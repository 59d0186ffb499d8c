"""Array helpers of the graph algorithms: masks, prefix counts, segment reductions.

A *segment* is a range ``ptr[i]:ptr[i+1]`` of a flat array (the entries of a choice,
the choices of a state); the reductions below work on all segments at once.
"""

from __future__ import annotations

import numpy as np

from .._arrays import unique

__all__ = ["as_mask", "prefix_counts", "segment_any", "segment_all", "relabel_by_min_state",
           "distinct"]


def as_mask(x, size: int, default: bool) -> np.ndarray:
    """``bool[size]`` from a mask, an index array or ``None`` (all ``default``)."""
    if x is None:
        return np.full(size, default, dtype=bool)
    x = np.asarray(x)
    if x.dtype != bool:
        m = np.zeros(size, dtype=bool)
        m[x.astype(np.int64)] = True
        return m
    if x.shape != (size,):
        raise ValueError(f"mask has shape {x.shape}, expected ({size},)")
    return x


def prefix_counts(values: np.ndarray) -> np.ndarray:
    """``cs[i] = count_nonzero(values[:i])`` (length ``len(values) + 1``), int32 when it fits."""
    dt = np.int32 if len(values) < 2**31 - 1 else np.int64
    cs = np.zeros(len(values) + 1, dt)
    np.cumsum(values, out=cs[1:], dtype=dt)
    return cs


def segment_any(values: np.ndarray, ptr: np.ndarray) -> np.ndarray:
    """``any(values[ptr[i]:ptr[i+1]])`` for every segment (empty segments give False)."""
    cs = prefix_counts(values)
    return cs[ptr[1:]] > cs[ptr[:-1]]


def segment_all(values: np.ndarray, ptr: np.ndarray) -> np.ndarray:
    """``all(values[ptr[i]:ptr[i+1]])`` for every segment (empty segments give True)."""
    return ~segment_any(~values, ptr)


def relabel_by_min_state(labels: np.ndarray, valid: np.ndarray) -> tuple[int, np.ndarray]:
    """Renumber the labels of the ``valid`` states ``0..k-1`` in the order of their
    smallest state; ``-1`` for the others.  Returns ``(k, int32[n])``."""
    out = np.full(len(labels), -1, dtype=np.int32)
    idx = np.flatnonzero(valid)
    if idx.size == 0:
        return 0, out
    uniq, first, inv = unique(labels[idx], return_index=True, return_inverse=True)
    rank = np.empty(len(uniq), np.int32)
    rank[np.argsort(first, kind="stable")] = np.arange(len(uniq), dtype=np.int32)
    out[idx] = rank[inv]
    return len(uniq), out


def distinct(x: np.ndarray, stamp: np.ndarray) -> np.ndarray:
    """The distinct values of ``x`` (in the order of their last occurrence), without a
    sort: ``stamp`` is a scratch array indexed by the values."""
    if x.size <= 1:
        return x
    pos = np.arange(x.size, dtype=np.int64)
    stamp[x] = pos
    return x[stamp[x] == pos]
