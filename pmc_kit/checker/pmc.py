"""The product-based model checker (PMC) of DIQL: accepting-run synthesis on
transition systems, the optimal Rabin sequence, and the expert of Algorithm 2.

This follows Section III of Gao, Pajic & Zavlanos ("Deep imitative reinforcement
learning for temporal logic robot motion planning with noisy semantic
observations") and the plan synthesis it cites (Guo & Dimarogonas' P_MAS_TG style):

* the *Rabin product automaton* ``P = T x R`` (Definition 3.1) of a labelled
  transition system and a DRA, over its reachable part;
* an *optimal accepting run*: a prefix from the initial product state to a state
  ``f`` in ``Pi x Inf_i`` and a cycle from ``f`` back to ``f`` that never meets
  ``Pi x Fin_i``, minimising ``cost(prefix) + beta * cost(cycle)``; no end
  components are computed;
* the *optimal Rabin sequence* ``Unique(Pre) ++ Unique(Suf)`` (Algorithm 3);
* the *expert* (Algorithm 2): from ``(s, q)``, if ``q`` is on the sequence, steer
  towards its successor ``q_hat``: plan for ``phi' = F(OR L)`` over the letters
  ``L`` that move ``q`` to ``q_hat`` and return the plan's first action.

Deviations from the paper, all deliberate:

* Labels are read as everywhere in pmc_kit (PRISM/Storm convention): the automaton
  reads the label of the region being *entered*, starting with the initial
  region's own label.  (The paper's Definition 3.1 reads the label of the region
  being left.)  Both accept the same words; with our convention a product state
  ``(s, q)`` has already read ``L(s)``, so the expert's ``phi'`` must hold from the
  *next* step on: literally ``X F(OR L)``.
* Ties are broken canonically (smallest input index, then smallest successor), so
  that plans are deterministic and the literal expert and the fast one agree.
* The fast expert replaces "translate ``phi'``, build ``T x R_phi'``, synthesise"
  by one backward shortest-path computation per letter set ``L`` (cached until the
  labels change); both are provided and tested to agree on the shipped grid worlds.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from .._arrays import unique as _unique
from ..errors import PmcKitError
from ..explicit.ts import TransitionSystem
from .graph import concat_ranges
from .product import state_letters

__all__ = ["ProductAutomaton", "build_rpa", "AcceptingRun", "NoAcceptingRun", "synthesize",
           "rabin_sequence", "unique", "PMCExpert", "letters_between", "letters_formula"]

_TOL = 1e-9


class NoAcceptingRun(PmcKitError):
    """The product automaton has no accepting run; ``reason`` says why."""

    def __init__(self, reason: str):
        self.reason = reason
        super().__init__(f"no accepting run: {reason}")


def unique(seq: Sequence[int]) -> list[int]:
    """Algorithm 3: drop consecutive repetitions (``[1, 1, 2, 1] -> [1, 2, 1]``)."""
    out: list[int] = []
    for x in seq:
        if not out or out[-1] != x:
            out.append(int(x))
    return out


@dataclass(frozen=True, eq=False)
class ProductAutomaton:
    """The reachable part of ``T x R`` (product states numbered in BFS order).

    ``region[p]``, ``q[p]``: the factors of product state ``p``; edges in CSR form
    (``ptr``, ``dst``, ``inp``, ``weight``, and ``ts_edge`` the transition-system edge
    each product edge copies); ``fin``/``inf``: the Rabin pairs on product states.
    """

    ts: TransitionSystem
    dra: object
    region: np.ndarray
    q: np.ndarray
    ptr: np.ndarray
    dst: np.ndarray
    inp: np.ndarray
    weight: np.ndarray
    ts_edge: np.ndarray
    initial: int
    fin: np.ndarray
    inf: np.ndarray
    letters: np.ndarray

    @property
    def num_states(self) -> int:
        return len(self.region)

    @property
    def num_edges(self) -> int:
        return len(self.dst)

    def matrix(self, keep: np.ndarray | None = None) -> sp.csr_matrix:
        """Weighted adjacency (CSR; parallel edges kept), restricted to ``keep`` states."""
        N = self.num_states
        if keep is None:
            return sp.csr_matrix((self.weight, self.dst, self.ptr), shape=(N, N))
        src = np.repeat(np.arange(N), np.diff(self.ptr))
        ok = keep[src] & keep[self.dst]
        ptr = np.zeros(N + 1, np.int64)
        np.cumsum(np.bincount(src[ok], minlength=N), out=ptr[1:])
        return sp.csr_matrix((self.weight[ok], self.dst[ok], ptr), shape=(N, N))


def build_rpa(ts: TransitionSystem, dra, *, initial: int | None = None,
              labels: Mapping[str, np.ndarray] | None = None) -> ProductAutomaton:
    """The Rabin product automaton ``T x R`` from ``initial`` (default ``ts.initial``)."""
    letters = state_letters(ts, dra.aps, labels)
    delta = np.asarray(dra.delta)
    Q = delta.shape[0]
    r0 = ts.initial if initial is None else int(initial)
    start = r0 * Q + int(delta[dra.init, letters[r0]])
    n = ts.num_regions
    index = np.full(n * Q, -1, np.int64)
    layers, frontier, count = [], np.array([start], np.int64), 0
    ep, edst = ts.edge_ptr, ts.edge_dst.astype(np.int64)
    while frontier.size:
        index[frontier] = np.arange(count, count + frontier.size)
        count += frontier.size
        layers.append(frontier)
        r, q = frontier // Q, frontier % Q
        e = concat_ranges(ep[r], ep[r + 1])
        qe = np.repeat(q, ep[r + 1] - ep[r])
        t = edst[e]
        succ = _unique(t * Q + delta[qe, letters[t]])
        frontier = succ[index[succ] < 0]
    codes = np.concatenate(layers)
    r, q = codes // Q, codes % Q
    e = concat_ranges(ep[r], ep[r + 1])
    qe = np.repeat(q, ep[r + 1] - ep[r])
    t = edst[e]
    dst = index[t * Q + delta[qe, letters[t]]]
    ptr = np.zeros(len(codes) + 1, np.int64)
    np.cumsum(ep[r + 1] - ep[r], out=ptr[1:])
    q32 = q.astype(np.int32)
    return ProductAutomaton(ts=ts, dra=dra, region=r.astype(np.int32), q=q32, ptr=ptr,
                            dst=dst.astype(np.int32), inp=ts.edge_input[e], weight=ts.edge_weight[e],
                            ts_edge=e, initial=0, fin=np.asarray(dra.fin)[:, q32],
                            inf=np.asarray(dra.inf)[:, q32], letters=letters)


@dataclass(eq=False)
class AcceptingRun:
    """An accepting lasso of a product automaton: ``prefix`` then ``cycle`` forever.

    ``prefix`` and ``cycle`` are product states; ``prefix_actions[k]`` is the input
    taken in ``prefix[k]`` (likewise for the cycle, whose last action returns to
    ``cycle[0]``).  The cycle starts at the accepting state ``f = cycle[0]``.
    """

    rpa: ProductAutomaton
    prefix: list[int]
    prefix_actions: list[int]
    cycle: list[int]
    cycle_actions: list[int]
    prefix_cost: float
    cycle_cost: float
    beta: float
    pair: int

    @property
    def cost(self) -> float:
        return self.prefix_cost + self.beta * self.cycle_cost

    def first_action(self) -> int:
        return (self.prefix_actions or self.cycle_actions)[0]

    def rabin_sequence(self) -> tuple[list[int], list[int]]:
        """``(Unique(Pre|Q), Unique(Suf|Q))``: the automaton states of prefix and cycle."""
        q = self.rpa.q
        return unique([int(q[p]) for p in self.prefix]), unique([int(q[p]) for p in self.cycle])

    def regions(self) -> tuple[list[int], list[int]]:
        r = self.rpa.region
        return [int(r[p]) for p in self.prefix], [int(r[p]) for p in self.cycle]

    def lasso_word(self) -> tuple[list[frozenset[str]], list[frozenset[str]]]:
        """The word of labels read along the run (the label of every region visited)."""
        ts = self.rpa.ts
        names = sorted(ts.labels)

        def letter(region: int) -> frozenset[str]:
            return frozenset(n for n in names if ts.labels[n][region])

        pre, cyc = self.regions()
        return [letter(x) for x in pre], [letter(x) for x in cyc]

    def steps(self) -> tuple[list[dict], list[dict]]:
        """Prefix and cycle as ``{"state": valuation, "dra": q, "action": name}`` dicts."""
        ts, rpa = self.rpa.ts, self.rpa

        def rows(states, actions):
            return [{"state": ts.valuation(int(rpa.region[p])), "dra": int(rpa.q[p]),
                     "action": ts.input_names[a]} for p, a in zip(states, actions)]

        return rows(self.prefix, self.prefix_actions), rows(self.cycle, self.cycle_actions)


def _greedy_path(rpa: ProductAutomaton, start: int, value: np.ndarray, stop, keep=None):
    """Follow, from ``start``, the canonical edge (smallest input, then successor) with
    ``weight + value[dst] == value[here]`` until ``stop(state)``.

    Returns the states left (not including the one where it stopped), the actions
    taken, the cost, and the state where it stopped."""
    states, actions, cost = [], [], 0.0
    x = start
    for _ in range(rpa.num_states + 1):
        if stop(x, len(states)):
            return states, actions, cost, x
        lo, hi = int(rpa.ptr[x]), int(rpa.ptr[x + 1])
        best = None
        for e in range(lo, hi):
            y = int(rpa.dst[e])
            if keep is not None and not keep[y]:
                continue
            v = rpa.weight[e] + value[y]
            if abs(v - value[x]) <= _TOL * max(1.0, abs(value[x])):
                cand = (int(rpa.inp[e]), y, e)
                if best is None or cand < best:
                    best = cand
        if best is None:  # pragma: no cover - value must be consistent
            raise AssertionError("inconsistent shortest-path values")
        states.append(x)
        actions.append(best[0])
        cost += float(rpa.weight[best[2]])
        x = best[1]
    raise AssertionError("path extraction did not terminate")  # pragma: no cover


def _to_target(rpa: ProductAutomaton, seeds: np.ndarray, seed_values: np.ndarray,
               keep: np.ndarray | None = None) -> np.ndarray:
    """``min over seeds f of dist(x, f) + seed_value(f)`` for every product state x."""
    N = rpa.num_states
    src = np.repeat(np.arange(N), np.diff(rpa.ptr))
    ok = np.ones(len(src), bool) if keep is None else (keep[src] & keep[rpa.dst])
    # reverse graph plus a super source N with edges N -> f of weight seed_value(f)
    rows = np.concatenate([rpa.dst[ok].astype(np.int64), np.full(len(seeds), N)])
    cols = np.concatenate([src[ok], seeds.astype(np.int64)])
    w = np.concatenate([rpa.weight[ok], seed_values])
    return dijkstra(_min_csr(rows, cols, w, N + 1), directed=True, indices=N)[:N]


def _min_csr(rows: np.ndarray, cols: np.ndarray, w: np.ndarray, size: int) -> sp.csr_matrix:
    """A CSR matrix keeping the minimal weight of parallel edges (scipy would sum them)."""
    order = np.lexsort((w, cols, rows))
    rows, cols, w = rows[order], cols[order], w[order]
    first = np.ones(len(rows), bool)
    first[1:] = (rows[1:] != rows[:-1]) | (cols[1:] != cols[:-1])
    return sp.csr_matrix((w[first], (rows[first], cols[first])), shape=(size, size))


def synthesize(rpa: ProductAutomaton, *, beta: float = 1.0) -> AcceptingRun:
    """An optimal accepting run of ``rpa`` (minimal prefix cost + beta * cycle cost).

    Raises :class:`NoAcceptingRun` with the reason when there is none.
    """
    if not beta >= 0:
        raise ValueError(f"beta must be non-negative, got {beta = }")
    N = rpa.num_states
    A = rpa.matrix()
    p = dijkstra(A, directed=True, indices=rpa.initial)
    src_all = np.repeat(np.arange(N), np.diff(rpa.ptr))
    best, best_f, best_pair, best_c = np.inf, -1, -1, np.inf
    wmin = float(rpa.weight.min()) if rpa.num_edges else 0.0
    any_accepting = False
    cand_cycles: dict[tuple[int, int], float] = {}
    for i in range(rpa.fin.shape[0]):
        keep = ~rpa.fin[i]
        cands = np.flatnonzero(rpa.inf[i] & keep & np.isfinite(p))
        if cands.size == 0:
            continue
        any_accepting = True
        H = rpa.matrix(keep)
        Ht = H.T.tocsr()  # in-edges of f
        for f in cands[np.argsort(p[cands], kind="stable")]:
            f = int(f)
            if p[f] + beta * wmin > best + _TOL:
                break
            limit = np.inf if not np.isfinite(best) or beta == 0 else (best - p[f]) / beta + _TOL
            d = dijkstra(H, directed=True, indices=f, limit=limit)
            lo, hi = Ht.indptr[f], Ht.indptr[f + 1]
            preds, w_in = Ht.indices[lo:hi], Ht.data[lo:hi]
            if preds.size == 0:
                continue
            c = float(np.min(d[preds] + w_in))
            if not np.isfinite(c):
                continue
            cand_cycles[(i, f)] = c
            total = p[f] + beta * c
            if total < best - _TOL or (abs(total - best) <= _TOL and f < best_f):
                best, best_f, best_pair, best_c = total, f, i, c
    if best_f < 0:
        if not any_accepting:
            raise NoAcceptingRun("no accepting product state (in Inf of a Rabin pair and "
                                 "outside its Fin) is reachable from the initial state")
        raise NoAcceptingRun("every cycle through a reachable accepting product state meets "
                             "a Fin state of its Rabin pair")
    # canonical prefix: towards the optimal accepting states of the chosen pair
    opt = [(f, c) for (i, f), c in cand_cycles.items()
           if i == best_pair and abs(p[f] + beta * c - best) <= _TOL * max(1.0, best)]
    seeds = np.array([f for f, _ in opt], np.int64)
    seed_vals = np.array([beta * c for _, c in opt], np.float64)
    V = _to_target(rpa, seeds, seed_vals)
    seed_val = dict(zip(seeds.tolist(), seed_vals.tolist()))

    def at_goal(x, _k):
        return x in seed_val and abs(V[x] - seed_val[x]) <= _TOL * max(1.0, abs(V[x]))

    pre_s, pre_a, pre_cost, f = _greedy_path(rpa, rpa.initial, V, at_goal)
    c_f = seed_val[f] / beta if beta > 0 else cand_cycles[(best_pair, f)]
    keep = ~rpa.fin[best_pair]
    # canonical cycle: distance back to f inside the pair's Fin-free part
    back = _to_target(rpa, np.array([f]), np.array([0.0]), keep)
    cyc_s, cyc_a, cyc_cost = [], [], 0.0
    # first edge out of f: minimal weight + back[dst], smallest input, then successor
    lo, hi = int(rpa.ptr[f]), int(rpa.ptr[f + 1])
    cands = [(float(rpa.weight[e] + back[int(rpa.dst[e])]), int(rpa.inp[e]), int(rpa.dst[e]), e)
             for e in range(lo, hi) if keep[int(rpa.dst[e])] and np.isfinite(back[int(rpa.dst[e])])]
    cmin = min(c[0] for c in cands)
    _, u, y, e = min(c for c in cands if c[0] <= cmin + _TOL * max(1.0, cmin))
    cyc_s, cyc_a, cyc_cost = [f], [u], float(rpa.weight[e])
    if y != f:
        rest_s, rest_a, rest_cost, _ = _greedy_path(rpa, y, back, lambda x, k: x == f, keep)
        cyc_s += rest_s
        cyc_a += rest_a
        cyc_cost += rest_cost
    if abs(cyc_cost - c_f) > 1e-6 * max(1.0, c_f):  # pragma: no cover
        raise AssertionError(f"cycle cost {cyc_cost} differs from its optimum {c_f}")
    return AcceptingRun(rpa=rpa, prefix=pre_s, prefix_actions=pre_a, cycle=cyc_s,
                        cycle_actions=cyc_a, prefix_cost=pre_cost, cycle_cost=cyc_cost,
                        beta=beta, pair=best_pair)


def rabin_sequence(run: AcceptingRun) -> tuple[list[int], list[int]]:
    """The optimal Rabin sequence ``omega*|Q`` as ``(prefix part, cyclic suffix part)``."""
    return run.rabin_sequence()


def letters_between(dra, q: int, q_hat: int, allowed: np.ndarray | None = None) -> np.ndarray:
    """``bool[2^k]``: the letters ``l`` with ``delta(q, l) = q_hat`` (Algorithm 2, line 6),
    optionally only among ``allowed`` letters (those some region carries)."""
    m = np.asarray(dra.delta)[q] == q_hat
    return m if allowed is None else m & allowed


def letters_formula(dra, letters: np.ndarray):
    """The Boolean formula ``OR L`` over the automaton's APs (each letter a full cube)."""
    from ..ltl import FALSE, And, Ap, Not, Or
    aps = [Ap(a) for a in dra.aps]
    cubes = []
    for l in np.flatnonzero(letters):
        cubes.append(And(*[a if (int(l) >> i) & 1 else Not(a) for i, a in enumerate(aps)]))
    return Or(*cubes) if cubes else FALSE


