"""Verifying a policy against any formula: memory automaton x formula automaton.

Oracles: the optimum of the formula a scheduler was made for (``check``), the
probability of the formula on the induced DTMC of model x memory built explicitly here
(a SparseMDP with lifted labels, checked with ``check``), and on deterministic models
the lasso semantics ``holds`` of the policy's single run.
"""

import random

import numpy as np
import pytest

from pmc_kit.automata import parse_hoa, to_hoa, translate
from pmc_kit.automata.dra import DRA
from pmc_kit.checker.compose import compose_automata, same_language
from pmc_kit.checker.ltl_check import check
from pmc_kit.checker.policy import FiniteMemoryPolicy, read_policy, verify_policy, write_scheduler
from pmc_kit.explicit import SparseMDP
from pmc_kit.ltl import Not, holds
from pmc_kit.ltl.randltl import random_formula
from _randmodels import APS, random_model

_AUT: dict = {}


def aut(f):
    """Translations are the slow part: each formula is translated once."""
    if f not in _AUT:
        _AUT[f] = translate(f)
    return _AUT[f]


def letter(model, aps, s):
    return sum(1 << i for i, a in enumerate(aps) if model.labels[a][s])


def induced_chain(model, memory, choose):
    """The DTMC of a finite-memory policy, explicitly: states (s, m) reachable from
    (s0, delta(init, L(s0))), each automaton reading the label of the entered state;
    every model label lifted to the pairs."""
    s0 = int(model.initial[0])
    start = (s0, int(memory.delta[memory.init, letter(model, memory.aps, s0)]))
    index, order, trans = {start: 0}, [start], {}
    i = 0
    while i < len(order):
        s, m = order[i]
        cols, probs = model.successors(choose(s, m))
        row = {}
        for t, p in zip(cols.tolist(), probs.tolist()):
            key = (t, int(memory.delta[m, letter(model, memory.aps, t)]))
            if key not in index:
                index[key] = len(order)
                order.append(key)
            row[index[key]] = row.get(index[key], 0.0) + p
        trans[i] = row
        i += 1
    labels = {a: [j for j, (s, _) in enumerate(order) if model.labels[a][s]]
              for a in model.labels}
    return SparseMDP.from_dict(trans, initial=0, labels=labels, kind="dtmc"), order


def run_lasso(model, memory, choose):
    """The single run of a policy on a deterministic model, as a lasso of label sets."""
    s = int(model.initial[0])
    m = int(memory.delta[memory.init, letter(model, memory.aps, s)])
    seen, path = {}, []
    while (s, m) not in seen:
        seen[(s, m)] = len(path)
        path.append(s)
        s = int(model.successors(choose(path[-1], m))[0][0])
        m = int(memory.delta[m, letter(model, memory.aps, s)])
    word = [frozenset(a for a in APS if model.labels[a][x]) for x in path]
    k = seen[(s, m)]
    return word[:k], word[k:]


def scheduler_of(model, f, maximize):
    r = check(model, f, maximize=maximize, dra=aut(f if maximize else Not(f)))
    table = r.model_scheduler()
    pol = FiniteMemoryPolicy(table, automaton=r.product.dra,
                             query="Pmax" if maximize else "Pmin")
    return r, pol, (lambda s, m: table[(s, m)])


def cases(seed, count, **kw):
    rng = random.Random(seed)
    out = []
    while len(out) < count:
        m = random_model(rng, **kw)
        f = random_formula(rng, rng.randint(1, 7), aps=APS)
        g = random_formula(rng, rng.randint(1, 7), aps=APS)
        out.append((rng, m, f, g))
    return out


def test_a_scheduler_verifies_to_its_optimum():
    """The scheduler of check(phi) verified against phi gives Pmax(phi); the one of
    check(phi, min), whose memory is the automaton of !phi, gives Pmin(phi)."""
    composed = 0
    for _, m, f, _ in cases(1, 120):
        for maximize in (True, False):
            r, pol, _ = scheduler_of(m, f, maximize)
            v = verify_policy(m, f, pol, formula_dra=aut(f), optimum=False)
            assert v.value == pytest.approx(r.value, abs=1e-9), (str(f), maximize)
            assert v.query == ("Pmax" if maximize else "Pmin")
            if not maximize:
                assert v.how != "same language"
                composed += v.how == "composed"
    assert composed > 60


