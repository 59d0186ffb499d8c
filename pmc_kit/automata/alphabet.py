"""Letters and guards over a small set of atomic propositions.

A *letter* over ``aps = (a0, ..., a{k-1})`` is an int in ``0 .. 2**k - 1``
whose bit ``i`` is set iff ``aps[i]`` is true.  A *guard* (a set of letters,
e.g. the label of an edge) is a Python int used as a bitset of ``2**k`` bits:
bit ``l`` is set iff letter ``l`` is in the set.  Guards are combined with
``& | ~`` (mask with :func:`full_guard`).  This representation is exact and
cheap for the alphabet sizes of this project (``k <= ~12``).
"""

from __future__ import annotations

from functools import lru_cache
from typing import Sequence

from ..errors import UnsupportedError

__all__ = [
    "MAX_APS",
    "full_guard",
    "ap_guard",
    "letter_of",
    "guard_letters",
    "disjoint_guards",
    "guard_cubes",
    "guard_to_text",
    "remap_guard",
]

#: Largest number of atomic propositions an automaton may have.
MAX_APS = 16


def _check_k(k: int) -> None:
    if k > MAX_APS:
        raise UnsupportedError(
            f"{k} atomic propositions: at most {MAX_APS} are supported by the automata layer")


@lru_cache(maxsize=None)
def full_guard(k: int) -> int:
    """The guard holding every letter over ``k`` propositions."""
    _check_k(k)
    return (1 << (1 << k)) - 1


@lru_cache(maxsize=None)
def ap_guard(k: int, i: int) -> int:
    """The guard of the letters in which proposition ``i`` (of ``k``) is true."""
    _check_k(k)
    # Block of 2**i ones preceded by 2**i zeros, repeated.
    width = 1 << i
    block = ((1 << width) - 1) << width
    n = 1 << k
    # doubling for speed
    g = block
    cur = 2 * width
    while cur < n:
        g |= g << cur
        cur *= 2
    return g & full_guard(k)


def letter_of(aps: Sequence[str], letter) -> int:
    """Convert a letter given as an int or as a collection of true AP names.

    Names not in ``aps`` are ignored (they do not influence the automaton).
    """
    if isinstance(letter, (int,)) and not isinstance(letter, bool):
        if letter < 0 or letter >= (1 << len(aps)):
            raise ValueError(f"letter {letter} out of range for {len(aps)} propositions")
        return letter
    if isinstance(letter, str):
        letter = (letter,)
    index = {a: i for i, a in enumerate(aps)}
    m = 0
    for name in letter:
        i = index.get(name)
        if i is not None:
            m |= 1 << i
    return m


def disjoint_guards(edges) -> bool:
    """Whether, for each state, the guards ``g`` of its edges ``edges[q] = [(g, ...), ...]``
    are pairwise disjoint (no letter leads to two edges)."""
    for es in edges:
        seen = 0
        for e in es:
            if seen & e[0]:
                return False
            seen |= e[0]
    return True


def guard_letters(g: int) -> list[int]:
    """The letters in guard ``g``, increasing."""
    out = []
    l = 0
    while g:
        if g & 1:
            out.append(l)
        g >>= 1
        l += 1
    return out


def _cubes(g: int, k: int) -> list[dict[int, bool]]:
    """A DNF (list of cubes var->value) of guard ``g`` over variables 0..k-1."""
    if g == 0:
        return []
    full = (1 << (1 << k)) - 1
    if g == full:
        return [{}]
    half = 1 << (k - 1)
    lo = g & ((1 << half) - 1)     # variable k-1 false
    hi = g >> half                 # variable k-1 true
    both = lo & hi
    out = _cubes(both, k - 1)
    for c in _cubes(lo & ~both, k - 1):
        # try to widen using the part already covered by 'both'
        c = dict(c)
        c[k - 1] = False
        out.append(c)
    for c in _cubes(hi & ~both, k - 1):
        c = dict(c)
        c[k - 1] = True
        out.append(c)
    return out


def _cube_guard(c: dict[int, bool], k: int) -> int:
    g = full_guard(k)
    for v, val in c.items():
        a = ap_guard(k, v)
        g &= a if val else ~a
    return g & full_guard(k)


def guard_cubes(g: int, k: int) -> list[dict[int, bool]]:
    """A small DNF of guard ``g``: list of cubes ``{ap_index: value}``.

    Shannon decomposition followed by a greedy widening of each cube
    (dropping literals while the cube stays inside ``g``) and removal of
    cubes covered by the others.
    """
    g &= full_guard(k)
    cubes = _cubes(g, k)
    widened = []
    for c in cubes:
        c = dict(c)
        for v in sorted(c):
            trial = dict(c)
            del trial[v]
            if _cube_guard(trial, k) & ~g == 0:
                c = trial
        widened.append(c)
    # remove cubes covered by the union of the others
    out = list(widened)
    i = 0
    while i < len(out):
        rest = 0
        for j, c in enumerate(out):
            if j != i:
                rest |= _cube_guard(c, k)
        if _cube_guard(out[i], k) & ~rest == 0:
            out.pop(i)
        else:
            i += 1
    # deterministic order
    out.sort(key=lambda c: (len(c), sorted(c.items())))
    return out


def guard_to_text(g: int, k: int, names: Sequence[str] | None = None,
                  *, and_="&", or_=" | ", not_="!", true="t", false="f") -> str:
    """Render a guard as a Boolean formula (HOA label syntax by default)."""
    cubes = guard_cubes(g, k)
    if not cubes:
        return false
    parts = []
    for c in cubes:
        if not c:
            return true
        lits = []
        for v in sorted(c):
            nm = str(v) if names is None else names[v]
            lits.append(nm if c[v] else not_ + nm)
        parts.append(and_.join(lits))
    if len(parts) > 1 and or_.strip() and any(and_ in p for p in parts):
        return or_.join(parts)
    return or_.join(parts)


def remap_guard(g: int, old_k: int, new_k: int, new_to_old: Sequence[int | None]) -> int:
    """Translate a guard to another AP order.

    ``new_to_old[j]`` is the index in the old AP list of new AP ``j`` (or None
    when the old automaton does not read it).  Every old AP must appear.
    """
    out = 0
    for L in range(1 << new_k):
        old = 0
        for j, o in enumerate(new_to_old):
            if o is not None and (L >> j) & 1:
                old |= 1 << o
        if (g >> old) & 1:
            out |= 1 << L
    return out