class PMCExpert:
    """The expert of Algorithm 2 on a transition system, for a fixed Rabin sequence.

    Parameters
    ----------
    ts : TransitionSystem
        Regions and inputs; its labels are the planner's (possibly wrong) labels.
    dra : DRA
        The task's automaton (the one the learning agent's ``q`` refers to).
    sequence : (prefix part, suffix part)
        The optimal Rabin sequence, e.g. ``synthesize(build_rpa(ts, dra)).rabin_sequence()``.
    region_of_state : int array, optional
        ``Z_T``: the region of each MDP state (default: the identity).
    mode : ``"paper"`` or ``"safe"``
        ``"paper"`` plans for ``phi' = F(OR L)`` exactly as Algorithm 2, which may
        lead through regions whose labels move ``q`` elsewhere (e.g. into the
        rejecting sink of ``G !C``); ``"safe"`` (our extension) plans for
        ``phi' = (OR L_stay) U (OR L)`` where ``L_stay`` are the letters that keep
        ``q``, so intermediate regions never change the automaton state.

    :meth:`action` is the fast expert (shortest paths to the regions whose label
    moves ``q`` to ``q_hat``, cached per letter set until :meth:`set_labels`);
    :meth:`action_literal` builds ``R_phi'`` with the translator and synthesises an
    optimal accepting run of ``T x R_phi'``, as the paper writes it.  Both return an
    input index, or ``None`` when the paper's expert would act at random (``q`` not
    on the sequence, or no region with a suitable label reachable) and when there is
    nothing to steer (every letter moves ``q`` to ``q_hat``, so ``phi'`` is true).
    """

    def __init__(self, ts: TransitionSystem, dra, sequence: tuple[Sequence[int], Sequence[int]],
                 *, region_of_state: np.ndarray | None = None, mode: str = "paper"):
        if mode not in ("paper", "safe"):
            raise ValueError(f"mode: got {mode!r}, expected one of ('paper', 'safe')")
        self.mode = mode
        self.ts = ts
        self.dra = dra
        pre, suf = [int(x) for x in sequence[0]], [int(x) for x in sequence[1]]
        if not suf:
            raise ValueError("the suffix part of a Rabin sequence cannot be empty")
        self.prefix_part, self.suffix_part = pre, suf
        self.region_of_state = region_of_state
        self._next = self._successors()
        self._literal_automata: dict[bytes, object] = {}
        self.set_labels(ts.labels)

    def _successors(self) -> dict[int, int]:
        """``q -> q_hat``: suffix states take their cyclic successor, other prefix states the
        next different state of ``Unique(Pre) ++ Unique(Suf)``."""
        nxt: dict[int, int] = {}
        suf = self.suffix_part
        for i, q in enumerate(suf):
            if q in nxt:
                continue
            j = (i + 1) % len(suf)
            nxt[q] = suf[j]
        seq = unique(self.prefix_part + suf)
        for i, q in enumerate(seq[:-1]):
            nxt.setdefault(q, seq[i + 1])
        return nxt

    def q_hat(self, q: int) -> int | None:
        """The automaton state the expert steers ``q`` to, or None if ``q`` is not on the sequence."""
        return self._next.get(int(q))

    def set_labels(self, labels: Mapping[str, np.ndarray]) -> None:
        """Replace the planner's labels (e.g. an updated L_H); clears the caches."""
        self.ts = self.ts.with_labels(labels)
        self.region_letters = state_letters(self.ts, self.dra.aps)
        self._cache: dict[bytes, np.ndarray] = {}

    def _region(self, s: int) -> int:
        return int(s) if self.region_of_state is None else int(self.region_of_state[s])

    def _policy_for(self, letter_mask: np.ndarray, stay_mask: np.ndarray | None) -> np.ndarray:
        key = np.packbits(letter_mask).tobytes() + (
            b"" if stay_mask is None else b"|" + np.packbits(stay_mask).tobytes())
        pol = self._cache.get(key)
        if pol is not None:
            return pol
        ts = self.ts
        n = ts.num_regions
        goal = letter_mask[self.region_letters]
        src = np.repeat(np.arange(n), np.diff(ts.edge_ptr))
        # distance to the goal regions (0 on them), on the reversed graph from a super
        # source; in "safe" mode only through regions that keep the automaton state
        inner = usable = np.ones(len(src), bool)
        if stay_mask is not None:
            stay = stay_mask[self.region_letters]
            # the first step may leave any region (its label is already read)
            usable = stay[ts.edge_dst] | goal[ts.edge_dst]
            inner = stay[src] & usable
        rows = np.concatenate([ts.edge_dst[inner].astype(np.int64), np.full(int(goal.sum()), n)])
        cols = np.concatenate([src[inner], np.flatnonzero(goal)])
        w = np.concatenate([ts.edge_weight[inner], np.zeros(int(goal.sum()))])
        d0 = dijkstra(_min_csr(rows, cols, w, n + 1), directed=True, indices=n)[:n]
        val = np.where(usable, ts.edge_weight + d0[ts.edge_dst], np.inf)
        best = np.full(n, np.inf)
        np.minimum.at(best, src, val)
        fin = np.isfinite(val)
        ok = np.zeros(len(val), bool)
        b = best[src[fin]]
        ok[fin] = np.abs(val[fin] - b) <= _TOL * np.maximum(1.0, np.abs(b))
        # canonical: smallest input index, then smallest successor (edges are sorted so)
        pol = np.full(n, -1, np.int32)
        e_ok = np.flatnonzero(ok)
        r_ok = src[e_ok]
        key2 = np.lexsort((ts.edge_dst[e_ok], ts.edge_input[e_ok], r_ok))
        e_ok, r_ok = e_ok[key2], r_ok[key2]
        firsts = np.ones(len(r_ok), bool)
        firsts[1:] = r_ok[1:] != r_ok[:-1]
        pol[r_ok[firsts]] = ts.edge_input[e_ok[firsts]]
        self._cache[key] = pol
        return pol

    def action(self, s: int, q: int) -> int | None:
        """The fast expert's input in MDP state ``s`` with automaton state ``q``."""
        qh = self._next.get(int(q))
        if qh is None:
            return None
        row = np.asarray(self.dra.delta)[int(q)]
        if (row == qh).all():
            return None  # every letter leads to q_hat: nothing to steer (phi' is true)
        pol = self._policy_for(row == qh, (row == int(q)) if self.mode == "safe" else None)
        u = int(pol[self._region(s)])
        return None if u < 0 else u

    def action_literal(self, s: int, q: int) -> int | None:
        """Algorithm 2 as written: translate ``phi'``, build ``T x R_phi'``, synthesise."""
        from ..automata import translate
        from ..ltl import F, U, X
        qh = self._next.get(int(q))
        if qh is None:
            return None
        row = np.asarray(self.dra.delta)[int(q)]
        mask = row == qh
        if mask.all():
            return None  # phi' is equivalent to true: nothing to steer
        key = np.packbits(mask).tobytes()
        aut = self._literal_automata.get(key)
        if aut is None:
            goal = letters_formula(self.dra, mask)
            if self.mode == "safe":
                phi = X(U(letters_formula(self.dra, row == int(q)), goal))
            else:
                phi = X(F(goal))
            aut = translate(phi)
            self._literal_automata[key] = aut
        labels = dict(self.ts.labels)
        for a in aut.aps:
            labels.setdefault(a, np.zeros(self.ts.num_regions, bool))
        rpa = build_rpa(self.ts, aut, initial=self._region(s), labels=labels)
        try:
            run = synthesize(rpa)
        except NoAcceptingRun:
            return None
        return run.first_action()
