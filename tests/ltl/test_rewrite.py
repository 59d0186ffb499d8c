"""Rewrites preserve the language: checked with the lasso oracle."""

import random
import zlib

import pytest
from hypothesis import given, settings

from pmc_kit.ltl import holds, nnf, parse_ltl, simplify
from pmc_kit.ltl.randltl import random_formula, random_lasso
from pmc_kit.ltl.rewrite import (is_eventual, is_suspendable, is_syntactic_guarantee,
                                 is_syntactic_safety, is_universal)
from pmc_kit.ltl.semantics import truth_vector
from _strategies import formulas, lassos

NNF_OPS = {"tt", "ff", "ap", "!", "&", "|", "X", "F", "G", "U", "R", "W", "M"}


def _is_nnf(f):
    if f.op not in NNF_OPS:
        return False
    if f.op == "!":
        return f.children[0].op == "ap"
    return all(_is_nnf(c) for c in f.children)


def _equivalent_on(f, g, lassos_):
    for prefix, loop in lassos_:
        # compare at every position, which is a stronger check than position 0
        assert (truth_vector(f, prefix, loop) == truth_vector(g, prefix, loop)).all(), \
            (str(f), str(g), prefix, loop)


@given(formulas(max_leaves=10), lassos(), lassos(), lassos())
@settings(max_examples=1200, deadline=None)
def test_nnf_and_simplify_preserve_semantics(f, l1, l2, l3):
    n, s = nnf(f), simplify(f)
    assert _is_nnf(n)
    assert s.size() <= f.size()
    _equivalent_on(f, n, [l1, l2, l3])
    _equivalent_on(f, s, [l1, l2, l3])
    _equivalent_on(f, simplify(n), [l1, l2, l3])


def test_seeded_random_pairs():
    """At least 2,000 (formula, lasso) pairs from a fixed seed, every operator."""
    rng = random.Random(20261212)
    pairs = 0
    for _ in range(700):
        f = random_formula(rng, rng.randint(1, 15), aps=("a", "b", "c", "d"))
        n, s = nnf(f), simplify(f)
        for _ in range(3):
            prefix, loop = random_lasso(rng, aps=("a", "b", "c", "d"))
            want = holds(f, prefix, loop)
            assert holds(n, prefix, loop) == want, (str(f), str(n))
            assert holds(s, prefix, loop) == want, (str(f), str(s))
            pairs += 1
    assert pairs >= 2000


# Each simplification rule, instantiated with random subformulas f, g, h.
RULES = [
    ("F F {f}", "F {f}"),
    ("G G {f}", "G {f}"),
    ("X true", "true"),
    ("F G F {f}", "G F {f}"),
    ("G F G {f}", "F G {f}"),
    ("X G F {f}", "G F {f}"),
    ("{f} U ({f} U {g})", "{f} U {g}"),
    ("({f} U {g}) U {g}", "{f} U {g}"),
    ("{f} R ({f} R {g})", "{f} R {g}"),
    ("({f} R {g}) R {g}", "{f} R {g}"),
    ("{f} W ({f} W {g})", "{f} W {g}"),
    ("({f} W {g}) W {g}", "{f} W {g}"),
    ("{f} M ({f} M {g})", "{f} M {g}"),
    ("({f} M {g}) M {g}", "{f} M {g}"),
    ("{f} U F {g}", "F {g}"),
    ("{f} R G {g}", "G {g}"),
    ("F({f} U {g})", "F {g}"),
    ("F({f} M {g})", "F({f} & {g})"),
    ("G({f} R {g})", "G {g}"),
    ("G({f} W {g})", "G({f} | {g})"),
    ("F({f} & G F {g})", "F {f} & G F {g}"),
    ("F({f} | G F {g})", "F {f} | G F {g}"),
    ("F({f} | F {g})", "F {f} | F {g}"),
    ("G({f} & F G {g})", "G {f} & F G {g}"),
    ("G({f} | G F {g})", "G {f} | G F {g}"),
    ("G({f} & G {g})", "G {f} & G {g}"),
    ("G F X {f}", "G F {f}"),
    ("F G X {f}", "F G {f}"),
    ("F {f} | F {g}", "F({f} | {g})"),
    ("G {f} & G {g}", "G({f} & {g})"),
    ("X {f} & X {g}", "X({f} & {g})"),
    ("X {f} | X {g}", "X({f} | {g})"),
    ("({f} U {h}) & ({g} U {h})", "({f} & {g}) U {h}"),
    ("({f} U {g}) | ({f} U {h})", "{f} U ({g} | {h})"),
    ("({f} R {g}) & ({f} R {h})", "{f} R ({g} & {h})"),
    ("({f} R {h}) | ({g} R {h})", "({f} | {g}) R {h}"),
    ("G F {f} | G F {g}", "G F({f} | {g})"),
    ("F G {f} & F G {g}", "F G({f} & {g})"),
    ("X {f} U X {g}", "X({f} U {g})"),
    ("X {f} R X {g}", "X({f} R {g})"),
    ("{f} & ({f} | {g})", "{f}"),
    ("{f} | ({f} & {g})", "{f}"),
]


