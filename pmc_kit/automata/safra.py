"""Determinisation of Büchi automata into deterministic Rabin automata.

Three constructions, chosen by :func:`determinize`:

* **deterministic input** (:func:`dba_to_dra`): a deterministic TGBA is
  degeneralised and used as is; the state remembers whether the last edge
  was accepting (state-based Büchi = one Rabin pair with empty Fin).
* **weak input** (:func:`weak_to_dra`): when every SCC of the automaton is
  either rejecting or inherently accepting (every cycle accepting), the
  language is accepted by the co-Büchi condition "eventually stay in an
  accepting SCC", which is determinised by the breakpoint construction of
  Miyano & Hayashi (TCS 32, 1984): states ``(S, B)`` where ``S`` is the
  subset of reachable states and ``B ⊆ S`` the runs that stayed in the
  accepting region since the last breakpoint; one Rabin pair with
  ``Fin = breakpoints``, ``Inf = all``.
* **general input** (:func:`safra`): Safra's construction (S. Safra, "On the
  complexity of omega-automata", FOCS 1988), adapted to
  *transition-based* Büchi input.  A state is an ordered tree of nodes
  (name, label ⊆ NBA states, marked); one step on letter ``a``:

  1. every node's label is replaced by its ``a``-successors, and every node
     whose accepting ``a``-successors are non-empty gets a new youngest
     child labelled with them (the transition-based version of "spawn a
     child for ``label ∩ F``"; with state-based input it is exactly Safra's
     step 2 followed by step 3);
  2. horizontal merge: a state kept by an older branch is removed from the
     younger ones;
  3. nodes with an empty label are removed;
  4. vertical merge: a node whose label equals the union of its children's
     labels loses all its descendants and is marked.

  Two naming schemes are implemented (``compact=``):

  - *classic* (Safra 1988): new nodes take the smallest name not used in
    the *previous* tree, so a removed name is absent from at least one
    tree; the Rabin pair of name ``i`` is ``Fin_i = {trees without i}``,
    ``Inf_i = {trees where i is marked}`` (state-based, as in Safra's paper);
  - *compact* (N. Piterman, "From nondeterministic Büchi and Streett
    automata to deterministic parity automata", LICS 2006 / LMCS 2007):
    names are ``1..k`` in age order and are compacted after every step;
    the step gets the priority ``2i - 1`` when the smallest event is the
    removal of name ``i`` and ``2i`` when it is the marking of ``i`` (min
    parity, even accepting).  Our output is state-based, so the priority of
    the incoming step is kept in the state, and the parity condition is
    written as the Rabin chain ``Fin_i = {p < 2i}``, ``Inf_i = {p = 2i}``.

  :func:`determinize` runs the compact variant and then the classic one with
  a budget, and keeps the smaller result.

  Deviations from the papers: the transition-based spawning above; a
  simulation-based horizontal merge (a state directly simulated by a state
  of an older branch is dropped like an identical one, in the spirit of the
  simulation optimisations of Spot's determinisation and of Löding &
  Pirogov 2019); letters are explored by *class* (letters with the same
  successors for every state in the root are handled once); the result is
  minimised by :meth:`pmc_kit.automata.dra.DRA.minimize` (bisimulation
  quotient, SCC normalisation of the pairs, merging of pairs with disjoint
  support).
"""

from __future__ import annotations

import time
from typing import Callable

import numpy as np

from ..errors import LimitExceeded
from .alphabet import guard_letters
from .acceptance import Acceptance
from .dra import DRA
from .emptiness import accepting_cycle_states
from .marks import edges_to_dra
from .nba import NBA

__all__ = ["determinize", "safra", "dba_to_dra", "weak_to_dra", "SafraLimits"]