def test_b_composition_equals_the_explicit_induced_chain():
    """A scheduler made for phi, verified against an unrelated psi, equals P(psi) on the
    DTMC model x memory built independently; also for random memoryless policies and
    random policies on (state, automaton state of psi)."""
    for rng, m, f, g in cases(2, 100):
        maximize = rng.random() < 0.5
        _, pol, choose = scheduler_of(m, f, maximize)
        v = verify_policy(m, g, pol, formula_dra=aut(g), optimum=False)
        chain, _ = induced_chain(m, pol.automaton, choose)
        want = check(chain, g, dra=aut(g)).value
        assert v.value == pytest.approx(want, abs=1e-9), (str(f), str(g), maximize)
        # memoryless, as a list of choices
        ml = [rng.choice(list(m.choices(s))) for s in range(m.num_states)]
        v = verify_policy(m, g, ml, formula_dra=aut(g), optimum=False)
        one = DRA((), [[0]], 0, np.zeros((0, 1), bool), np.zeros((0, 1), bool))
        chain, _ = induced_chain(m, one, lambda s, _m: ml[s])
        assert v.value == pytest.approx(check(chain, g, dra=aut(g)).value, abs=1e-9)
        assert v.how == "memoryless"
        # a random policy on (s, q) of the automaton of f, verified against g
        d = aut(f)
        pick = {(s, q): rng.choice(list(m.choices(s))) for s in range(m.num_states)
                for q in range(d.num_states)}
        v = verify_policy(m, g, pick, dra=d, formula_dra=aut(g), optimum=False)
        chain, _ = induced_chain(m, d, lambda s, q: pick[(s, q)])
        assert v.value == pytest.approx(check(chain, g, dra=aut(g)).value, abs=1e-9)


def test_b_deterministic_runs_agree_with_the_lasso_semantics():
    """On deterministic models a policy has one run: P(psi) is holds(psi, run)."""
    for rng, m, f, g in cases(3, 80, deterministic=True, max_states=5):
        _, pol, choose = scheduler_of(m, f, rng.random() < 0.5)
        v = verify_policy(m, g, pol, formula_dra=aut(g), optimum=False)
        want = holds(g, *run_lasso(m, pol.automaton, choose))
        assert v.value == pytest.approx(float(want), abs=1e-9), (str(f), str(g))


def doubled(d: DRA) -> DRA:
    """An automaton with d's language and twice its states: a bit flips at every letter
    (state q + n * bit), so it is a memory that counts steps modulo 2."""
    n = d.num_states
    delta = np.vstack([d.delta + n, d.delta])
    return DRA(d.aps, delta, d.init, np.hstack([d.fin, d.fin]), np.hstack([d.inf, d.inf]))


def test_c_same_language_shortcut_equals_composition():
    """A memory with the formula's language is verified on its own product; the value
    equals the composed one, also for a memory that is not the formula's automaton
    (twice the states) and a policy that uses the extra memory."""
    shortcut = 0
    for rng, m, f, _ in cases(4, 60):
        r, pol, _ = scheduler_of(m, f, True)
        a = verify_policy(m, f, pol, formula_dra=aut(f), optimum=False)
        b = verify_policy(m, f, pol, formula_dra=aut(f), optimum=False, shortcut=False)
        assert a.value == pytest.approx(b.value, abs=1e-9)
        assert a.how == "same language" or a.how == "memoryless"
        d2 = doubled(r.product.dra)
        n = r.product.dra.num_states
        pick = {(s, q): rng.choice(list(m.choices(s))) for s in range(m.num_states)
                for q in range(2 * n)}
        a = verify_policy(m, f, pick, dra=d2, formula_dra=aut(f), optimum=False)
        b = verify_policy(m, f, pick, dra=d2, formula_dra=aut(f), optimum=False, shortcut=False)
        chain, _ = induced_chain(m, d2, lambda s, q: pick[(s, q)])
        want = check(chain, f, dra=aut(f)).value
        assert a.value == pytest.approx(want, abs=1e-9)
        assert b.value == pytest.approx(want, abs=1e-9)
        if n > 1:
            assert a.how == "same language" and b.how == "composed"
            shortcut += 1
    assert shortcut > 20


