"""States on accepting cycles and states with a non-empty language, against the
transitive closure of the automaton graph."""

import numpy as np
import pytest

from pmc_kit.automata import DRA
from pmc_kit.automata.emptiness import accepting_cycle_states, nonempty_states
from pmc_kit.automata.graph import table_edges


def _closure(adj: np.ndarray) -> np.ndarray:
    """``R[p, q]``: a path of one edge or more from p to q (Warshall)."""
    r = adj.copy()
    for k in range(r.shape[0]):
        r |= r[:, k:k + 1] & r[k:k + 1, :]
    return r


def _adjacency(d: DRA, keep: np.ndarray) -> np.ndarray:
    n = d.num_states
    adj = np.zeros((n, n), dtype=bool)
    for q in range(n):
        for t in d.delta[q].tolist():
            if keep[q] and keep[t]:
                adj[q, t] = True
    return adj


def _random_dra(rng) -> DRA:
    n = int(rng.integers(1, 25))
    k = int(rng.integers(0, 3))
    p = int(rng.integers(0, 4))
    m = int(rng.integers(1, n + 1))
    delta = rng.integers(0, m, (n, 1 << k))
    if rng.random() < 0.3:  # chains: few cycles
        delta = np.minimum(np.arange(n)[:, None] + rng.integers(0, 2, (n, 1 << k)), n - 1)
    return DRA(tuple("ab"[:k]), delta, int(rng.integers(0, n)), rng.random((p, n)) < 0.25,
               rng.random((p, n)) < 0.3)


@pytest.mark.parametrize("seed", range(4))
def test_accepting_cycle_states_match_the_closure(seed):
    rng = np.random.default_rng(seed)
    for _ in range(150):
        d = _random_dra(rng)
        got = accepting_cycle_states(d)
        assert got.dtype == bool and got.shape == (d.num_pairs, d.num_states)
        for i in range(d.num_pairs):
            r = _closure(_adjacency(d, ~d.fin[i]))
            seeds = d.inf[i] & ~d.fin[i]
            want = (r[:, seeds] & r[seeds, :].T).any(axis=1)
            assert np.array_equal(got[i], want), (d.delta.tolist(), d.fin.tolist(), d.inf.tolist())
            assert np.array_equal(accepting_cycle_states(d, i), want)
        # edges between components may be left out
        src, dst = table_edges(d.delta)
        assert np.array_equal(accepting_cycle_states(d, edges=(src, dst)), got)


@pytest.mark.parametrize("seed", range(4))
def test_nonempty_states_match_the_closure(seed):
    rng = np.random.default_rng(10 + seed)
    for _ in range(150):
        d = _random_dra(rng)
        good = np.zeros(d.num_states, dtype=bool)
        for i in range(d.num_pairs):
            r = _closure(_adjacency(d, ~d.fin[i]))
            seeds = d.inf[i] & ~d.fin[i]
            good |= (r[:, seeds] & r[seeds, :].T).any(axis=1)
        reach = _closure(_adjacency(d, np.ones(d.num_states, dtype=bool)))
        want = good | (reach[:, good].any(axis=1) if good.any() else good)
        assert np.array_equal(nonempty_states(d), want)
        # a state's language is non-empty iff the automaton started there is not empty
        for q in range(d.num_states):
            assert want[q] == (not DRA(d.aps, d.delta, q, d.fin, d.inf).trim().is_empty())


def test_fin_self_loop_is_no_accepting_cycle():
    # state 0: Inf and Fin with a self-loop; state 1: Inf only, reached from 0
    d = DRA((), [[0], [1]], 0, [[True, False]], [[True, False]])
    assert accepting_cycle_states(d, 0).tolist() == [False, False]
    d = DRA((), [[1], [1]], 0, [[True, False]], [[False, True]])
    assert accepting_cycle_states(d).tolist() == [[False, True]]
    assert nonempty_states(d).tolist() == [True, True]
