"""Graph algorithms, qualitative precomputations and MEC decomposition vs brute force."""

from __future__ import annotations

import itertools

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from _checker_models import exact_opt_reach, num_schedulers, random_model
from pmc_kit.checker.dtmc import scheduler_reach
from pmc_kit.checker.graph import (bottom_sccs, concat_ranges, exists_reach, forall_reach, prob0a,
                                   prob0e, prob1a, prob1e, scc, state_graph)
from pmc_kit.checker.mec import mec_decomposition
from pmc_kit.explicit import SparseMDP


def _nx_graph(m, state_mask=None, choice_mask=None):
    G = nx.DiGraph()
    n = m.num_states
    sm = np.ones(n, bool) if state_mask is None else state_mask
    cm = np.ones(m.num_choices, bool) if choice_mask is None else choice_mask
    G.add_nodes_from(np.flatnonzero(sm).tolist())
    for s in range(n):
        if not sm[s]:
            continue
        for a in m.choices(s):
            if not cm[a]:
                continue
            cols, probs = m.successors(a)
            for t, p in zip(cols, probs):
                if p > 0 and sm[t]:
                    G.add_edge(s, int(t))
    return G


def _partition(labels):
    out = {}
    for s, l in enumerate(labels):
        if l >= 0:
            out.setdefault(int(l), set()).add(s)
    return sorted((frozenset(v) for v in out.values()), key=min)


def brute_mecs(m, state_mask=None, choice_mask=None):
    """MECs by definition: maximal strongly connected state sets closed under some choice."""
    n = m.num_states
    sm = np.ones(n, bool) if state_mask is None else state_mask
    cm = np.ones(m.num_choices, bool) if choice_mask is None else choice_mask
    cand = np.flatnonzero(sm).tolist()
    ecs = []
    for r in range(1, len(cand) + 1):
        for T in itertools.combinations(cand, r):
            Ts = set(T)
            inside = {}
            for s in T:
                inside[s] = [a for a in m.choices(s) if cm[a] and
                             all(int(t) in Ts for t, p in zip(*m.successors(a)) if p > 0)]
            if any(not v for v in inside.values()):
                continue
            G = nx.DiGraph()
            G.add_nodes_from(T)
            for s, acts in inside.items():
                for a in acts:
                    for t, p in zip(*m.successors(a)):
                        if p > 0:
                            G.add_edge(s, int(t))
            if nx.is_strongly_connected(G):
                ecs.append((frozenset(T), frozenset(a for v in inside.values() for a in v)))
    maximal = [e for e in ecs if not any(e[0] < f[0] for f in ecs)]
    return sorted(maximal, key=lambda e: min(e[0]))


def test_concat_ranges():
    assert concat_ranges(np.array([0, 5, 2]), np.array([3, 5, 4])).tolist() == [0, 1, 2, 2, 3]
    assert concat_ranges(np.array([], np.int64), np.array([], np.int64)).size == 0


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31), st.integers(1, 14), st.booleans())
def test_scc_and_bottom_vs_networkx(seed, n, restrict):
    rng = np.random.default_rng(seed)
    m, _ = random_model(rng, n)
    sm = rng.random(n) < 0.7 if restrict else None
    cm = rng.random(m.num_choices) < 0.7 if restrict else None
    G = _nx_graph(m, sm, cm)
    k, lab = scc(m, sm, cm)
    assert _partition(lab) == sorted((frozenset(c) for c in nx.strongly_connected_components(G)),
                                     key=min)
    assert k == len(set(lab[lab >= 0].tolist()))
    # numbered by smallest state
    firsts = [int(np.flatnonzero(lab == i)[0]) for i in range(k)]
    assert firsts == sorted(firsts)
    kb, labb = bottom_sccs(m, sm, cm)
    C = nx.condensation(G)
    expect = sorted((frozenset(C.nodes[x]["members"]) for x in C if C.out_degree(x) == 0), key=min)
    assert _partition(labb) == expect
    assert kb == len(expect)


def test_state_graph_ignores_zero_probabilities():
    m = SparseMDP.from_dict({0: {"a": {0: 0.0, 1: 1.0}}, 1: {"a": {1: 1.0}}})
    G = state_graph(m).tocoo()
    assert sorted(zip(G.row.tolist(), G.col.tolist())) == [(0, 1), (1, 1)]
    k, lab = mec_decomposition(m).num_mecs, mec_decomposition(m).mec_of_state
    assert k == 1 and lab.tolist() == [-1, 0]


