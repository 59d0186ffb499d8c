"""Emerson-Lei conditions: the DNF, the complement and the Rabin membership agree with
a direct evaluation of the formula on every set of infinitely often seen marks."""

import itertools
import random

import numpy as np

from pmc_kit.automata import DRA, to_hoa
from pmc_kit.automata.acceptance import (Acceptance, advance_counters, pair_membership,
                                         rabin_marks)


def _eval(e, inf_marks: list[frozenset]) -> bool:
    """The formula on a run whose infinitely often seen marks are ``inf_marks``:
    Inf(s) iff one of them contains s, Fin(s) iff none does."""
    if e[0] in ("Fin", "Inf"):
        some = any((e[1] in m) != e[2] for m in inf_marks)
        return some == (e[0] == "Inf")
    if e[0] in ("&", "|"):
        parts = [_eval(x, inf_marks) for x in e[1:]]
        return all(parts) if e[0] == "&" else any(parts)
    return e[0] == "t"


def _dnf_eval(dnf, all_marks) -> bool:
    def some(atom):
        s, neg = atom
        return any((s in m) != neg for m in all_marks)
    return any(not any(some(a) for a in fins) and all(some(a) for a in infs)
               for fins, infs in dnf)


def _random_condition(rng, nsets, depth=3) -> Acceptance:
    if depth == 0 or rng.random() < 0.3:
        r = rng.random()
        if r < 0.1:
            return Acceptance(nsets, ("t",))
        if r < 0.15:
            return Acceptance(nsets, ("f",))
        kind = Acceptance.fin if rng.random() < 0.5 else Acceptance.inf
        a = kind(rng.randrange(nsets))
        if rng.random() < 0.2:
            a = Acceptance(a.num_sets, (a.formula[0], a.formula[1], True))
        return a
    x, y = _random_condition(rng, nsets, depth - 1), _random_condition(rng, nsets, depth - 1)
    return x & y if rng.random() < 0.5 else x | y


def test_dnf_and_complement_agree_with_the_formula():
    rng = random.Random(5)
    nsets = 3
    marks = [frozenset(c) for k in range(nsets + 1)
             for c in itertools.combinations(range(nsets), k)]
    for _ in range(300):
        acc = _random_condition(rng, nsets)
        comp = acc.complement()
        for k in range(1, 4):
            for inf_marks in itertools.combinations(marks, k):
                want = _eval(acc.formula, inf_marks)
                assert _dnf_eval(acc.dnf(), inf_marks) == want, acc
                assert _dnf_eval(acc.dnf(simplify=True), inf_marks) == want, acc
                assert _eval(comp.formula, inf_marks) == (not want), acc


def test_constructors_build_the_written_formulas():
    assert Acceptance.rabin(0).formula == ("f",)
    assert Acceptance.rabin(2).formula == ("|", ("&", ("Fin", 0, False), ("Inf", 1, False)),
                                           ("&", ("Fin", 2, False), ("Inf", 3, False)))
    assert Acceptance.rabin(1, 4).num_sets == 6
    assert Acceptance.generalized_buchi(0).formula == ("t",)
    assert Acceptance.generalized_buchi(3).inf_sets() == [0, 1, 2]
    assert Acceptance.generalized_buchi(3).is_generalized_buchi()
    assert not Acceptance.rabin(1).is_generalized_buchi()
    assert Acceptance.rabin(1).complement().formula == ("|", ("Inf", 0, False), ("Fin", 1, False))
    assert (Acceptance.fin(0) & Acceptance(0, ("f",))).formula == ("f",)
    assert (Acceptance.fin(0) | Acceptance(0, ("t",))).formula == ("|", ("Fin", 0, False), ("t",))


def test_counters_and_pair_membership():
    dnf = Acceptance(3, ("&", ("Inf", 0, False), ("&", ("Inf", 1, False), ("Fin", 2, False)))).dnf()
    assert dnf == [(((2, False),), ((0, False), (1, False)))]
    ctr, wrapped = advance_counters([0], dnf, (0,), lambda a: a[0] == 0)
    assert ctr == (1,) and not wrapped
    ctr, wrapped = advance_counters([0], dnf, ctr, lambda a: a[0] == 1)
    assert ctr == (0,) and wrapped == {0}
    assert pair_membership(dnf, frozenset({2}), wrapped) == ([True], [True])
    assert pair_membership(dnf, frozenset(), frozenset()) == ([False], [False])


def test_rabin_marks_are_the_sets_the_writer_prints():
    rng = np.random.default_rng(0)
    d = DRA(("a",), rng.integers(0, 4, (4, 2)), 0, rng.random((2, 4)) < 0.5,
            rng.random((2, 4)) < 0.5)
    marks = rabin_marks(d, 0)
    text = to_hoa(d)
    for q in range(4):
        line = next(x for x in text.splitlines() if x.startswith(f"State: {q}"))
        want = " {" + " ".join(map(str, sorted(marks[q]))) + "}" if marks[q] else ""
        assert line == f"State: {q}" + want
        for i in range(2):
            assert (2 * i in marks[q]) == d.fin[i, q] and (2 * i + 1 in marks[q]) == d.inf[i, q]
