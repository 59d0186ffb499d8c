"""Emerson-Lei acceptance conditions (as in HOA v1) and their Rabin form.

An :class:`Acceptance` is a positive Boolean formula over atoms ``Fin(s)`` ("set ``s``
is visited finitely often") and ``Inf(s)`` ("infinitely often") on the acceptance sets
``0 .. num_sets - 1``; ``Fin(!s)`` / ``Inf(!s)`` refer to the complement of set ``s``.
An automaton carries *marks* (the sets of a state or an edge) and accepts a run iff
the formula holds for the marks the run sees infinitely often.

Rabin form: :meth:`Acceptance.dnf` gives the disjunctive normal form, one disjunct
``Fin(a) & Fin(b) & ... & Inf(c) & Inf(d) & ...`` per Rabin pair (the ``Fin`` atoms are
united into ``Fin``; several ``Inf`` atoms are degeneralised by a round-robin counter,
:func:`advance_counters`); :func:`pair_membership` says to which ``Fin`` / ``Inf`` sets
of those pairs a state with given marks belongs.  :func:`rabin_marks` encodes the
pairs of a DRA as marks (``Fin_i`` = set ``2i``, ``Inf_i`` = set ``2i + 1``) for
:meth:`Acceptance.rabin`.
"""

from __future__ import annotations

__all__ = ["Acceptance", "advance_counters", "holds", "pair_membership", "rabin_marks"]

_TRUE = ("t",)
_FALSE = ("f",)


class Acceptance:
    """An Emerson-Lei acceptance condition over ``num_sets`` acceptance sets.

    ``formula`` is a tree of tuples: ``("t",)``, ``("f",)``, ``("Fin", s, negated)``,
    ``("Inf", s, negated)``, ``("&", a, b)``, ``("|", a, b)``.  ``&`` and ``|`` drop a
    ``t`` / ``f`` operand (and ``f & x`` is ``f``); otherwise they build the tree as
    written, so that the order of the disjuncts of :meth:`dnf` follows the formula.
    """

    __slots__ = ("num_sets", "formula")

    def __init__(self, num_sets: int, formula: tuple = _TRUE):
        self.num_sets = int(num_sets)
        self.formula = formula

    def __repr__(self) -> str:
        return f"Acceptance({self.num_sets}, {self.formula!r})"

    def __eq__(self, other) -> bool:
        return (isinstance(other, Acceptance) and self.num_sets == other.num_sets
                and self.formula == other.formula)

    def __hash__(self) -> int:
        return hash((self.num_sets, self.formula))

    # ------------------------------------------------------------ building
    def __and__(self, other: "Acceptance") -> "Acceptance":
        n = max(self.num_sets, other.num_sets)
        a, b = self.formula, other.formula
        if _FALSE in (a, b):
            return Acceptance(n, _FALSE)
        if a == _TRUE:
            return Acceptance(n, b)
        if b == _TRUE:
            return Acceptance(n, a)
        return Acceptance(n, ("&", a, b))

    def __or__(self, other: "Acceptance") -> "Acceptance":
        n = max(self.num_sets, other.num_sets)
        a, b = self.formula, other.formula
        if a == _FALSE:
            return Acceptance(n, b)
        if b == _FALSE:
            return Acceptance(n, a)
        return Acceptance(n, ("|", a, b))

    @classmethod
    def fin(cls, s: int) -> "Acceptance":
        return cls(s + 1, ("Fin", s, False))

    @classmethod
    def inf(cls, s: int) -> "Acceptance":
        return cls(s + 1, ("Inf", s, False))

    @classmethod
    def rabin(cls, pairs: int, offset: int = 0) -> "Acceptance":
        """``(Fin(o) & Inf(o+1)) | (Fin(o+2) & Inf(o+3)) | ...`` with ``o = offset``
        (``f`` for no pair)."""
        acc = cls(offset + 2 * pairs, _FALSE)
        for i in range(pairs):
            acc = acc | (cls.fin(offset + 2 * i) & cls.inf(offset + 2 * i + 1))
        return acc

    @classmethod
    def generalized_buchi(cls, m: int) -> "Acceptance":
        """``Inf(0) & ... & Inf(m-1)`` (``t`` for ``m = 0``)."""
        acc = cls(m, _TRUE)
        for i in range(m):
            acc = acc & cls.inf(i)
        return acc

    def complement(self) -> "Acceptance":
        """The dual condition (``Fin`` and ``Inf``, ``&`` and ``|``, ``t`` and ``f``
        exchanged): it holds exactly when this one does not."""
        def neg(e):
            op = e[0]
            if op == "t":
                return _FALSE
            if op == "f":
                return _TRUE
            if op in ("Fin", "Inf"):
                return ("Inf" if op == "Fin" else "Fin", e[1], e[2])
            return ("|" if op == "&" else "&", neg(e[1]), neg(e[2]))
        return Acceptance(self.num_sets, neg(self.formula))

    # ------------------------------------------------------------- queries
    def is_generalized_buchi(self) -> bool:
        """Whether the formula is ``t`` or a conjunction of plain ``Inf`` atoms."""
        def gb(e):
            op = e[0]
            if op == "t":
                return True
            if op == "Inf":
                return not e[2]
            return op == "&" and gb(e[1]) and gb(e[2])
        return gb(self.formula)

    def inf_sets(self) -> list[int]:
        """The sets of the ``Inf`` atoms of a generalised Büchi condition, sorted."""
        out: list[int] = []

        def walk(e):
            if e[0] == "Inf":
                out.append(e[1])
            elif e[0] == "&":
                walk(e[1])
                walk(e[2])
        walk(self.formula)
        return sorted(set(out))

    def dnf(self, *, simplify: bool = False) -> list[tuple[tuple, tuple]]:
        """The disjunctive normal form: a list of ``(fin_atoms, inf_atoms)``, atoms
        ``(set, negated)``, sorted and without repeats inside a disjunct.

        ``simplify=True`` also drops repeated disjuncts, contradictory ones (``Fin(x) &
        Inf(x)``) and those implied by another disjunct.
        """
        d = _dnf(self.formula)
        return _simplify_dnf(d) if simplify else d