class SafraLimits:
    """Size/time limits shared by the constructions."""

    def __init__(self, max_states: int | None = None, deadline: float | None = None,
                 progress: Callable[[int], None] | None = None):
        self.max_states = max_states
        self.deadline = deadline
        self.progress = progress

    def check(self, n: int, what: str) -> None:
        if self.max_states is not None and n > self.max_states:
            raise LimitExceeded(f"{what} exceeded the limit of {self.max_states} states")
        if self.deadline is not None and time.monotonic() > self.deadline:
            raise LimitExceeded(f"{what} exceeded the time limit ({n} states so far)")
        if n % 64 == 0 and self.progress is not None:
            self.progress(n)


def _succ_tables(aut: NBA, limits: "SafraLimits | None" = None):
    """Per state and letter: bitsets of all successors / accepting successors."""
    n = aut.num_states
    if limits is not None and limits.max_states is not None and n > limits.max_states:
        raise LimitExceeded(f"the Büchi automaton has {n} states, more than the limit "
                            f"of {limits.max_states}")
    L = 1 << len(aut.aps)
    succ = [[0] * L for _ in range(n)]
    sacc = [[0] * L for _ in range(n)]
    for q, es in enumerate(aut.edges):
        if limits is not None and limits.deadline is not None and \
                time.monotonic() > limits.deadline:
            raise LimitExceeded("determinisation exceeded the time limit")
        sq, aq = succ[q], sacc[q]
        for g, d, a in es:
            bit = 1 << d
            l = 0
            while g:
                if g & 1:
                    sq[l] |= bit
                    if a:
                        aq[l] |= bit
                g >>= 1
                l += 1
    return succ, sacc


def _letter_classes(succ, sacc, n, L) -> np.ndarray:
    """``cls[q, l]``: id of the (succ, acc-succ) pair of state q on letter l."""
    rows = []
    for q in range(n):
        ids: dict[tuple[int, int], int] = {}
        sq, aq = succ[q], sacc[q]
        rows.append([ids.setdefault((sq[l], aq[l]), len(ids)) for l in range(L)])
    if not rows:
        return np.zeros((1, L), dtype=np.int64)
    return np.array(rows, dtype=np.int64)


# the set bits of a state set, increasing: the same as the letters of a guard
_bits = guard_letters


def _letter_groups(cls: np.ndarray, states: list[int], L: int) -> list[tuple[int, np.ndarray]]:
    """Group the letters that behave alike on ``states``: (representative, letters)."""
    if not states:
        return [(0, np.arange(L))]
    # letters with equal columns of cls[states], the groups in increasing
    # lexicographic order of their columns, each with its smallest letter
    groups: dict[tuple, list[int]] = {}
    for l, col in enumerate(zip(*cls[states].tolist())):
        g = groups.get(col)
        if g is None:
            groups[col] = [l]
        else:
            g.append(l)
    return [(g[0], np.array(g, dtype=np.intp)) for _, g in sorted(groups.items())]


def _finish(aps, trans: list[np.ndarray], fin_rows, inf_rows, nstates) -> DRA:
    delta = np.vstack(trans).astype(np.int32) if trans else np.zeros((0, 1 << len(aps)), np.int32)
    return DRA(aps, delta, 0, fin_rows, inf_rows).minimize()


# ------------------------------------------------------------ deterministic
def dba_to_dra(aut: NBA, limits: SafraLimits | None = None) -> DRA:
    """A DRA for a deterministic TGBA (degeneralised, accepting flag in the state)."""
    limits = limits or SafraLimits()
    if not aut.is_deterministic():
        raise ValueError("dba_to_dra needs a deterministic automaton")
    b = aut.degeneralize()
    L = 1 << len(b.aps)
    if not b.init:
        return DRA(b.aps, np.zeros((1, L), np.int32), 0, np.zeros((0, 1), bool),
                   np.zeros((0, 1), bool))
    succ, sacc = _succ_tables(b, limits)
    index = {(b.init[0], 0): 0}
    order = [(b.init[0], 0)]
    rows = []
    SINK = (-1, 0)
    i = 0
    while i < len(order):
        q, _ = order[i]
        i += 1
        row = np.zeros(L, dtype=np.int64)
        for l in range(L):
            if q < 0:
                key = SINK
            else:
                s = succ[q][l]
                if not s:
                    key = SINK
                else:
                    d = s.bit_length() - 1
                    key = (d, 1 if sacc[q][l] else 0)
            j = index.get(key)
            if j is None:
                j = index[key] = len(order)
                order.append(key)
                limits.check(len(order), "determinisation")
            row[l] = j
        rows.append(row)
    inf = np.array([[flag == 1 and q >= 0 for q, flag in order]])
    fin = np.zeros_like(inf)
    return _finish(b.aps, rows, fin, inf, len(order))


