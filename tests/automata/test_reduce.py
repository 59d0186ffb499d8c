"""Language-checked reductions: the inclusion test and the state merging."""

import itertools
import random

import numpy as np
import pytest

from pmc_kit.automata import DRA, translate
from pmc_kit.automata.reduce import equivalent, inclusion_matrix, merge_equivalent_states
from pmc_kit.ltl import holds, parse_ltl
from _randgen import random_lasso


def random_dra(rng, k, n, p, init=0):
    L = 1 << k
    delta = [[rng.randrange(n) for _ in range(L)] for _ in range(n)]
    fin = [[rng.random() < 0.3 for _ in range(n)] for _ in range(p)]
    inf = [[rng.random() < 0.4 for _ in range(n)] for _ in range(p)]
    return DRA(("a", "b")[:k], delta, init, fin, inf)


def from_state(d: DRA, q: int) -> DRA:
    return DRA(d.aps, d.delta, q, d.fin, d.inf)


def all_lassos(max_prefix, max_loop):
    letters = [set(), {"a"}]
    out = []
    for lp in range(max_prefix + 1):
        for pre in itertools.product(letters, repeat=lp):
            for ll in range(1, max_loop + 1):
                for loop in itertools.product(letters, repeat=ll):
                    out.append((list(pre), list(loop)))
    return out


LASSOS = all_lassos(2, 7)


def accepted(d: DRA, q: int) -> np.ndarray:
    s = from_state(d, q)
    return np.array([s.accepts(pre, loop) for pre, loop in LASSOS])


@pytest.mark.parametrize("seed", range(12))
def test_inclusion_matrix_exhaustive(seed):
    """On tiny automata (one AP, product of at most 4 states) every lasso
    with a prefix of at most 2 and a loop of at most 7 letters is tried, so
    non-inclusion always has a witness among them."""
    rng = random.Random(seed)
    d1 = random_dra(rng, 1, rng.randint(1, 2), rng.randint(0, 2))
    d2 = random_dra(rng, 1, rng.randint(1, 2), rng.randint(0, 2))
    m = inclusion_matrix(d1, d2)
    acc1 = [accepted(d1, q) for q in range(d1.num_states)]
    acc2 = [accepted(d2, q) for q in range(d2.num_states)]
    for q1 in range(d1.num_states):
        for q2 in range(d2.num_states):
            brute = not (acc1[q1] & ~acc2[q2]).any()
            assert m[q1, q2] == brute, (seed, q1, q2)


@pytest.mark.parametrize("seed", range(30))
def test_inclusion_matrix_sound(seed):
    """Larger automata: a claimed inclusion is never refuted by random lassos,
    and a lasso in the difference always means non-inclusion."""
    rng = random.Random(100 + seed)
    k = 2
    d1 = random_dra(rng, k, rng.randint(1, 6), rng.randint(0, 3))
    d2 = random_dra(rng, k, rng.randint(1, 6), rng.randint(0, 3))
    m = inclusion_matrix(d1, d2)
    lassos = [random_lasso(rng, ("a", "b"), 4, 6) for _ in range(150)]
    for q1 in range(d1.num_states):
        s1 = from_state(d1, q1)
        a1 = [s1.accepts(p, l) for p, l in lassos]
        for q2 in range(d2.num_states):
            s2 = from_state(d2, q2)
            if any(x and not s2.accepts(p, l) for x, (p, l) in zip(a1, lassos)):
                assert not m[q1, q2]
    # from the initial states, the reachable-product check agrees
    back = inclusion_matrix(d2, d1)
    assert equivalent(d1, d2) == (m[d1.init, d2.init] and back[d2.init, d1.init])


@pytest.mark.parametrize("seed", range(20))
def test_equivalent_to_minimised(seed):
    rng = random.Random(200 + seed)
    d = random_dra(rng, 2, rng.randint(1, 8), rng.randint(0, 3))
    assert equivalent(d, d)
    assert equivalent(d, d.minimize())


@pytest.mark.parametrize("seed", range(40))
def test_merge_preserves_language(seed):
    rng = random.Random(300 + seed)
    d = random_dra(rng, 2, rng.randint(3, 12), rng.randint(1, 3)).minimize()
    m = merge_equivalent_states(d)
    assert m.num_states <= d.num_states
    assert equivalent(m, d)
    for _ in range(150):
        pre, loop = random_lasso(rng, ("a", "b"), 5, 6)
        assert m.accepts(pre, loop) == d.accepts(pre, loop)


def test_merge_shrinks_a_duplicated_cycle():
    # F G a with two copies of the same two states, one pair each; "a then
    # !a" switches copies (not bisimilar: the copies carry different pairs)
    d = DRA(("a",), [[0, 1], [2, 1], [2, 3], [0, 3]], 0,
            [[0, 0, 1, 1], [1, 1, 0, 0]], [[0, 1, 0, 0], [0, 0, 0, 1]])
    assert d.minimize().num_states == 4
    m = merge_equivalent_states(d.minimize())
    assert equivalent(m, d)
    assert m.num_states == 2


DWYER = [
    "G(p0 -> ((p1 -> (!p2 U (!p2 & p3 & X(!p2 U p4)))) U (p2 | G(p1 -> (p3 & XFp4)))))",
    "G(p0 -> ((p1 -> (!p2 U (!p2 & p3 & !p4 & X((!p2 & !p4) U p5)))) U "
    "(p2 | G(p1 -> (p3 & !p4 & X(!p4 U p5))))))",
]


@pytest.mark.parametrize("text", DWYER)
def test_dwyer_response_chain_size_and_language(text):
    """The two Dwyer patterns whose Safra automaton had a 40-state SCC."""
    f = parse_ltl(text)
    d = translate(f)
    assert d.num_states <= 27
    rng = random.Random(7)
    aps = d.aps
    for _ in range(600):
        pre, loop = random_lasso(rng, aps, 6, 8)
        assert d.accepts(pre, loop) == holds(f, pre, loop), (pre, loop)
    # biased lassos: p2 rare, p0 / p1 frequent (the interesting case)
    for _ in range(600):
        def letter():
            return {a for a, pr in zip(aps, (0.5, 0.6, 0.1, 0.6, 0.4, 0.4)) if rng.random() < pr}
        pre = [letter() for _ in range(rng.randint(0, 6))]
        loop = [letter() for _ in range(rng.randint(1, 8))]
        assert d.accepts(pre, loop) == holds(f, pre, loop), (pre, loop)
