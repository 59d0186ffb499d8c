"""Graph algorithms on sparse MDPs (Storm's layout), vectorised with numpy/scipy.

Everything here works on the raw arrays of a :class:`~pmc_kit.explicit.SparseMDP`
(or any object with the attributes ``row_group_start``, ``row_start``, ``col``
and ``prob``), so that product MDPs built later with the same layout can use it
directly.  Only transitions with a positive probability are edges.

Conventions
-----------
* State sets are ``bool[n]`` masks, choice sets ``bool[c]`` masks.
* "Reach ``target`` staying in ``stay``" is the constrained until
  ``stay U target``: a path may only pass through ``stay`` states before it hits a
  ``target`` state (``stay=None`` means all states).

Qualitative precomputations follow [BK08, ch. 10.6] and Storm's naming:

* :func:`prob0a` - states with ``Pmax = 0`` (probability 0 for *all* schedulers);
* :func:`prob0e` - states with ``Pmin = 0`` (probability 0 for *some* scheduler);
* :func:`prob1e` - states with ``Pmax = 1`` (probability 1 for *some* scheduler);
* :func:`prob1a` - states with ``Pmin = 1`` (probability 1 for *all* schedulers).
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import breadth_first_order, connected_components

from .._arrays import concat_ranges, unique

__all__ = [
    "ModelStructure",
    "structure",
    "concat_ranges",
    "choices_of_states",
    "state_graph",
    "scc",
    "bottom_sccs",
    "exists_reach",
    "forall_reach",
    "all_successors_in",
    "prob0a",
    "prob0e",
    "prob1e",
    "prob1a",
    "prob01_max",
    "prob01_min",
]


# --------------------------------------------------------------------------- helpers
def _prefix_counts(values: np.ndarray) -> np.ndarray:
    """``cs[i] = count_nonzero(values[:i])`` (length ``len(values) + 1``), int32 when it fits."""
    dt = np.int32 if len(values) < 2**31 - 1 else np.int64
    cs = np.zeros(len(values) + 1, dt)
    np.cumsum(values, out=cs[1:], dtype=dt)
    return cs


def _segment_any(values: np.ndarray, ptr: np.ndarray) -> np.ndarray:
    """``any(values[ptr[i]:ptr[i+1]])`` for every segment (empty segments give False)."""
    cs = _prefix_counts(values)
    return cs[ptr[1:]] > cs[ptr[:-1]]


def _segment_all(values: np.ndarray, ptr: np.ndarray) -> np.ndarray:
    """``all(values[ptr[i]:ptr[i+1]])`` for every segment (empty segments give True)."""
    return ~_segment_any(~values, ptr)


def _mask(x, size: int, default: bool) -> np.ndarray:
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


# --------------------------------------------------------------------------- structure
@dataclass(eq=False)
class ModelStructure:
    """Derived index arrays of a model, computed once and cached per model object.

    ``grs``/``gcol`` are ``row_start``/``col`` restricted to positive-probability
    entries (the graph); ``rg``/``rs``/``col``/``prob`` are the raw arrays.
    """

    n: int
    c: int
    rg: np.ndarray
    rs: np.ndarray
    col: np.ndarray
    prob: np.ndarray

    @cached_property
    def choice_state(self) -> np.ndarray:
        return np.repeat(np.arange(self.n, dtype=np.int32), np.diff(self.rg))

    @cached_property
    def _graph(self) -> tuple[np.ndarray, np.ndarray]:
        pos = self.prob > 0
        if pos.all():
            return self.rs, self.col
        cs = np.zeros(len(pos) + 1, np.int64)
        np.cumsum(pos, out=cs[1:])
        return cs[self.rs], self.col[pos]

    @property
    def grs(self) -> np.ndarray:
        """``int64[c+1]``: graph entries of each choice."""
        return self._graph[0]

    @property
    def gcol(self) -> np.ndarray:
        """``int32[m']``: successor of each graph entry."""
        return self._graph[1]

    @cached_property
    def gsp(self) -> np.ndarray:
        """``int64[n+1]``: graph entries of each state (``grs[rg]``)."""
        return self.grs[self.rg]

    @cached_property
    def entry_choice(self) -> np.ndarray:
        """``int32|int64[m']``: choice of each graph entry."""
        dt = np.int32 if self.c < 2**31 - 1 else np.int64
        return np.repeat(np.arange(self.c, dtype=dt), np.diff(self.grs))

    @cached_property
    def entry_state(self) -> np.ndarray:
        """``int32[m']``: state owning each graph entry."""
        return np.repeat(np.arange(self.n, dtype=np.int32), np.diff(self.gsp))

    @cached_property
    def _reverse(self) -> tuple[np.ndarray, np.ndarray]:
        # transpose of the c x n graph matrix: a counting sort in C (scipy's tocsc)
        idt = np.int32 if max(len(self.gcol), self.c, self.n) < 2**31 - 1 else np.int64
        A = sp.csr_matrix((np.ones(len(self.gcol), np.int8), self.gcol.astype(idt),
                           self.grs.astype(idt)), shape=(self.c, self.n))
        R = A.tocsc()
        return R.indptr.astype(np.int64, copy=False), R.indices

    @cached_property
    def _stamp(self) -> tuple[np.ndarray, np.ndarray]:
        """Scratch arrays (per choice, per state) for sort-free deduplication."""
        return np.zeros(self.c, np.int64), np.zeros(self.n, np.int64)

    @property
    def rev_ptr(self) -> np.ndarray:
        """``int64[n+1]``: graph entries *into* each state (reverse CSR)."""
        return self._reverse[0]

    @property
    def rev_choice(self) -> np.ndarray:
        """Choice of each reverse entry."""
        return self._reverse[1]

    @property
    def rev_state(self) -> np.ndarray:
        """Source state of each reverse entry."""
        return self.choice_state[self.rev_choice]

    @cached_property
    def sgraph(self) -> tuple[np.ndarray, np.ndarray]:
        """``(indptr int64[n+1], indices int32[])``: the state graph without duplicate
        edges (``s -> t`` iff some choice of ``s`` reaches ``t``); the order of the
        successors within a row is unspecified.
        Builders that know it already (the product) hand it over with
        :func:`seed_state_graph`."""
        G = sp.csr_matrix((np.ones(len(self.gcol), np.int8), np.array(self.gcol, np.int32),
                           np.array(self.gsp, np.int64)), shape=(self.n, self.n))
        G.sum_duplicates()
        return G.indptr.astype(np.int64, copy=False), G.indices.astype(np.int32, copy=False)

    @cached_property
    def sgraph_src(self) -> np.ndarray:
        """``int32[]``: source state of each edge of :attr:`sgraph`."""
        ptr, _ = self.sgraph
        return np.repeat(np.arange(self.n, dtype=np.int32), np.diff(ptr))

    def choices_leaving(self, states: np.ndarray, key: np.ndarray | None,
                        choice_mask: np.ndarray | None = None, *, entries: bool = False):
        """The choices of ``states`` (in ``choice_mask``) with a graph entry into a state
        whose ``key`` differs from the key of the choice's state (sorted ``int64``).

        With ``entries=True`` instead returns ``(source state, successor)`` of every
        graph entry of those choices (``key`` is not used).
        """
        states = np.asarray(states, dtype=np.int64)
        edt = np.int32 if len(self.gcol) < 2**31 - 1 else np.int64
        lens = self.rg[states + 1] - self.rg[states]
        chs = concat_ranges(self.rg[states], self.rg[states + 1])
        own = np.repeat(states.astype(np.int32), lens)
        if choice_mask is not None:
            keep = choice_mask[chs]
            chs, own = chs[keep], own[keep]
        lo, hi = self.grs[chs], self.grs[chs + 1]
        succ = self.gcol[concat_ranges(lo, hi, edt)]
        src = np.repeat(own, hi - lo)
        if entries:
            return src, succ
        ptr = np.zeros(len(chs) + 1, np.int64)
        np.cumsum(hi - lo, out=ptr[1:])
        return chs[_segment_any(key[succ] != key[src], ptr)]

    @cached_property
    def sgraph_rev(self) -> tuple[np.ndarray, np.ndarray]:
        """``(indptr, indices)`` of the reverse of :attr:`sgraph` (predecessors per state)."""
        ptr, ind = self.sgraph
        G = sp.csr_matrix((np.ones(len(ind), np.int8), ind, ptr), shape=(self.n, self.n))
        R = G.tocsc()
        return R.indptr.astype(np.int64, copy=False), R.indices.astype(np.int32, copy=False)

    @cached_property
    def matrix(self) -> sp.csr_matrix:
        """The ``c x n`` transition matrix (rows are choices) as CSR."""
        idx_dt = np.int32 if max(len(self.col), self.n) < 2**31 - 1 else np.int64
        return sp.csr_matrix((self.prob, self.col.astype(idx_dt, copy=False),
                              self.rs.astype(idx_dt, copy=False)), shape=(self.c, self.n))


_CACHE: "weakref.WeakKeyDictionary[object, ModelStructure]" = weakref.WeakKeyDictionary()


def structure(model) -> ModelStructure:
    """The (cached) :class:`ModelStructure` of a SparseMDP-like object."""
    if isinstance(model, ModelStructure):
        return model
    try:
        st = _CACHE.get(model)
    except TypeError:  # not weak-referenceable
        st = None
    if st is not None:
        return st
    rg = np.asarray(model.row_group_start, dtype=np.int64)
    rs = np.asarray(model.row_start, dtype=np.int64)
    st = ModelStructure(n=len(rg) - 1, c=len(rs) - 1, rg=rg, rs=rs,
                        col=np.asarray(model.col, dtype=np.int32),
                        prob=np.asarray(model.prob, dtype=np.float64))
    try:
        _CACHE[model] = st
    except TypeError:
        pass
    return st


def seed_state_graph(model, indptr: np.ndarray, indices: np.ndarray) -> None:
    """Hand the duplicate-free state graph of ``model`` to its cached structure
    (see :attr:`ModelStructure.sgraph`); the caller guarantees it is that graph."""
    structure(model).__dict__["sgraph"] = (np.asarray(indptr, np.int64),
                                           np.asarray(indices, np.int32))


def choices_of_states(model, states: np.ndarray) -> np.ndarray:
    """All choice indices of the given states (in state order), ``int64``."""
    S = structure(model)
    states = np.asarray(states, dtype=np.int64)
    return concat_ranges(S.rg[states], S.rg[states + 1])


# --------------------------------------------------------------------------- SCCs
def state_graph(model, state_mask=None, choice_mask=None) -> sp.csr_matrix:
    """The ``n x n`` state graph: ``s -> t`` iff an allowed choice of ``s`` reaches ``t``.

    Only states in ``state_mask`` and edges between them are kept; only choices
    in ``choice_mask`` contribute.  Duplicate edges may occur (harmless for csgraph).
    """
    S = structure(model)
    keep = None
    if choice_mask is not None:
        keep = _mask(choice_mask, S.c, True)[S.entry_choice]
    if state_mask is not None:
        sm = _mask(state_mask, S.n, True)
        k2 = sm[S.gcol] & sm[S.entry_state]
        keep = k2 if keep is None else keep & k2
    if keep is None:
        indptr, indices = S.gsp, S.gcol
    else:
        indptr, indices = _prefix_counts(keep)[S.gsp], S.gcol[keep]
    data = np.ones(len(indices), dtype=np.int8)
    return sp.csr_matrix((data, indices, indptr), shape=(S.n, S.n))


def _relabel_by_min_state(labels: np.ndarray, valid: np.ndarray) -> tuple[int, np.ndarray]:
    """Renumber labels of valid states 0..k-1 in the order of their smallest state."""
    out = np.full(len(labels), -1, dtype=np.int32)
    idx = np.flatnonzero(valid)
    if idx.size == 0:
        return 0, out
    uniq, first, inv = unique(labels[idx], return_index=True, return_inverse=True)
    rank = np.empty(len(uniq), np.int32)
    rank[np.argsort(first, kind="stable")] = np.arange(len(uniq), dtype=np.int32)
    out[idx] = rank[inv]
    return len(uniq), out


def scc(model, state_mask=None, choice_mask=None) -> tuple[int, np.ndarray]:
    """Strongly connected components of the (restricted) state graph.

    Returns ``(k, label)`` with ``label: int32[n]`` in ``0..k-1`` for states in
    ``state_mask`` (numbered in the order of their smallest state) and ``-1``
    for the others.
    """
    S = structure(model)
    G = state_graph(S, state_mask, choice_mask)
    _, lab = connected_components(G, directed=True, connection="strong")
    valid = _mask(state_mask, S.n, True)
    return _relabel_by_min_state(lab, valid)


def bottom_sccs(model, state_mask=None, choice_mask=None) -> tuple[int, np.ndarray]:
    """Bottom SCCs of the (restricted) state graph: SCCs without an edge to another SCC.

    Edges leaving ``state_mask`` are ignored (the graph is the induced sub-graph).
    Returns ``(k, label)`` like :func:`scc`, ``-1`` for states in no bottom SCC.
    For a DTMC (one choice per state) these are its BSCCs.
    """
    S = structure(model)
    k, lab = scc(S, state_mask, choice_mask)
    G = state_graph(S, state_mask, choice_mask).tocoo()
    src, dst = lab[G.row], lab[G.col]
    leaving = np.zeros(k + 1, bool)
    leaving[src[src != dst]] = True
    bottom = ~leaving[:k]
    valid = (lab >= 0)
    valid[valid] = bottom[lab[valid]]
    return _relabel_by_min_state(lab, valid)


# --------------------------------------------------------------------------- reachability
def exists_reach(model, target, region=None, choice_mask=None, *,
                 return_choices: bool = False):
    """States that can reach ``target`` with positive probability.

    A path may only pass through ``region`` states before hitting ``target`` and
    only use choices in ``choice_mask``.  Target states are always included.
    Implemented as one breadth-first search (scipy, C speed) on the reverse graph.

    With ``return_choices=True`` also returns ``int32[n]``: for every reached
    non-target state an allowed choice that has a successor strictly closer (in
    BFS distance) to ``target``; ``-1`` elsewhere.  Following these choices reaches
    ``target`` with positive probability from every reached state.
    """
    S = structure(model)
    n = S.n
    target = _mask(target, n, False)
    reg = _mask(region, n, True) & ~target
    if region is not None and 2 * int(np.count_nonzero(reg)) < n:
        return _exists_reach_local(S, target, reg, choice_mask, return_choices)
    if choice_mask is None:
        # predecessors of the state graph without duplicates (fewer edges)
        rptr, rsrc = S.sgraph_rev
    else:
        rptr, rsrc = S.rev_ptr, S.rev_state
    keep = reg[rsrc]
    if choice_mask is not None:
        keep &= _mask(choice_mask, S.c, True)[S.rev_choice]
    cs = _prefix_counts(keep)
    tgt = np.flatnonzero(target).astype(np.int32 if n < 2**31 - 2 else np.int64)
    indptr = np.empty(n + 2, cs.dtype if len(keep) + n < 2**31 - 1 else np.int64)
    indptr[: n + 1] = cs[rptr]
    indptr[n + 1] = indptr[n] + len(tgt)
    indices = np.concatenate([rsrc[keep], tgt])
    if indptr.dtype != indices.dtype:
        indices = indices.astype(indptr.dtype)
    G = sp.csr_matrix((np.ones(len(indices)), indices, indptr), shape=(n + 1, n + 1))
    reached, pred = _search_from_source(G, n, return_choices)
    if not return_choices:
        return reached
    # pred[p] is the state from which p was discovered, i.e. a successor of p one
    # BFS layer closer to the target: pick the first allowed choice of p reaching it
    succ = pred[:n]
    todo = reached & ~target
    cond = todo[S.entry_state]
    if choice_mask is not None:
        cond &= _mask(choice_mask, S.c, True)[S.entry_choice]
    idx = np.flatnonzero(cond)
    idx = idx[S.gcol[idx] == succ[S.entry_state[idx]]]
    st = S.entry_state[idx]
    _, first = unique(st, return_index=True)
    ch = np.full(n, -1, np.int32)
    ch[st[first]] = S.entry_choice[idx[first]]
    return reached, ch


def _search_from_source(G, n: int, predecessors: bool):
    """Breadth-first search of the reverse graph ``G`` from its source node ``n`` (whose
    successors are the targets): the reached states (``bool[n]``) and, if asked, the
    BFS predecessor of each node (a successor one layer closer to the targets)."""
    if predecessors:
        order, pred = breadth_first_order(G, n, directed=True, return_predecessors=True)
    else:
        order, pred = breadth_first_order(G, n, directed=True, return_predecessors=False), None
    reached = np.zeros(n + 1, bool)
    reached[order] = True
    return reached[:n], pred


def _exists_reach_local(S, target, reg, choice_mask, return_choices):
    """:func:`exists_reach` for a small region: works on the entries of the region's
    choices only (same results)."""
    n = S.n
    R = np.flatnonzero(reg)
    chs = concat_ranges(S.rg[R], S.rg[R + 1])
    if choice_mask is not None:
        chs = chs[_mask(choice_mask, S.c, True)[chs]]
    lo, hi = S.grs[chs], S.grs[chs + 1]
    edt = np.int32 if len(S.gcol) < 2**31 - 1 else np.int64
    edst = S.gcol[concat_ranges(lo, hi, edt)]
    esrc = np.repeat(S.choice_state[chs], hi - lo)
    tgt = np.flatnonzero(target)
    # reverse edges (successor -> state) and a source node n with edges to the targets;
    # the conversion keeps the entry order within a row (a stable counting sort)
    rows = np.concatenate([edst.astype(np.int64), np.full(len(tgt), n, np.int64)])
    cols = np.concatenate([esrc.astype(np.int64), tgt])
    G = sp.csr_matrix((np.ones(len(rows), np.int8), (rows, cols)), shape=(n + 1, n + 1))
    reached, pred = _search_from_source(G, n, return_choices)
    if not return_choices:
        return reached
    succ = pred[:n]
    idx = np.flatnonzero(reached[esrc] & (edst == succ[esrc]))
    st = esrc[idx]
    _, first = unique(st, return_index=True)
    ptr = np.zeros(len(chs) + 1, np.int64)
    np.cumsum(hi - lo, out=ptr[1:])
    ch = np.full(n, -1, np.int32)
    ch[st[first]] = chs[np.searchsorted(ptr, idx[first], side="right") - 1]
    return reached, ch


def forall_reach(model, target, region=None, choice_mask=None) -> np.ndarray:
    """Least fixpoint ``X = target | {s in region : every allowed choice of s may enter X}``.

    This is the set of states from which *every* scheduler reaches ``target``
    with positive probability through ``region`` (complement of :func:`prob0e`).
    States of ``region`` without allowed choice are never added.  Computed by
    counter propagation backwards from ``target`` (see :func:`_propagate`).
    """
    S = structure(model)
    n = S.n
    target = _mask(target, n, False)
    reg = _mask(region, n, True) & ~target
    if choice_mask is None:
        live = np.ones(S.c, bool)
        remaining = np.diff(S.rg).astype(np.int64)
    else:
        live = _mask(choice_mask, S.c, True).copy()
        cs = _prefix_counts(live)
        remaining = (cs[S.rg[1:]] - cs[S.rg[:-1]]).astype(np.int64)
    reg &= remaining > 0
    pool = reg.copy()
    _propagate(S, live, remaining, pool, np.flatnonzero(target))
    return target | (reg & ~pool)


def all_successors_in(model, states) -> np.ndarray:
    """``bool[c]``: choices of states in ``states`` whose successors all lie in ``states``."""
    S = structure(model)
    m = _mask(states, S.n, False)
    return _segment_all(m[S.gcol], S.grs) & m[S.choice_state]


#: Frontiers up to this size are propagated with scalar code (a numpy round costs
#: tens of microseconds, which dominates on long chains); the scalar worklist
#: hands back to the vectorised rounds once this many states are pending.
_SCALAR_FRONTIER = 32
_SCALAR_DEGREE = 256


def _propagate(S, live, cnt, pool, frontier) -> None:
    """Backward counter propagation, in place.

    Every ``live`` choice with a successor in the frontier is killed (``live``
    set to False) and decrements ``cnt`` of its state; a ``pool`` state whose
    counter drops to 0 leaves the pool and joins the frontier.  Used both for the
    universal attractor (:func:`forall_reach`: killed = "may enter the attractor")
    and for removals (:func:`_cascade`: killed = "may enter a removed state").
    The result does not depend on the processing order.
    """
    if len(frontier) == 0:
        return
    rev_ptr, rev_choice, cstate = S.rev_ptr, S.rev_choice, S.choice_state
    cstamp, sstamp = S._stamp
    idt = np.int32 if len(rev_choice) < 2**31 - 1 else np.int64
    frontier = np.asarray(frontier, dtype=np.int64)
    while frontier.size:
        if frontier.size <= _SCALAR_FRONTIER:
            frontier = _propagate_scalar(rev_ptr, rev_choice, cstate, live, cnt, pool,
                                         frontier.tolist())
            continue
        ch = rev_choice[concat_ranges(rev_ptr[frontier], rev_ptr[frontier + 1], idt)]
        ch = _distinct(ch[live[ch]], cstamp)
        if ch.size == 0:
            break
        live[ch] = False
        st = cstate[ch]
        np.subtract.at(cnt, st, 1)
        st = _distinct(st, sstamp)
        frontier = st[(cnt[st] == 0) & pool[st]]
        pool[frontier] = False


def _distinct(x: np.ndarray, stamp: np.ndarray) -> np.ndarray:
    """The distinct values of ``x`` (in the order of their last occurrence), without a
    sort: ``stamp`` is a scratch array indexed by the values."""
    if x.size <= 1:
        return x
    pos = np.arange(x.size, dtype=np.int64)
    stamp[x] = pos
    return x[stamp[x] == pos]


def _propagate_scalar(rev_ptr, rev_choice, cstate, live, cnt, pool, queue: list) -> np.ndarray:
    """Worklist version of one stretch of :func:`_propagate` for small frontiers.

    Returns the pending states as an array once more than ``_SCALAR_FRONTIER``
    are pending (or an empty array when done).
    """
    i = 0
    while i < len(queue):
        if len(queue) - i > _SCALAR_FRONTIER:
            return np.asarray(queue[i:], dtype=np.int64)
        t = queue[i]
        i += 1
        lo, hi = int(rev_ptr[t]), int(rev_ptr[t + 1])
        if hi - lo > _SCALAR_DEGREE:
            ch = rev_choice[lo:hi]
            ch = unique(ch[live[ch]])
            live[ch] = False
            st, k = unique(cstate[ch], return_counts=True)
            cnt[st] -= k
            new = st[(cnt[st] == 0) & pool[st]]
            pool[new] = False
            queue.extend(new.tolist())
            continue
        for ch in rev_choice[lo:hi].tolist():
            if live[ch]:
                live[ch] = False
                s = int(cstate[ch])
                cnt[s] -= 1
                if cnt[s] == 0 and pool[s]:
                    pool[s] = False
                    queue.append(s)
    return np.zeros(0, np.int64)


def _cascade(S, alive, cnt, st_in, removed) -> None:
    """Remove ``removed`` states from ``st_in``, then every alive choice that may
    enter a removed state, then the states left without alive choice, ... (in place)."""
    removed = np.asarray(removed, dtype=np.int64)
    st_in[removed] = False
    _propagate(S, alive, cnt, st_in, removed)


# --------------------------------------------------------------------------- Prob0 / Prob1
def prob0a(model, target, stay=None) -> np.ndarray:
    """States with ``Pmax(stay U target) = 0`` (probability 0 under all schedulers)."""
    return ~exists_reach(model, target, stay)


def prob0e(model, target, stay=None) -> np.ndarray:
    """States with ``Pmin(stay U target) = 0`` (probability 0 under some scheduler)."""
    return ~forall_reach(model, target, stay)


def prob1e(model, target, stay=None, *, return_choices: bool = False, reach=None):
    """States with ``Pmax(stay U target) = 1`` (nested fixpoint of [BK08, Alg. 45]).

    The outer greatest fixpoint removes states that cannot reach the target
    with choices staying in the candidate set; between two searches the removal
    is propagated locally (choices entering removed states, states left without
    choices), which saves most outer rounds.

    With ``return_choices=True`` also returns ``int32[n]``: for each such
    non-target state a choice that stays in the set and moves closer to the
    target (a memoryless scheduler achieving probability 1); ``-1`` elsewhere.
    ``reach`` may pass the already computed complement of :func:`prob0a`.
    """
    S = structure(model)
    target = _mask(target, S.n, False)
    stay = _mask(stay, S.n, True)
    u = exists_reach(S, target, stay) if reach is None else _mask(reach, S.n, False)
    cand = u & ~target
    if not cand.any():
        return (target.copy(), np.full(S.n, -1, np.int32)) if return_choices else target.copy()
    alive = cand[S.choice_state]
    # only states with an edge leaving u can have choices that leave it
    sptr, sind = S.sgraph
    sus = np.flatnonzero(cand & _segment_any(~u[sind], sptr))
    alive[S.choices_leaving(sus, u.astype(np.int8))] = False
    cnt = np.bincount(S.choice_state[alive], minlength=S.n).astype(np.int64)
    _cascade(S, alive, cnt, cand, np.flatnonzero(cand & (cnt == 0)))
    while True:
        res = exists_reach(S, target, cand, alive, return_choices=return_choices)
        r = res[0] if return_choices else res
        removed = cand & ~r
        if not removed.any():
            return res
        _cascade(S, alive, cnt, cand, np.flatnonzero(removed))


def prob1a(model, target, stay=None, *, pmin_zero=None) -> np.ndarray:
    """States with ``Pmin(stay U target) = 1`` (probability 1 under all schedulers).

    ``pmin_zero`` may pass the already computed :func:`prob0e` set.
    """
    S = structure(model)
    target = _mask(target, S.n, False)
    stay = _mask(stay, S.n, True)
    bad = prob0e(S, target, stay) if pmin_zero is None else _mask(pmin_zero, S.n, False)
    return ~exists_reach(S, bad, stay & ~target)


def prob01_max(model, target, stay=None) -> tuple[np.ndarray, np.ndarray]:
    """``(Pmax = 0, Pmax = 1)`` masks."""
    return prob0a(model, target, stay), prob1e(model, target, stay)


def prob01_min(model, target, stay=None) -> tuple[np.ndarray, np.ndarray]:
    """``(Pmin = 0, Pmin = 1)`` masks."""
    zero = prob0e(model, target, stay)
    return zero, prob1a(model, target, stay, pmin_zero=zero)