# ------------------------------------------------------------------- weak
def weak_to_dra(aut: NBA, limits: SafraLimits | None = None) -> DRA:
    """Breakpoint (Miyano-Hayashi) construction for a weak TGBA."""
    limits = limits or SafraLimits()
    kinds = aut.scc_kinds()
    if (kinds == 3).any():
        raise ValueError("weak_to_dra needs a weak automaton")
    L = 1 << len(aut.aps)
    A = 0
    for q in range(aut.num_states):
        if kinds[q] == 2:
            A |= 1 << q
    succ, _ = _succ_tables(aut, limits)
    n = aut.num_states
    cls = _letter_classes(succ, [[0] * L for _ in range(n)], n, L)
    S0 = 0
    for q in aut.init:
        S0 |= 1 << q
    # States (S, B) with B ⊆ S ∩ A; B = ∅ is the breakpoint (Fin).  From a
    # breakpoint the next B is succ(S) ∩ A, so runs are tracked one step
    # after the breakpoint and no extra flag is needed in the state.
    start = (S0, S0 & A)
    index = {start: 0}
    order = [start]
    rows = []
    memo: dict[tuple[int, int], int] = {}

    def post(S, l):
        key = (S, l)
        r = memo.get(key)
        if r is None:
            r = 0
            for q in _bits(S):
                r |= succ[q][l]
            memo[key] = r
        return r
    i = 0
    while i < len(order):
        S, B = order[i]
        i += 1
        row = np.zeros(L, dtype=np.int64)
        for rep, letters in _letter_groups(cls, _bits(S), L):
            S2 = post(S, rep)
            B2 = (post(B, rep) if B else S2) & A
            key = (S2, B2)
            j = index.get(key)
            if j is None:
                j = index[key] = len(order)
                order.append(key)
                limits.check(len(order), "determinisation")
            row[letters] = j
        rows.append(row)
    fin = np.array([[B == 0 for _, B in order]])
    inf = np.ones_like(fin)
    return _finish(aut.aps, rows, fin, inf, len(order))


def _dcw_included(d1: DRA, d2: DRA) -> bool:
    """L(d1) ⊆ L(d2) for one-pair DRAs with ``Inf = all`` (co-Büchi) over the same APs."""
    from .graph import nontrivial_sccs, scc_labels
    f1, f2 = d1.fin[0], d2.fin[0]
    L = d1.num_letters
    index = {(d1.init, d2.init): 0}
    order = [(d1.init, d2.init)]
    src, dst = [], []
    i = 0
    while i < len(order):
        a, b = order[i]
        for l in range(L):
            key = (int(d1.delta[a, l]), int(d2.delta[b, l]))
            j = index.get(key)
            if j is None:
                j = index[key] = len(order)
                order.append(key)
            if not f1[a] and not f1[key[0]]:
                src.append(i)
                dst.append(j)
        i += 1
    n = len(order)
    if not src:
        return True
    lab = scc_labels(n, src, dst)
    cyc = nontrivial_sccs(n, src, dst, lab)
    bad = set()
    for s, (a, b) in enumerate(order):
        if cyc[s] and f2[b]:
            bad.add(int(lab[s]))
    return not bad


def _as_dcw(d: DRA) -> DRA | None:
    """``d`` as a one-pair DRA with Inf = all, when it is one (or has no pair)."""
    if d.num_pairs == 0:
        return DRA(d.aps, d.delta, d.init, np.ones((1, d.num_states), bool),
                   np.ones((1, d.num_states), bool))
    if d.num_pairs == 1:
        good = accepting_cycle_states(d, 0)
        # co-Büchi iff every cycle avoiding Fin is accepting: Inf can be widened
        # to all states outside Fin when no Fin-free cycle misses Inf
        widened = DRA(d.aps, d.delta, d.init, d.fin | ~good, np.ones_like(d.inf))
        return widened
    return None


