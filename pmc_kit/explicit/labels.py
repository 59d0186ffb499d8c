"""Label masks computed on first use.

A :class:`LazyLabels` knows its label names up front and computes the mask of a
name the first time it is read (then keeps it).  :class:`~pmc_kit.explicit.mdp.SparseMDP`
keeps such a mapping as it is, so labels that are costly to compute (for example the
states of accepting end components of a product) cost nothing until asked for.
"""

from __future__ import annotations

from typing import Callable, Iterator, Mapping

import numpy as np

from ..errors import ModelError

__all__ = ["LazyLabels"]


class LazyLabels(Mapping):
    """A read-only mapping ``name -> bool[n]`` whose masks are made on first access.

    Parameters
    ----------
    num_states : int
        ``n``, the length of every mask.
    makers : mapping
        ``name -> callable()`` returning the mask of that label (anything
        convertible to ``bool[n]``).  Names keep the mapping's order.

    Examples
    --------
    >>> import numpy as np
    >>> calls = []
    >>> lab = LazyLabels(3, {"a": lambda: calls.append("a") or [True, False, True]})
    >>> list(lab), calls
    (['a'], [])
    >>> lab["a"].tolist(), lab["a"].tolist(), calls
    ([True, False, True], [True, False, True], ['a'])
    """

    __slots__ = ("num_states", "_makers", "_masks")

    def __init__(self, num_states: int, makers: Mapping[str, Callable[[], object]]):
        self.num_states = int(num_states)
        self._makers = dict(makers)
        self._masks: dict[str, np.ndarray] = {}

    def __getitem__(self, name: str) -> np.ndarray:
        m = self._masks.get(name)
        if m is None:
            make = self._makers[name]  # KeyError for an unknown name, as a dict
            m = np.array(make(), dtype=bool)
            if m.shape != (self.num_states,):
                raise ModelError(f"label {name!r}: mask has shape {m.shape}, "
                                 f"expected ({self.num_states},)")
            m.flags.writeable = False
            self._masks[name] = m
        return m

    def __iter__(self) -> Iterator[str]:
        return iter(self._makers)

    def __len__(self) -> int:
        return len(self._makers)

    def __contains__(self, name) -> bool:
        return name in self._makers

    def computed(self) -> list[str]:
        """The names whose masks have been made so far."""
        return [k for k in self._makers if k in self._masks]

    def __repr__(self) -> str:
        return f"LazyLabels({list(self._makers)})"

    def __reduce__(self):  # pickled as the plain dict of all masks
        return dict, (dict(self.items()),)
