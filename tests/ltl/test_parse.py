import pytest
from hypothesis import given, settings

from pmc_kit.ltl import (FALSE, TRUE, And, Ap, Equiv, F, G, Implies, M, Not, Or, R, U, W, X,
                         Xor, parse_ltl, to_latex, to_prism, to_spot)
from _strategies import formulas

a, b, c = Ap("a"), Ap("b"), Ap("c")


@pytest.mark.parametrize("text, expected", [
    # Spot's precedence: unary > U R W M > & > xor > | > -> <->
    ("F a U b", U(F(a), b)),
    ("!a U b", U(Not(a), b)),
    ("a U b & c", And(U(a, b), c)),
    ("a & b | c", Or(And(a, b), c)),
    ("a | b & c", Or(a, And(b, c))),
    ("a xor b & c", Xor(a, And(b, c))),
    ("a | b xor c", Or(a, Xor(b, c))),
    ("a -> b | c", Implies(a, Or(b, c))),
    ("a -> b -> c", Implies(a, Implies(b, c))),
    ("a <-> b -> c", Equiv(a, Implies(b, c))),
    ("a -> b <-> c", Implies(a, Equiv(b, c))),
    ("a U b U c", U(a, U(b, c))),
    ("a U b R c", U(a, R(b, c))),
    ("a W b M c", W(a, M(b, c))),
    ("X a U b", U(X(a), b)),
    ("G F a", G(F(a))),
    ("GFa", G(F(a))),
    ("Fp0", F(Ap("p0"))),
    ("XXa", X(X(a))),
    ("G !c", G(Not(c))),
    ("G!c", G(Not(c))),
    ("!G c", Not(G(c))),
])
def test_precedence(text, expected):
    assert parse_ltl(text) is expected


@pytest.mark.parametrize("variants, expected", [
    (["!a", "~a", "¬a"], Not(a)),
    (["a & b", "a && b", "a /\\ b", "a ∧ b"], And(a, b)),
    (["a | b", "a || b", "a \\/ b", "a ∨ b"], Or(a, b)),
    (["a -> b", "a => b", "a → b"], Implies(a, b)),
    (["a <-> b", "a <=> b", "a ↔ b"], Equiv(a, b)),
    (["a xor b", "a ^ b", "a ⊕ b"], Xor(a, b)),
    (["X a", "○a", "○ a"], X(a)),
    (["F a", "<> a", "◇a"], F(a)),
    (["G a", "[] a", "□a"], G(a)),
    (["a R b", "a V b"], R(a, b)),
    (["true", "1"], TRUE),
    (["false", "0"], FALSE),
])
def test_synonyms(variants, expected):
    for v in variants:
        assert parse_ltl(v) is expected, v


def test_paper_unicode():
    f = parse_ltl("◇(A ∧ ◇T)")
    assert str(f) == "F(A & F T)"
    assert parse_ltl(str(f)) is f
    task = parse_ltl("◇(A ∧ ◇(B ∧ ◇T)) ∧ □◇A ∧ □◇B ∧ □¬C")
    assert task is parse_ltl("F(A & F(B & F T)) & G F A & G F B & G !C")


@pytest.mark.parametrize("text, name", [
    ('"at door"', "at door"),
    ('"F"', "F"),
    ('"U"', "U"),
    ('"a\\"b"', 'a"b'),
    ("goal_1", "goal_1"),
    ("A", "A"),
    ("T", "T"),
    ("Ready", "Ready"),
    ("Unlock", "Unlock"),
    ("trueish", "trueish"),
    ("xor2", "xor2"),
    ("_x", "_x"),
])
def test_propositions(text, name):
    f = parse_ltl(text)
    assert f.op == "ap" and f.name == name
    assert parse_ltl(to_spot(f)) is f


def test_quoted_names_print_quoted():
    assert to_spot(And(Ap("at door"), Ap("U"))) == '"U" & "at door"'
    assert to_spot(Ap("F1")) == '"F1"'      # F1 unquoted would read as F(1)
    assert to_spot(Ap("true")) == '"true"'


def test_whitespace_and_newlines():
    assert parse_ltl("  F(a\n  & G b)\r\n") is F(And(a, G(b)))


@pytest.mark.parametrize("text, spot", [
    ("F(A & F T)", "F(A & F T)"),
    ("G(a -> F b)", "G(a -> F b)"),
    ("(a U b) U c", "(a U b) U c"),
    ("a U (b U c)", "a U (b U c)"),
    ("!(a & b)", "!(a & b)"),
    ("F G a", "F G a"),
    ("(a & b) -> c", "(a & b) -> c"),
    ("X(a | b)", "X(a | b)"),
])
def test_spot_printer(text, spot):
    assert to_spot(parse_ltl(text)) == spot


@given(formulas())
@settings(max_examples=1500, deadline=None)
def test_spot_round_trip(f):
    assert parse_ltl(to_spot(f)) is f


@pytest.mark.parametrize("text, prism", [
    ("F(A & F T)", 'F ("A" & (F "T"))'),
    ("G !c", 'G (!"c")'),
    ("a U b", '"a" U "b"'),
    ("a -> b", '!"a" | "b"'),
    ("a R b", '!(!"a" U !"b")'),
    ("a W b", '("a" U "b") | (G "a")'),
    ("a M b", '"b" U ("a" & "b")'),
    ("a <-> b", '("a" & "b") | (!"a" & !"b")'),
    ("X true", "true"),
])
def test_prism_printer(text, prism):
    assert to_prism(parse_ltl(text)) == prism


def test_prism_printer_avoids_storm_rejected_operators():
    f = parse_ltl("(a W b) R (c -> (a <-> b)) & (a M c) & (a xor b)")
    out = to_prism(f)
    for bad in (" W ", " R ", " M ", "=>", "<=>", "xor", "->"):
        assert bad not in out


def test_latex_printer():
    assert to_latex(parse_ltl("F(A & F T)")) == r"\Diamond (\mathit{A} \wedge \Diamond \mathit{T})"
    assert to_latex(parse_ltl('G !"at_door"')) == r"\Box \neg \mathit{at\_door}"
    assert r"\mathbin{\mathsf{U}}" in to_latex(parse_ltl("a U b"))