def weak_powerset_to_dra(aut: NBA, reference: DRA,
                         limits: SafraLimits | None = None) -> DRA | None:
    """Powerset construction with SCC-wise acceptance (for obligation languages,
    Dax, Eisinger & Klaedtke, ATVA 2007).  The result is returned only if it is
    equivalent to ``reference`` (a co-Büchi DRA for the same language)."""
    limits = limits or SafraLimits()
    L = 1 << len(aut.aps)
    succ, _ = _succ_tables(aut, limits)
    n = aut.num_states
    cls = _letter_classes(succ, [[0] * L for _ in range(n)], n, L)
    S0 = 0
    for q in aut.init:
        S0 |= 1 << q
    index = {S0: 0}
    order = [S0]
    rows = []
    while len(rows) < len(order):
        S = order[len(rows)]
        row = np.zeros(L, dtype=np.int64)
        for rep, letters in _letter_groups(cls, _bits(S), L):
            S2 = 0
            for q in _bits(S):
                S2 |= succ[q][rep]
            j = index.get(S2)
            if j is None:
                j = index[S2] = len(order)
                order.append(S2)
                limits.check(len(order), "powerset construction")
            row[letters] = j
        rows.append(row)
    delta = np.vstack(rows)
    N = len(order)
    from .graph import nontrivial_sccs, scc_labels
    src = np.repeat(np.arange(N), L)
    dst = delta.reshape(-1)
    lab = scc_labels(N, src, dst)
    cyc = nontrivial_sccs(N, src, dst, lab)
    accepting = np.zeros(N, dtype=bool)
    decided: dict[int, bool] = {}
    for s in range(N):
        if not cyc[s]:
            continue
        c = int(lab[s])
        if c not in decided:
            # a cycle from s back to s inside the SCC (BFS)
            prev = {s: None}
            queue = [s]
            found = None
            k = 0
            while k < len(queue) and found is None:
                u = queue[k]
                k += 1
                for l in range(L):
                    v = int(delta[u, l])
                    if lab[v] != c:
                        continue
                    if v == s:
                        found = (u, l)
                        break
                    if v not in prev:
                        prev[v] = (u, l)
                        queue.append(v)
            word = [found[1]]
            u = found[0]
            while u != s:
                pu, pl = prev[u]
                word.append(pl)
                u = pu
            word.reverse()
            start = NBA(aut.aps, aut.num_states, _bits(order[s]), aut.edges, aut.num_acc)
            decided[c] = start.accepts([], word)
        accepting[s] = decided[c]
    cand = DRA(aut.aps, delta, 0, ~accepting[None, :], np.ones((1, N), bool)).minimize()
    cw = _as_dcw(cand)
    rw = _as_dcw(reference)
    if cw is None or rw is None:
        return None
    if _dcw_included(cw, rw) and _dcw_included(rw, cw):
        return cand
    return None


# ------------------------------------------------------------------- Safra
class _Node:
    __slots__ = ("name", "label", "children", "marked")

    def __init__(self, name, label, children=None, marked=False):
        self.name = name
        self.label = label
        self.children = children if children is not None else []
        self.marked = marked


def _encode(node: _Node) -> tuple:
    return (node.name, node.label, node.marked, tuple(_encode(c) for c in node.children))


def _decode(t: tuple) -> _Node:
    return _Node(t[0], t[1], [_decode(c) for c in t[3]], False)


def _names(t: tuple, out: set) -> set:
    out.add(t[0])
    for c in t[3]:
        _names(c, out)
    return out


def _marks(t: tuple, out: dict) -> dict:
    out[t[0]] = t[2]
    for c in t[3]:
        _marks(c, out)
    return out