@settings(max_examples=120, deadline=None)
@given(st.integers(0, 2**31), st.integers(1, 7), st.sampled_from(["none", "states", "choices"]))
def test_mec_vs_brute_force(seed, n, restrict):
    rng = np.random.default_rng(seed)
    m, _ = random_model(rng, n, p_self=0.5)
    sm = rng.random(n) < 0.75 if restrict == "states" else None
    cm = rng.random(m.num_choices) < 0.75 if restrict == "choices" else None
    dec = mec_decomposition(m, sm, cm)
    got = [(frozenset(s.tolist()), frozenset(c.tolist())) for s, c in dec.mecs()]
    assert got == brute_mecs(m, sm, cm)
    assert dec.num_mecs == len(got)
    # label array and choice mask agree with the list
    for i, (s, c) in enumerate(dec.mecs()):
        assert (dec.mec_of_state[s] == i).all()
        assert (dec.mec_of_choice[c] == i).all()
    assert dec.choice_mask.sum() == sum(len(c) for _, c in got)


def test_mec_examples():
    # two MECs {0,1} (choices a) and {3}; state 2's only choice may leave to 3
    m = SparseMDP.from_dict({
        0: {"a": {1: 1.0}, "b": {2: 0.5, 0: 0.5}},
        1: {"a": {0: 0.5, 1: 0.5}},
        2: {"a": {3: 0.5, 0: 0.5}},
        3: {"a": {3: 1.0}},
    })
    dec = mec_decomposition(m)
    assert dec.mec_of_state.tolist() == [0, 0, -1, 1]
    assert np.flatnonzero(dec.choice_mask).tolist() == [0, 2, 4]  # b may leave to 2
    m2 = SparseMDP.from_dict({
        0: {"a": {1: 1.0}, "b": {2: 1.0}},
        1: {"a": {0: 1.0}},
        2: {"a": {3: 1.0}},
        3: {"a": {3: 1.0}},
    })
    dec = mec_decomposition(m2)
    assert dec.mec_of_state.tolist() == [0, 0, -1, 1]
    assert np.flatnonzero(dec.choice_mask).tolist() == [0, 2, 4]
    dec = mec_decomposition(m2, state_mask=np.array([True, False, True, True]))
    assert dec.mec_of_state.tolist() == [-1, -1, -1, 0]


def _exact_sets(trans, m):
    tgt = np.flatnonzero(m.labels["target"]).tolist()
    sty = np.flatnonzero(m.labels["stay"]).tolist()
    return exact_opt_reach(trans, tgt, sty)


@pytest.mark.parametrize("seed", range(40))
def test_prob01_vs_exact(seed):
    rng = np.random.default_rng(1000 + seed)
    n = int(rng.integers(1, 7))
    m, trans = random_model(rng, n)
    if num_schedulers(trans) > 400:
        pytest.skip("too many schedulers")
    vmax, vmin = _exact_sets(trans, m)
    T, Sy = m.labels["target"], m.labels["stay"]
    assert prob0a(m, T, Sy).tolist() == [v == 0 for v in vmax]
    assert prob1e(m, T, Sy).tolist() == [v == 1 for v in vmax]
    assert prob0e(m, T, Sy).tolist() == [v == 0 for v in vmin]
    assert prob1a(m, T, Sy).tolist() == [v == 1 for v in vmin]
    assert (~forall_reach(m, T, Sy) == prob0e(m, T, Sy)).all()
    # the prob1e scheduler achieves probability 1
    one, ch = prob1e(m, T, Sy, return_choices=True)
    sched = np.where(ch >= 0, ch, m.row_group_start[:-1])
    val = scheduler_reach(m, sched, T, Sy).values
    assert np.allclose(val[one], 1.0, atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31), st.integers(1, 12))
def test_exists_reach_choices_move_closer(seed, n):
    rng = np.random.default_rng(seed)
    m, _ = random_model(rng, n)
    T, Sy = m.labels["target"], m.labels["stay"]
    cm = rng.random(m.num_choices) < 0.8
    reached, ch = exists_reach(m, T, Sy, cm, return_choices=True)
    G = _nx_graph(m, None, cm)
    # reference: backwards BFS distances
    dist = {int(t): 0 for t in np.flatnonzero(T)}
    frontier = list(dist)
    while frontier:
        nxt = []
        for t in frontier:
            for p in G.predecessors(t):
                if p not in dist and Sy[p] and not T[p]:
                    dist[p] = dist[t] + 1
                    nxt.append(p)
        frontier = nxt
    assert sorted(dist) == np.flatnonzero(reached).tolist()
    for s in range(n):
        if reached[s] and not T[s]:
            a = int(ch[s])
            assert a in m.choices(s) and cm[a]
            succ = [int(t) for t, p in zip(*m.successors(a)) if p > 0]
            assert any(dist.get(t, 10**9) == dist[s] - 1 for t in succ)
        else:
            assert ch[s] == -1


