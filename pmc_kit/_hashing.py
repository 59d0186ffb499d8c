"""Tables from ``int64`` keys to consecutive indices, vectorised over batches (numpy only).

Both number new keys ``0, 1, 2, ...`` in the order in which they are added, and
``get_or_add(keys, order)`` looks up or adds a batch of distinct keys at once:

* :class:`DirectTable` - an array over the whole key space (for small key spaces);
* :class:`HashTable` - open addressing with linear probing (any non-negative keys),
  doubled in size before a batch would fill more than half of it.
"""

from __future__ import annotations

import numpy as np

from ._arrays import ranks

__all__ = ["DirectTable", "HashTable"]


class DirectTable:
    """Key -> index for the keys ``0 .. space-1``, as one array."""

    def __init__(self, space: int):
        self.index = np.full(space, -1, dtype=np.int64)
        self.count = 0

    def get_or_add(self, keys: np.ndarray, order: np.ndarray | None = None
                   ) -> tuple[np.ndarray, np.ndarray]:
        """``keys`` unique; returns (indices, is_new). New keys get consecutive
        indices in the order of ``order`` (default: the order of ``keys``)."""
        idx = self.index[keys]
        new = idx < 0
        nn = int(new.sum())
        if nn:
            ids = np.arange(self.count, self.count + nn, dtype=np.int64)
            if order is not None:
                ids = self.count + ranks(order[new])
            self.index[keys[new]] = ids
            idx[new] = ids
            self.count += nn
        return idx, new


class HashTable:
    """Key -> index for non-negative keys: open addressing with linear probing,
    vectorised over a batch of keys."""

    _MUL = np.uint64(0x9E3779B97F4A7C15)

    def __init__(self, capacity_bits: int = 16):
        self.bits = capacity_bits
        self.keys = np.full(1 << self.bits, -1, dtype=np.int64)
        self.vals = np.zeros(1 << self.bits, dtype=np.int64)
        self.count = 0

    def _slots(self, keys):
        with np.errstate(over="ignore"):
            h = (keys.astype(np.uint64) * self._MUL) >> np.uint64(64 - self.bits)
        return h.astype(np.int64)

    def _insert(self, keys, vals=None, order=None):
        """Find or insert keys; returns (indices, is_new)."""
        n = len(keys)
        res = np.empty(n, dtype=np.int64)
        is_new = np.zeros(n, dtype=bool)
        won_slot = np.empty(n, dtype=np.int64)
        mask = (1 << self.bits) - 1
        slot = self._slots(keys)
        pending = np.arange(n)
        tk, tv = self.keys, self.vals
        while pending.size:
            s = slot[pending]
            kp = keys[pending]
            cur = tk[s]
            found = cur == kp
            if found.any():
                res[pending[found]] = tv[s[found]]
            empty = cur == -1
            if empty.any():
                es = s[empty]
                tk[es] = kp[empty]
                won = tk[es] == kp[empty]
                w = pending[empty][won]
                is_new[w] = True
                won_slot[w] = es[won]
            else:
                won = np.zeros(0, bool)
            done = found.copy()
            if empty.any():
                done[np.flatnonzero(empty)[won]] = True
            rest = pending[~done]
            slot[rest] = (slot[rest] + 1) & mask
            pending = rest
        new_idx = np.flatnonzero(is_new)
        if vals is not None:
            ids = vals[new_idx]
        elif order is not None:
            ids = self.count + ranks(order[new_idx])
        else:
            ids = np.arange(self.count, self.count + len(new_idx), dtype=np.int64)
        tv[won_slot[new_idx]] = ids
        res[new_idx] = ids
        self.count += len(new_idx)
        return res, is_new

    def get_or_add(self, keys: np.ndarray, order: np.ndarray | None = None
                   ) -> tuple[np.ndarray, np.ndarray]:
        """As :meth:`DirectTable.get_or_add`."""
        while (self.count + len(keys)) * 2 > (1 << self.bits):
            old_k, old_v = self.keys, self.vals
            used = old_k >= 0
            self.bits += 1
            self.keys = np.full(1 << self.bits, -1, dtype=np.int64)
            self.vals = np.zeros(1 << self.bits, dtype=np.int64)
            cnt = self.count
            self.count = 0
            self._insert(old_k[used], old_v[used])
            self.count = cnt
        return self._insert(keys, order=order)