def _dnf(e) -> list[tuple[tuple, tuple]]:
    op = e[0]
    if op == "t":
        return [((), ())]
    if op == "f":
        return []
    if op == "Fin":
        return [(((e[1], e[2]),), ())]
    if op == "Inf":
        return [((), ((e[1], e[2]),))]
    if op == "|":
        return _dnf(e[1]) + _dnf(e[2])
    out = []
    for f1, i1 in _dnf(e[1]):
        for f2, i2 in _dnf(e[2]):
            out.append((tuple(sorted(set(f1 + f2))), tuple(sorted(set(i1 + i2)))))
    return out


def _simplify_dnf(d):
    d = list(dict.fromkeys(d))
    out = []
    for i, (f, inf) in enumerate(d):
        # contradictory: Fin(x) & Inf(x)
        if any((s, neg) in inf for s, neg in f):
            continue
        sf, si = set(f), set(inf)
        dominated = False
        for j, (f2, i2) in enumerate(d):
            if j != i and set(f2) <= sf and set(i2) <= si and (set(f2), set(i2)) != (sf, si):
                dominated = True
                break
        if not dominated:
            out.append((f, inf))
    return out


def holds(atom: tuple, marks: frozenset) -> bool:
    """Whether the set of atom ``(set, negated)`` contains an element with ``marks``."""
    s, neg = atom
    return (s in marks) != neg


def advance_counters(multi, dnf, ctr, test):
    """Degeneralisation counters: for each disjunct ``dnf[di]`` in ``multi`` (several Inf
    atoms), move its counter past the Inf atoms that pass ``test``; a counter that passes the
    last atom wraps to 0.  Returns the new counters and the set of wrapped disjuncts."""
    nctr = []
    wrapped = []
    for j, di in enumerate(multi):
        infs = dnf[di][1]
        c = ctr[j]
        while c < len(infs) and test(infs[c]):
            c += 1
        if c == len(infs):
            wrapped.append(di)
            c = 0
        nctr.append(c)
    return tuple(nctr), frozenset(wrapped)


def pair_membership(dnf, marks: frozenset, wrapped: frozenset = frozenset()):
    """``(in_fin, in_inf)``: per disjunct of ``dnf`` (one Rabin pair each), whether a
    state with ``marks`` is in the pair's ``Fin`` (some ``Fin`` atom holds) and in its
    ``Inf`` (no ``Inf`` atom: always; one: the atom holds; several: the disjunct's
    degeneralisation counter has just wrapped, i.e. is in ``wrapped``)."""
    in_fin = [any(holds(a, marks) for a in fins) for fins, _ in dnf]
    in_inf = [True if not infs else (holds(infs[0], marks) if len(infs) == 1
                                     else di in wrapped)
              for di, (_, infs) in enumerate(dnf)]
    return in_fin, in_inf


def rabin_marks(dra, offset: int = 0) -> list[frozenset]:
    """Per state of a DRA, the marks of its Rabin pairs: set ``offset + 2i`` for
    ``Fin_i``, ``offset + 2i + 1`` for ``Inf_i`` (the sets of :meth:`Acceptance.rabin`)."""
    out = []
    for q in range(dra.fin.shape[1]):
        s = set()
        for i in range(dra.fin.shape[0]):
            if dra.fin[i, q]:
                s.add(offset + 2 * i)
            if dra.inf[i, q]:
                s.add(offset + 2 * i + 1)
        out.append(frozenset(s))
    return out
