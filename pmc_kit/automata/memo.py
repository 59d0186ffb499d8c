"""A bounded memo of automaton reductions, keyed by the automaton's content.

The translation reduces the same small automata many times (an automaton that is
already minimal is minimised again after a product, a complement or a change of AP
order, and :meth:`~pmc_kit.automata.DRA.minimize` normalises its own output once more).
:data:`REDUCTIONS` remembers the results of such reductions ``DRA -> DRA`` that depend
only on the automaton's content (APs, table, initial state, marks), not on its identity
or name, and returns a new automaton sharing the read-only arrays of the first result,
named like the argument.  The least recently used entries are dropped beyond
:attr:`ReductionMemo.max_bytes`.
"""

from __future__ import annotations

import threading
from collections import OrderedDict

__all__ = ["ReductionMemo", "REDUCTIONS"]


class ReductionMemo:
    """Results of reductions of small automata, least recently used dropped first.

    Parameters
    ----------
    max_bytes : int
        Bytes the entries may hold together (at least one entry is kept).
    max_entries : int
        Only automata whose table has at most this many entries are remembered
        (a negative number remembers none).

    Examples
    --------
    >>> from pmc_kit.automata.memo import ReductionMemo
    >>> memo = ReductionMemo(max_bytes=1 << 20, max_entries=1 << 12)
    >>> memo.held, len(memo)
    (0, 0)
    """

    def __init__(self, max_bytes: int = 8 << 20, max_entries: int = 1 << 12):
        self.max_bytes = max_bytes
        self.max_entries = max_entries
        self.held = 0
        self._entries: OrderedDict[tuple, tuple] = OrderedDict()
        self._lock = threading.Lock()

    def __len__(self) -> int:
        return len(self._entries)

    def sizes(self) -> list[int]:
        """The bytes held by each entry."""
        with self._lock:
            return [size for _, size in self._entries.values()]

    def clear(self) -> None:
        """Forget every entry."""
        with self._lock:
            self._entries.clear()
            self.held = 0

    def reduction(self, method):
        """Decorate a method ``DRA -> DRA`` so that its results are remembered."""
        tag = method.__name__

        def wrapper(dra):
            d = dra.delta
            if d.size > self.max_entries:
                return method(dra)
            key = (tag, dra.aps, dra.init, d.shape, d.tobytes(), dra.fin.shape,
                   dra.fin.tobytes(), dra.inf.tobytes())
            with self._lock:
                entry = self._entries.get(key)
                if entry is not None:
                    self._entries.move_to_end(key)
            if entry is None:
                r = method(dra)
                size = (len(key[4]) + len(key[6]) + len(key[7]) + r.delta.nbytes
                        + r.fin.nbytes + r.inf.nbytes + 256)
                entry = ((r.aps, r.delta, r.init, r.fin, r.inf), size)
                with self._lock:
                    if key not in self._entries:
                        self._entries[key] = entry
                        self.held += size
                        while self.held > self.max_bytes and len(self._entries) > 1:
                            self.held -= self._entries.popitem(last=False)[1][1]
            return type(dra).shared(*entry[0], dra.name)

        wrapper.__name__ = method.__name__
        wrapper.__qualname__ = method.__qualname__
        wrapper.__doc__ = method.__doc__
        wrapper.__wrapped__ = method
        return wrapper


#: The memo the automaton reductions use.
REDUCTIONS = ReductionMemo()
