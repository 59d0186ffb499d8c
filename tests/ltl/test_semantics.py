"""The lasso semantics oracle on hand-checked cases.

Cases follow the definitions of [BK08, Def. 5.6] (satisfaction of until, next,
eventually, always on infinite words) and classic textbook examples; each word is
written as prefix . loop^omega with letters as sets of true propositions.
"""

import pytest
from hypothesis import given, settings

from pmc_kit.ltl import holds, parse_ltl
from pmc_kit.ltl.semantics import truth_vector
from _strategies import formulas, lassos

E = frozenset()
A = frozenset({"a"})
B = frozenset({"b"})
AB = frozenset({"a", "b"})


@pytest.mark.parametrize("formula, prefix, loop, expected", [
    # propositions read the first letter
    ("a", [A], [E], True),
    ("a", [E], [A], False),
    ("a", [], [A, E], True),
    # next reads the second letter; X at the end of the loop wraps around
    ("X a", [E], [A], True),
    ("X a", [A], [E], False),
    ("X X a", [], [E, A], False),
    ("X X a", [], [A, E], True),
    ("X X X a", [E], [E, A], False),
    ("X X X a", [E], [A, E], True),
    ("X X X a", [E, E], [E, A], True),
    # eventually / always
    ("F a", [E, E, E], [A, E], True),
    ("F a", [A], [E], True),
    ("F a", [], [E], False),
    ("G a", [A, A], [A], True),
    ("G a", [A], [A, E], False),
    # infinitely often / eventually always: only the loop matters
    ("G F a", [E, E], [A, E], True),
    ("G F a", [A, A, A], [E], False),
    ("F G a", [E, E], [A], True),
    ("F G a", [A], [A, E], False),
    # until: b must come, a holds strictly before
    ("a U b", [A, A], [B], True),
    ("a U b", [A, E], [B], False),
    ("a U b", [], [A], False),          # a forever but no b
    ("a U b", [B], [E], True),          # b at once
    ("a U b", [], [A, A, B], True),     # b inside the loop
    # weak until holds also when a holds forever
    ("a W b", [], [A], True),
    ("a W b", [A], [E], False),
    # release: b until and including the first a (or forever)
    ("a R b", [], [B], True),
    ("a R b", [B, AB], [E], True),
    ("a R b", [B, A], [E], False),      # a without b: the release point needs b too
    ("a R b", [E], [B], False),
    # strong release needs the release point
    ("a M b", [], [B], False),
    ("a M b", [B], [AB, E], True),
    # response: every a is followed by a b
    ("G(a -> F b)", [A], [E, B], True),
    ("G(a -> F b)", [B], [A], False),
    ("G(a -> X b)", [], [A, E], False),
    ("G(a -> X b)", [], [A, B], True),
    ("G(a -> X b)", [], [A, B, E], True),
    # Boolean connectives
    ("a xor b", [A], [E], True),
    ("a xor b", [AB], [E], False),
    ("a <-> b", [E], [AB], True),
    ("a -> b", [E], [E], True),
    # the paper's style of task: A, then T; and its full task
    ("F(a & F t)", [E, {"t"}, A, E, {"t"}], [E], True),
    ("F(a & F t)", [{"t"}, A], [E], False),
    ("F(a & F(b & F t)) & G F a & G F b & G !c", [E, A, B], [{"t"}, A, B], True),
    ("F(a & F(b & F t)) & G F a & G F b & G !c", [E, A, B], [{"t", "c"}, A, B], False),
])
def test_hand_checked(formula, prefix, loop, expected):
    assert holds(parse_ltl(formula), prefix, loop) is expected


def test_letters_as_mappings():
    assert holds(parse_ltl("a & !b"), [{"a": True, "b": False}], [{}])


def test_string_letters_rejected():
    with pytest.raises(TypeError, match="collection of AP names"):
        holds(parse_ltl("a"), [], ["a"])


def test_empty_loop_rejected():
    with pytest.raises(ValueError, match="non-empty"):
        holds(parse_ltl("a"), [A], [])


@given(formulas(), lassos())
@settings(max_examples=400, deadline=None)
def test_expansion_laws(f, lasso):
    """Fixpoint characterisations hold at every position of the lasso."""
    prefix, loop = lasso
    n = len(prefix) + len(loop)
    succ = [i + 1 for i in range(n)]
    succ[-1] = len(prefix)
    g = parse_ltl(f"({f}) U (b)")
    vg, va, vb = (truth_vector(x, prefix, loop) for x in (g, f, parse_ltl("b")))
    for i in range(n):
        assert vg[i] == (vb[i] or (va[i] and vg[succ[i]]))
    # a word and its rotation into the loop agree at the shifted position
    rot_prefix = prefix + loop[:1]
    rot_loop = loop[1:] + loop[:1]
    assert holds(f, prefix, loop) == holds(f, rot_prefix, rot_loop)
    # unrolling the loop twice does not change the truth value
    assert holds(f, prefix, loop) == holds(f, prefix + loop, loop + loop)
    # negation
    assert holds(parse_ltl(f"!({f})"), prefix, loop) == (not holds(f, prefix, loop))