@pytest.mark.parametrize("lhs, rhs", RULES)
def test_each_rule_is_an_equivalence(lhs, rhs):
    rng = random.Random(zlib.crc32((lhs + rhs).encode()))
    for _ in range(60):
        sub = {k: str(random_formula(rng, rng.randint(1, 5), aps=("a", "b"))) for k in "fgh"}
        sub = {k: f"({v})" for k, v in sub.items()}
        left, right = parse_ltl(lhs.format(**sub)), parse_ltl(rhs.format(**sub))
        _equivalent_on(left, right, [random_lasso(rng, aps=("a", "b")) for _ in range(6)])


@pytest.mark.parametrize("lhs, rhs", [
    ("F F a", "F a"), ("G G a", "G a"), ("X true", "true"), ("F G F a", "G F a"),
    ("G F G a", "F G a"), ("a U (a U b)", "a U b"), ("(a U b) U b", "a U b"),
    ("a R (a R b)", "a R b"), ("F(a U b)", "F b"), ("G(a R b)", "G b"),
    ("X G F a", "G F a"), ("a U F b", "F b"), ("a R G b", "G b"),
    ("F a | F b", "F(a | b)"), ("G a & G b", "G(a & b)"), ("X a & X b", "X(a & b)"),
    ("G F a | G F b", "G F(a | b)"), ("F G a & F G b", "F G(a & b)"),
    ("F(a & G F b)", "F a & G F b"), ("G(a | F G b)", "G a | F G b"),
    ("a & (a | b)", "a"), ("X a U X b", "X(a U b)"), ("G F X a", "G F a"),
    ("F(b & G F a) & G F a", "F b & G F a"),
])
def test_simplify_applies_rule(lhs, rhs):
    assert simplify(parse_ltl(lhs)) is parse_ltl(rhs)


@pytest.mark.parametrize("keep", ["G F a & G F b", "F G a | F G b", "F(a & F b)", "a U b",
                                  "G(a -> F b)", "F a & F b"])
def test_simplify_keeps_what_does_not_simplify(keep):
    assert simplify(parse_ltl(keep)) is parse_ltl(keep)


@given(formulas(max_leaves=8), lassos(), lassos())
@settings(max_examples=300, deadline=None)
def test_classes_are_semantic(f, l1, l2):
    """Eventual: F f = f.  Universal: G f = f.  Safety/guarantee fragments are closed under NNF."""
    if is_eventual(f):
        _equivalent_on(parse_ltl(f"F({f})"), f, [l1, l2])
    if is_universal(f):
        _equivalent_on(parse_ltl(f"G({f})"), f, [l1, l2])
    if is_suspendable(f):
        _equivalent_on(parse_ltl(f"X({f})"), f, [l1, l2])
    if is_syntactic_safety(f):
        assert is_syntactic_guarantee(nnf(parse_ltl(f"!({f})")))


def test_nnf_examples():
    assert str(nnf(parse_ltl("!(a U G b)"))) == "!a R F !b"
    assert nnf(parse_ltl("!(a W b)")) is parse_ltl("!a M !b")
    assert nnf(parse_ltl("!X(a -> b)")) is parse_ltl("X(a & !b)")
    assert nnf(parse_ltl("!(a M b)")) is parse_ltl("!a W !b")
