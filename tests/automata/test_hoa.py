import random

import pytest

from pmc_kit.automata import DRA, NBA, parse_hoa, to_dot, to_hoa, translate, translate_nba
from pmc_kit.automata.hoa import read_hoa
from pmc_kit.errors import HoaSyntaxError, UnsupportedError
from _randgen import random_lasso


def same_language(x, y, aps, rng, n=80):
    for _ in range(n):
        pre, loop = random_lasso(rng, aps, 4, 4)
        assert x.accepts(pre, loop) == y.accepts(pre, loop), (pre, loop)


@pytest.mark.parametrize("f", ["G F a & G F b & G !c", "F G a | G F b", "a U (b R c)",
                               "(G F a -> G F b) & F c", "false", "true", "X X a"])
def test_round_trip(f):
    rng = random.Random(0)
    d = translate(f)
    text = to_hoa(d)
    assert "acc-name: Rabin" in text
    back = parse_hoa(text)
    assert isinstance(back, DRA)
    assert back.num_states == d.num_states
    n = translate_nba(f)
    back_n = parse_hoa(to_hoa(n))
    aps = tuple(d.aps) or ("a",)
    same_language(d, back, aps, rng)
    same_language(d, back_n, aps, rng)
    assert to_dot(d).startswith("digraph") and to_dot(n).startswith("digraph")


SPOT_PARITY = """HOA: v1
name: "FGa | GFb"
States: 2
Start: 0
AP: 2 "a" "b"
acc-name: parity min even 3
Acceptance: 3 Inf(0) | (Fin(1) & Inf(2))
properties: trans-labels explicit-labels trans-acc complete
properties: deterministic
--BODY--
State: 0
[!0&!1] 0 {1}
[0&!1] 1 {2}
[1] 0 {0}   /* comment /* nested */ here */
State: 1
[!0&!1] 0 {1}
[0&!1] 1 {2}
[1] 1 {0}
--END--
"""


def test_read_parity_transition_based():
    d = parse_hoa(SPOT_PARITY)
    assert isinstance(d, DRA)
    assert d.accepts([], [{"b"}, set()])          # GF b
    assert d.accepts([set()], [{"a"}])            # FG a
    assert not d.accepts([], [{"a"}, set()])


GBA = """HOA: v1
States: 1
Start: 0
AP: 2 "a" "b"
Alias: @a 0
Acceptance: 2 Inf(0)&Inf(1)
--BODY--
State: 0
[@a & !1] 0 {0}
[!@a & 1] 0 {1}
[t] 0
--END--
"""


def test_read_generalised_buchi_nondeterministic():
    n = parse_hoa(GBA)
    assert isinstance(n, NBA) and n.num_acc == 2
    assert n.accepts([], [{"a"}, {"b"}])
    assert not n.accepts([], [{"a"}])
    d = parse_hoa(GBA, kind="nba")
    assert isinstance(d, NBA)


IMPLICIT = """HOA: v1
States: 2
Start: 0
AP: 1 "p"
acc-name: Buchi
Acceptance: 1 Inf(0)
properties: implicit-labels state-acc deterministic
--BODY--
State: 0
0 1
State: 1 {0}
0 1
--END--
"""


def test_implicit_labels_state_acc():
    d = parse_hoa(IMPLICIT)
    assert d.accepts([], [{"p"}]) and not d.accepts([{"p"}], [set()])


STATE_LABELS = """HOA: v1
States: 2
Start: 0
AP: 1 "p"
Acceptance: 1 Fin(0)
--BODY--
State: [0] 0
1
State: [!0] 1 {0}
0
--END--
"""


def test_state_labels_cobuchi():
    d = parse_hoa(STATE_LABELS)
    assert isinstance(d, DRA)
    assert d.is_empty()   # p and !p alternate, so state 1 is visited infinitely often


def test_streett_condition_becomes_rabin():
    text = """HOA: v1
States: 1
Start: 0
AP: 2 "a" "b"
Acceptance: 2 Fin(0) | Inf(1)
--BODY--
State: 0
[0&!1] 0 {0}
[1] 0 {1}
[!0&!1] 0
--END--
"""
    d = parse_hoa(text)  # GF a -> GF b
    assert d.accepts([], [{"a"}, {"b"}])
    assert not d.accepts([], [{"a"}])
    assert d.accepts([], [set()])


@pytest.mark.parametrize("text,where", [
    ("HOA: v1\nStates: 1\nStart: 0\nAP: 1 \"a\"\nAcceptance: 1 Inf(3)\n--BODY--\n--END--\n", (5, 19)),
    ("HOA: v1\nStates: 1\nStart: 0\nAcceptance: 0 t\n--BODY--\nState: 0\n[0] 0\n--END--\n", (7, 2)),
    ("HOA: v1\nStates: 1\nStart: 0\nAcceptance: 0 t\n--BODY--\nState: 0\n[t] 5\n--END--\n", (7, 5)),
    ("HOA: v1\nStates: 1\n--BODY--\n--END--\n", None),
    ("HOA: v1\nStates: 1\nStart: 0\nAcceptance: 0 t\n--BODY--\nState: 0\n[t] 0 {\n", None),
    ("nonsense", (1, 1)),
    ("HOA: v1\nStates: 1 $\n", (2, 11)),
])
def test_syntax_errors(text, where):
    with pytest.raises(HoaSyntaxError) as e:
        parse_hoa(text)
    if where is not None:
        assert (e.value.line, e.value.column) == where, str(e.value)


def test_alternating_unsupported():
    text = "HOA: v1\nStates: 2\nStart: 0&1\nAcceptance: 0 t\n--BODY--\n--END--\n"
    with pytest.raises(UnsupportedError):
        parse_hoa(text)


def test_read_hoa_raw():
    with pytest.deprecated_call():
        a = read_hoa(SPOT_PARITY)
    assert a.name == "FGa | GFb" and a.num_states == 2 and "deterministic" in a.properties


def test_hoa_automaton_name_is_deprecated():
    import pmc_kit.automata.hoa as hoa
    with pytest.deprecated_call():
        cls = hoa.HoaAutomaton
    with pytest.deprecated_call():
        assert isinstance(read_hoa(GBA), cls)
    with pytest.raises(AttributeError):
        hoa.NoSuchName