def safra(aut: NBA, limits: SafraLimits | None = None, *, use_simulation: bool = True,
          compact: bool = False) -> DRA:
    """Safra's determinisation of a (generalised) Büchi automaton (see module doc)."""
    limits = limits or SafraLimits()
    b = aut.degeneralize() if aut.num_acc != 1 else aut
    L = 1 << len(b.aps)
    n = b.num_states
    if not b.init:
        return DRA(b.aps, np.zeros((1, L), np.int32), 0, np.zeros((0, 1), bool),
                   np.zeros((0, 1), bool))
    succ, sacc = _succ_tables(b, limits)
    cls = _letter_classes(succ, sacc, n, L)
    # below[r]: states directly simulated by r (r != q); used in the
    # horizontal merge: a state simulated by a state of an older branch is
    # dropped from the younger branch (as an identical state would be)
    below = [0] * n
    if use_simulation and 1 < n <= 300:
        sim = b.direct_simulation().tolist()
        for r in range(n):
            for q in range(n):
                if q != r and sim[q][r] and not sim[r][q]:
                    below[r] |= 1 << q
    any_below = any(below)

    def close(S: int) -> int:
        if not any_below:
            return S
        out = S
        for r in _bits(S):
            out |= below[r]
        return out
    memo_s: dict[tuple[int, int], tuple[int, int]] = {}

    def post(S: int, l: int) -> tuple[int, int]:
        key = (S, l)
        r = memo_s.get(key)
        if r is None:
            s = a = 0
            for q in _bits(S):
                s |= succ[q][l]
                a |= sacc[q][l]
            r = memo_s[key] = (s, a)
        return r

    S0 = 0
    for q in b.init:
        S0 |= 1 << q
    EMPTY = None
    start = (1, S0, False, ())
    index: dict = {start: 0}
    order: list = [start]
    rows = []

    NEUTRAL = 2 * (n + 2) + 1   # priority of a step without events (odd, largest)

    def step(tree: tuple, l: int):
        used = _names(tree, set())
        if compact:
            nxt = [len(used)]

            def fresh_name():
                nxt[0] += 1
                return nxt[0]
        else:
            gen = (x for x in range(1, 10 ** 9) if x not in used)

            def fresh_name():
                return next(gen)
        root = _decode(tree)

        # 1. successors and spawning (only for nodes of the old tree)
        def upd(node: _Node):
            old = node.label
            for c in node.children:
                upd(c)
            s, a = post(old, l)
            node.label = s
            if a:
                node.children.append(_Node(fresh_name(), a))
        upd(root)

        # 2. horizontal merge
        def hmerge(node: _Node, allowed: int):
            node.label &= allowed
            claimed = 0
            for c in node.children:
                hmerge(c, node.label & ~claimed)
                claimed |= close(c.label)
        hmerge(root, root.label)

        # 3. remove empty nodes
        def prune(node: _Node):
            node.children = [c for c in node.children if c.label]
            for c in node.children:
                prune(c)
        if not root.label:
            return EMPTY
        prune(root)

        # 4. vertical merge
        marked = []

        def vmerge(node: _Node):
            if node.children:
                u = 0
                for c in node.children:
                    u |= c.label
                if u == node.label:
                    node.children = []
                    node.marked = True
                    marked.append(node.name)
                    return
                for c in node.children:
                    vmerge(c)
        vmerge(root)
        if not compact:
            return _encode(root)
        # compact names (Piterman 2006): rename to 1..k preserving the order,
        # the priority of the step is the smallest event
        now = _names(_encode(root), set())
        removed = [x for x in used if x not in now]
        p = NEUTRAL
        if removed:
            p = min(p, 2 * min(removed) - 1)   # red before green at one name
        if marked:
            p = min(p, 2 * min(marked))
        ren = {old: i + 1 for i, old in enumerate(sorted(now))}

        def rename(node: _Node):
            node.name = ren[node.name]
            node.marked = False
            for c in node.children:
                rename(c)
        rename(root)
        return (_encode(root), p)

    if compact:
        start = ((1, S0, False, ()), NEUTRAL)
        index = {start: 0}
        order = [start]
    i = 0
    while i < len(order):
        st = order[i]
        i += 1
        row = np.zeros(L, dtype=np.int64)
        tree = st[0] if compact else st
        if tree is EMPTY:
            row[:] = i - 1
            rows.append(row)
            continue
        for rep, letters in _letter_groups(cls, _bits(tree[1]), L):
            t2 = step(tree, rep)
            if compact and t2 is EMPTY:
                t2 = (EMPTY, 1)
            j = index.get(t2)
            if j is None:
                j = index[t2] = len(order)
                order.append(t2)
                limits.check(len(order), "Safra determinisation")
            row[letters] = j
        rows.append(row)
    if compact:
        N = len(order)
        maxname = max([len(_names(t, set())) for t, _ in order if t is not None] + [1])
        fin = np.zeros((maxname, N), dtype=bool)
        inf = np.zeros((maxname, N), dtype=bool)
        for s_, (_, p) in enumerate(order):
            for i2 in range(1, maxname + 1):
                fin[i2 - 1, s_] = p < 2 * i2
                inf[i2 - 1, s_] = p == 2 * i2
        return _finish(b.aps, rows, fin, inf, N)
    names = sorted(set().union(*[_names(t, set()) for t in order if t is not None]))
    N = len(order)
    fin = np.zeros((len(names), N), dtype=bool)
    inf = np.zeros((len(names), N), dtype=bool)
    pos = {nm: r for r, nm in enumerate(names)}
    for s, t in enumerate(order):
        mk = _marks(t, {}) if t is not None else {}
        for nm, r in pos.items():
            if nm not in mk:
                fin[r, s] = True
            elif mk[nm]:
                inf[r, s] = True
    return _finish(b.aps, rows, fin, inf, N)


