import random

import numpy as np
import pytest

from pmc_kit.automata import DRA
from _randgen import random_lasso


def gf_a():
    # GF a over (a,): state 1 = last letter had a
    return DRA(("a",), [[0, 1], [0, 1]], 0, [[0, 0]], [[0, 1]])


def test_basic_acceptance():
    d = gf_a()
    assert d.num_states == 2 and d.num_pairs == 1 and d.num_letters == 2
    assert d.accepts([], [{"a"}])
    assert not d.accepts([{"a"}], [set()])
    assert d.accepts([], [set(), {"a"}])
    assert d.accepts([], ["a", 0])  # AP names and ints
    assert d.run([{"a"}, set()]) == [0, 1, 0]
    assert d.num_edges() == 4


def test_validation():
    with pytest.raises(ValueError):
        DRA(("a",), [[0, 2], [0, 1]], 0, [[0, 0]], [[0, 1]])
    with pytest.raises(ValueError):
        DRA(("a",), [[0, 1, 0], [0, 1, 1]], 0, [[0, 0]], [[0, 1]])
    with pytest.raises(ValueError):
        gf_a().accepts([], [])


def test_arrays_are_read_only():
    d = gf_a()
    with pytest.raises(ValueError):
        d.delta[0, 0] = 1


def test_with_aps_reorders_and_extends():
    d = gf_a().with_aps(("b", "a"))
    assert d.aps == ("b", "a")
    assert d.accepts([], [{"a", "b"}]) and d.accepts([], [{"a"}])
    assert not d.accepts([], [{"b"}])
    with pytest.raises(ValueError):
        gf_a().with_aps(("b",))


def random_dra(rng, k=2, n=6, p=2):
    L = 1 << k
    delta = [[rng.randrange(n) for _ in range(L)] for _ in range(n)]
    fin = [[rng.random() < 0.3 for _ in range(n)] for _ in range(p)]
    inf = [[rng.random() < 0.4 for _ in range(n)] for _ in range(p)]
    return DRA(("a", "b")[:k], delta, 0, fin, inf)


@pytest.mark.parametrize("seed", range(40))
def test_minimize_preserves_language(seed):
    rng = random.Random(seed)
    d = random_dra(rng, n=rng.randint(1, 8), p=rng.randint(0, 3))
    m = d.minimize()
    assert m.num_states <= d.num_states
    for _ in range(60):
        pre, loop = random_lasso(rng, ("a", "b"), 5, 5)
        assert m.accepts(pre, loop) == d.accepts(pre, loop)
    # deterministic output
    m2 = d.minimize()
    assert np.array_equal(m.delta, m2.delta) and np.array_equal(m.fin, m2.fin)


def test_minimize_merges_copies():
    d2 = DRA(("a",), [[2, 1], [2, 1], [2, 3], [2, 3]], 0, [[0, 0, 0, 0], [0, 0, 0, 0]],
             [[0, 1, 0, 0], [0, 0, 0, 1]])
    m = d2.minimize()
    assert m.num_states == 2 and m.num_pairs == 1


def test_restrict_letters():
    # G F a & G F b restricted to "at most one proposition true"
    from pmc_kit.automata import translate
    d = translate("G F a & G F b")
    r = d.restrict_letters([0, 1, 2])
    assert r.accepts([], [{"a"}, {"b"}])
    assert not r.accepts([], [{"a", "b"}])
    mask = np.array([True, True, True, False])
    assert r.num_states == d.restrict_letters(mask).num_states


def test_empty_and_dbw_queries():
    assert DRA(("a",), [[0, 0]], 0, np.zeros((0, 1)), np.zeros((0, 1))).is_empty()
    assert gf_a().is_deterministic_buchi()
    assert gf_a().minimize().stats()["states"] == 2