# ---------------------------------------------------------------------------
# naive set-based reference implementations, for medium-sized models
def _succ(m, a):
    return {int(t) for t, p in zip(*m.successors(a)) if p > 0}


def naive_forall(m, T, R):
    X = set(np.flatnonzero(T).tolist())
    changed = True
    while changed:
        changed = False
        for s in range(m.num_states):
            if s not in X and R[s] and all(_succ(m, a) & X for a in m.choices(s)):
                X.add(s)
                changed = True
    return X


def naive_exists(m, T, R, allowed=None):
    X = set(np.flatnonzero(T).tolist())
    changed = True
    while changed:
        changed = False
        for s in range(m.num_states):
            if s not in X and R[s] and any((allowed is None or a in allowed) and _succ(m, a) & X
                                           for a in m.choices(s)):
                X.add(s)
                changed = True
    return X


def naive_prob1e(m, T, R):
    U = naive_exists(m, T, R)
    while True:
        allowed = {a for s in U for a in m.choices(s) if _succ(m, a) <= U}
        R2 = np.array([bool(R[s]) and s in U for s in range(m.num_states)])
        V = naive_exists(m, T, R2, allowed)
        if V == U:
            return U
        U = V


def naive_mecs(m):
    """The classic iterative algorithm with python sets and networkx SCCs."""
    n = m.num_states
    alive = {s: set(m.choices(s)) for s in range(n)}
    while True:
        G = nx.DiGraph()
        G.add_nodes_from(alive)
        for s, acts in alive.items():
            for a in acts:
                G.add_edges_from((s, t) for t in _succ(m, a))
        comp = {}
        for i, cset in enumerate(nx.strongly_connected_components(G)):
            for s in cset:
                comp[s] = i
        changed = False
        for s in list(alive):
            keep = {a for a in alive[s] if all(t in alive and comp.get(t) == comp[s]
                                               for t in _succ(m, a))}
            if keep != alive[s]:
                changed = True
                alive[s] = keep
            if not keep:
                del alive[s]
                changed = True
        if not changed:
            groups = {}
            for s in alive:
                groups.setdefault(comp[s], set()).add(s)
            out = [(frozenset(g), frozenset(a for s in g for a in alive[s])) for g in groups.values()]
            return sorted(out, key=lambda e: min(e[0]))


def _medium_model(seed, n):
    rng = np.random.default_rng(seed)
    return random_model(rng, n, max_actions=3, max_succ=3, p_absorb=0.1, p_self=0.4)[0]


@pytest.fixture
def scalar_threshold():
    import pmc_kit.checker.search as g
    old = g.SCALAR_FRONTIER
    yield g
    g.SCALAR_FRONTIER = old


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("threshold", [0, 10**9])  # vectorised rounds / scalar worklist
def test_fixpoints_and_mecs_vs_naive_medium(seed, threshold, scalar_threshold):
    scalar_threshold.SCALAR_FRONTIER = threshold
    n = 30 + 15 * seed
    m = _medium_model(seed, n)
    T, Sy = m.labels["target"], m.labels["stay"]
    for R in (np.ones(n, bool), Sy):
        assert set(np.flatnonzero(forall_reach(m, T, R)).tolist()) == naive_forall(m, T, R)
        assert set(np.flatnonzero(exists_reach(m, T, R)).tolist()) == naive_exists(m, T, R)
        assert set(np.flatnonzero(prob1e(m, T, R)).tolist()) == naive_prob1e(m, T, R)
        # prob1a: complement of "can reach a Pmin=0 state avoiding the target"
        zero = prob0e(m, T, R)
        bad = naive_exists(m, zero, R & ~T)
        assert set(np.flatnonzero(prob1a(m, T, R)).tolist()) == set(range(n)) - bad
    dec = mec_decomposition(m)
    got = [(frozenset(s.tolist()), frozenset(c.tolist())) for s, c in dec.mecs()]
    assert got == naive_mecs(m)