def rejecting_dra(aps) -> DRA:
    """The one-state DRA of the empty language."""
    L = 1 << len(aps)
    return DRA(aps, np.zeros((1, L), np.int32), 0, np.zeros((0, 1), bool),
               np.zeros((0, 1), bool))


def determinize(aut: NBA, limits: SafraLimits | None = None, *, method: str = "auto") -> DRA:
    """A DRA for the language of ``aut``.

    ``method``: ``"auto"`` (deterministic input as is, weak input by the
    breakpoint construction, otherwise Safra), or one of ``"dba"``,
    ``"weak"``, ``"safra"``.
    """
    limits = limits or SafraLimits()
    if not aut.init:
        return rejecting_dra(aut.aps)
    if method == "auto":
        if aut.is_deterministic():
            method = "dba"
        elif aut.is_weak():
            method = "weak"
        else:
            method = "safra"
    if method == "dba":
        d1 = dba_to_dra(aut, limits)
        edges = [[(g, d, frozenset(i for i in range(aut.num_acc) if (a >> i) & 1))
                  for g, d, a in es] for es in aut.edges]
        d2 = edges_to_dra(aut.aps, aut.num_states, aut.init[0], edges,
                          Acceptance.generalized_buchi(aut.num_acc))
        return d2 if d2.num_states < d1.num_states else d1
    if method == "weak":
        ref = weak_to_dra(aut, limits)
        try:
            alt = weak_powerset_to_dra(aut, ref, limits)
        except LimitExceeded:
            alt = None
        if alt is not None and alt.num_states < ref.num_states:
            return alt
        return ref
    if method == "safra":
        # Piterman's compact trees first, classic Safra trees as an alternative
        d = safra(aut, limits, compact=True)
        try:
            budget = SafraLimits(min(x for x in (limits.max_states, 20 * d.num_states + 200)
                                     if x is not None), limits.deadline, limits.progress)
            d2 = safra(aut, budget)
            if (d2.num_states, d2.num_pairs) < (d.num_states, d.num_pairs):
                d = d2
        except LimitExceeded:
            if limits.deadline is not None and time.monotonic() > limits.deadline:
                raise
        return d
    raise ValueError(f"unknown determinisation method {method!r}")
