import copy
import os
import pickle
import subprocess
import sys

import pytest

from pmc_kit.ltl import (FALSE, TRUE, And, Ap, Equiv, F, G, Implies, M, Not, Or, R, U, W, X,
                         Xor, parse_ltl)
from pmc_kit.ltl.formula import build

a, b, c = Ap("a"), Ap("b"), Ap("c")


def test_hash_consing_identity():
    assert Ap("a") is a
    assert And(a, b) is And(b, a)
    assert U(a, b) is parse_ltl("a U b")
    assert F(And(a, X(b))) is parse_ltl("F(X b & a)")


@pytest.mark.parametrize("lhs, rhs", [
    (lambda: And(a, And(b, TRUE), a), lambda: And(a, b)),
    (lambda: Not(Not(a)), lambda: a),
    (lambda: And(a, FALSE), lambda: FALSE),
    (lambda: Or(a, TRUE), lambda: TRUE),
    (lambda: And(), lambda: TRUE),
    (lambda: Or(), lambda: FALSE),
    (lambda: And(a), lambda: a),
    (lambda: And(a, Not(a)), lambda: FALSE),
    (lambda: Or(a, Not(a), b), lambda: TRUE),
    (lambda: Or(Or(a, b), Or(c, a)), lambda: Or(a, b, c)),
    (lambda: X(TRUE), lambda: TRUE),
    (lambda: F(F(a)), lambda: F(a)),
    (lambda: G(G(a)), lambda: G(a)),
    (lambda: U(TRUE, a), lambda: F(a)),
    (lambda: U(FALSE, a), lambda: a),
    (lambda: U(a, a), lambda: a),
    (lambda: R(FALSE, a), lambda: G(a)),
    (lambda: W(a, FALSE), lambda: G(a)),
    (lambda: M(a, TRUE), lambda: F(a)),
    (lambda: Implies(a, FALSE), lambda: Not(a)),
    (lambda: Implies(TRUE, a), lambda: a),
    (lambda: Equiv(a, Not(a)), lambda: FALSE),
    (lambda: Equiv(FALSE, a), lambda: Not(a)),
    (lambda: Xor(a, a), lambda: FALSE),
    (lambda: Xor(TRUE, a), lambda: Not(a)),
    (lambda: Equiv(b, a), lambda: Equiv(a, b)),
])
def test_constructor_normalisation(lhs, rhs):
    assert lhs() is rhs()


def test_and_or_sorted_and_flat():
    f = And(c, And(b, a), F(a))
    assert f.op == "&"
    assert [str(x) for x in f.children] == ["a", "b", "c", "F a"]
    assert all(x.op != "&" for x in f.children)


def test_queries():
    f = parse_ltl("F(a & F(b & F t)) & G F a & G F b & G !c")
    assert f.aps() == ("a", "b", "c", "t")
    assert TRUE.aps() == ()
    assert parse_ltl("a U b").size() == 3
    assert parse_ltl("G F a").size() == 3
    assert parse_ltl("a & b").is_boolean() and not parse_ltl("X a").is_boolean()


def test_immutable_and_unconstructible():
    with pytest.raises(AttributeError):
        a.op = "ap2"
    with pytest.raises(TypeError):
        type(a)()


def test_pickle_and_copy_keep_identity():
    f = parse_ltl("G(a -> F b) & (c W a)")
    assert pickle.loads(pickle.dumps(f)) is f
    assert copy.deepcopy(f) is f and copy.copy(f) is f


def test_build_validates_operator():
    with pytest.raises(ValueError, match="unknown operator"):
        build("Y", [a])
    with pytest.raises(ValueError):
        Ap("")


def test_structural_order_is_total_and_stable():
    fs = [parse_ltl(s) for s in ["a", "b", "X a", "F a", "a U b", "b U a", "G F a", "true"]]
    keys = [f.key for f in fs]
    assert len(set(keys)) == len(keys)
    assert sorted(fs) == sorted(reversed(fs))


def test_output_independent_of_hash_seed():
    code = ("from pmc_kit.ltl import parse_ltl, nnf, simplify;"
            "fs=['G(c|b|a) & F(b & a & d) | X(e U f) <-> (d xor c)', 'F(a & F(b & F t)) & G F a & G F b & G !c'];"
            "print([str(nnf(parse_ltl(s))) + str(simplify(parse_ltl(s))) for s in fs])")
    outs = set()
    for seed in ("0", "1", "12345"):
        env = dict(os.environ, PYTHONHASHSEED=seed)
        outs.add(subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                                text=True, check=True).stdout)
    assert len(outs) == 1