def test_same_language_over_the_union_of_propositions():
    fa = translate("F a")
    assert same_language(fa, translate("!G !a"))
    assert same_language(fa, fa.with_aps(("a", "b")))   # b is free for F a
    assert same_language(fa, translate("(F a & b) | (F a & !b)"))
    assert not same_language(fa, translate("F a & F b"))
    assert not same_language(fa, translate("F b"))
    assert same_language(doubled(translate("G F a & F G !b")), translate("G F a & F G !b"))


def test_composed_automaton_reads_the_union_and_keeps_the_formulas_acceptance():
    rng = random.Random(5)
    for _ in range(40):
        f = random_formula(rng, rng.randint(1, 6), aps=("a", "b"))
        g = random_formula(rng, rng.randint(1, 6), aps=("b", "c"))
        c = compose_automata(aut(f), aut(g))
        assert c.dra.aps == tuple(sorted(set(aut(f).aps) | set(aut(g).aps)))
        # L(M x A) = L(A) whatever M is: the memory only adds information
        assert same_language(c.dra, aut(g)), (str(f), str(g))
        # every state is a pair; the initial one is (init, init)
        assert (c.memory[c.dra.init], c.formula[c.dra.init]) == (aut(f).init, aut(g).init)


def test_memory_reads_the_initial_states_label():
    """PRISM's convention: the memory's first letter is the initial state's label.
    The memory of F a: the policy goes left once a has been seen, right before."""
    m = SparseMDP.from_dict({0: {"l": {1: 1.0}, "r": {2: 1.0}}, 1: {"l": {1: 1.0}},
                             2: {"l": {2: 1.0}}}, labels={"a": [0], "L": [1]})
    d = translate("F a")
    q_seen = int(d.delta[d.init, 1])       # after reading a
    q_not = int(d.delta[d.init, 0])
    assert q_seen != q_not
    pol = {(0, q_seen): "l", (0, q_not): "r", (1, q_seen): "l", (2, q_seen): "l",
           (1, q_not): "l", (2, q_not): "l"}
    r = verify_policy(m, "F L", pol, dra=d)
    assert r.value == 1.0 and r.how == "composed"


def test_file_round_trip_of_a_min_scheduler(tmp_path):
    """Through a file: version 2 with formula, query and memory; Pmin to 1e-9."""
    for k, (_, m, f, g) in enumerate(cases(6, 25)):
        r, _, _ = scheduler_of(m, f, False)
        path = tmp_path / f"s{k}.json"
        write_scheduler(str(path), r.product, r.scheduler, formula=str(f), query="Pmin")
        pol = read_policy(str(path), m)
        assert pol.query == "Pmin" and pol.formula == str(f)
        v = verify_policy(m, f, pol, formula_dra=aut(f))
        assert v.query == "Pmin" and v.optimum == pytest.approx(r.value, abs=1e-12)
        assert v.value == pytest.approx(r.value, abs=1e-9)
        assert v.summary().startswith("policy ") and ", Pmin " in v.summary()


def test_hoa_keep_states_keeps_the_numbering():
    d = doubled(translate("F a & G b"))
    kept = parse_hoa(to_hoa(d), kind="dra", keep_states=True)
    assert np.array_equal(kept.delta, d.delta) and kept.init == d.init
    assert np.array_equal(kept.fin, d.fin) and np.array_equal(kept.inf, d.inf)
    assert parse_hoa(to_hoa(d)).num_states < d.num_states     # the default reduces
    assert same_language(kept, translate("F a & G b"))
