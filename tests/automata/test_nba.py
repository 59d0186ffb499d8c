import random

import pytest

from pmc_kit.automata import NBA, ltl_to_tgba
from pmc_kit.automata.alphabet import ap_guard, full_guard, guard_cubes, guard_letters
from pmc_kit.ltl import holds, parse_ltl
from _randgen import random_formula, random_lasso, random_nba


def test_guards():
    k = 3
    assert guard_letters(ap_guard(k, 1)) == [2, 3, 6, 7]
    assert guard_letters(full_guard(2)) == [0, 1, 2, 3]
    for g in [0, 1, 0b10110110, full_guard(3), ap_guard(3, 2)]:
        cubes = guard_cubes(g, k)
        back = 0
        for c in cubes:
            cg = full_guard(k)
            for v, val in c.items():
                cg &= ap_guard(k, v) if val else ~ap_guard(k, v)
            back |= cg & full_guard(k)
        assert back == g


def test_hand_built_fg_a():
    a = ap_guard(1, 0)
    n = NBA(("a",), 2, [0], [[(full_guard(1), 0, 0), (a, 1, 0)], [(a, 1, 1)]], 1)
    assert n.accepts([set()], [{"a"}])
    assert not n.accepts([], [{"a"}, set()])
    assert n.is_weak() and not n.is_deterministic()


@pytest.mark.parametrize("seed", range(30))
def test_reductions_preserve_language(seed):
    rng = random.Random(seed)
    n = random_nba(rng, max_states=5, max_acc=3)
    variants = [n.trim(), n.reduce(), n.degeneralize(), n.simulation_reduce()]
    for _ in range(50):
        pre, loop = random_lasso(rng, ("a", "b"), 4, 4)
        want = n.accepts(pre, loop)
        for v in variants:
            assert v.accepts(pre, loop) == want
    assert variants[2].num_acc == 1


def test_tgba_random_formulas():
    rng = random.Random(11)
    for _ in range(150):
        f = random_formula(rng, rng.randint(1, 12), ("a", "b", "c"))
        a = ltl_to_tgba(f)
        raw = ltl_to_tgba(f, reduce=False)
        for _ in range(10):
            pre, loop = random_lasso(rng, ("a", "b", "c"))
            h = holds(f, pre, loop)
            assert a.accepts(pre, loop) == h, (str(f), pre, loop)
            assert raw.accepts(pre, loop) == h, (str(f), pre, loop)


def test_tgba_sizes():
    assert ltl_to_tgba(parse_ltl("G F a & G F b")).num_states == 1
    assert ltl_to_tgba(parse_ltl("F a")).num_states == 2
    assert ltl_to_tgba(parse_ltl("false")).num_states == 0
    assert ltl_to_tgba(parse_ltl("true")).num_states == 1
