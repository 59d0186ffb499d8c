"""LTL model checking: the product convention, known answers, Storm, schedulers."""

import random

import numpy as np
import pytest

from pmc_kit.automata import translate
from pmc_kit.checker.ltl_check import check
from pmc_kit.checker.policy import verify_policy
from pmc_kit.checker.product import build_product
from pmc_kit.errors import ModelError
from pmc_kit.explicit import SparseMDP
from pmc_kit.ltl import Not, holds, parse_ltl, to_prism
from pmc_kit.ltl.randltl import random_formula
from _randmodels import APS, random_model, to_prism_text


def chain(labels, succ, init=0):
    """A deterministic DTMC: state s goes to succ[s] with probability 1."""
    n = len(succ)
    trans = {s: {succ[s]: 1.0} for s in range(n)}
    lab = {ap: [s for s in range(n) if ap in labels[s]] for ap in APS}
    return SparseMDP.from_dict(trans, initial=init, labels=lab, kind="dtmc")


def lasso_of(m, init):
    """The unique path of a deterministic chain as a lasso word of label sets."""
    seen, path, s = {}, [], init
    while s not in seen:
        seen[s] = len(path)
        path.append(s)
        s = int(m.successors(m.choices(s)[0])[0][0])
    word = [frozenset(ap for ap in APS if m.labels[ap][x]) for x in path]
    return word[:seen[s]], word[seen[s]:]


def test_convention_reads_initial_label():
    # a holds only in the initial state: "a" is true, "X a" false
    m = chain([{"a"}, set()], [1, 1])
    assert check(m, "a").value == 1.0
    assert check(m, "X a").value == 0.0
    assert check(m, "X !a & G X !a").value == 1.0


def test_deterministic_chains_agree_with_lasso_semantics():
    """On a chain with one path the probability is 0 or 1: exactly holds() on its word."""
    rng = random.Random(7)
    for _ in range(300):
        n = rng.randint(1, 6)
        labels = [frozenset(a for a in APS if rng.random() < 0.5) for _ in range(n)]
        succ = [rng.randrange(n) for _ in range(n)]
        init = rng.randrange(n)
        m = chain(labels, succ, init)
        f = random_formula(rng, rng.randint(1, 10), aps=APS)
        want = holds(f, *lasso_of(m, init))
        got = check(m, f).value
        assert got == pytest.approx(float(want), abs=1e-9), (str(f), labels, succ, init)


def test_deterministic_mdp_max_is_existence_of_a_path():
    """With deterministic choices, Pmax is 1 iff some memoryless lasso satisfies f (for
    one-action-per-state choices; a lower bound in general) and Pmin is 1 iff all do."""
    rng = random.Random(11)
    for _ in range(120):
        m = random_model(rng, max_states=4, max_actions=2, deterministic=True)
        f = random_formula(rng, rng.randint(1, 8), aps=APS)
        vmax = check(m, f).value
        vmin = check(m, f, maximize=False).value
        assert vmax in (pytest.approx(0.0, abs=1e-9), pytest.approx(1.0, abs=1e-9))
        assert vmin <= vmax + 1e-9
        # any memoryless policy gives a lasso; its truth value bounds Pmax and Pmin
        for _ in range(4):
            pol = [rng.choice(list(m.choices(s))) for s in range(m.num_states)]
            s, seen, path = int(m.initial[0]), {}, []
            while s not in seen:
                seen[s] = len(path)
                path.append(s)
                s = int(m.successors(pol[s])[0][0])
            word = [frozenset(ap for ap in APS if m.labels[ap][x]) for x in path]
            v = holds(f, word[:seen[s]], word[seen[s]:])
            if v:
                assert vmax == pytest.approx(1.0)
            else:
                assert vmin == pytest.approx(0.0, abs=1e-9)


def test_unknown_label_lists_the_labels():
    m = chain([{"a"}], [0])
    with pytest.raises(ModelError, match=r"unknown label 'goal'.*'a', 'b', 'c'"):
        check(m, "F goal")


def test_extra_labels_define_propositions():
    m = chain([set(), set(), set()], [1, 2, 2])
    near = np.array([False, False, True])
    assert check(m, "F near", labels={"near": near}).value == 1.0
    assert check(m, "G !near", labels={"near": near}).value == 0.0


def test_several_initial_states_give_min_and_max():
    m = SparseMDP.from_dict({0: {1: 1.0}, 1: {1: 1.0}, 2: {2: 1.0}}, initial=[0, 2],
                            labels={"a": [1]}, kind="dtmc")
    r = check(m, "F a")
    assert r.value == 0.0 and r.value_max == 1.0
    assert list(r.initial_values) == [1.0, 0.0]


def test_product_is_reachable_part_in_code_order():
    m = chain([{"a"}, {"b"}, set()], [1, 2, 2])
    d = translate(parse_ltl("F(a & X b)"))
    p = build_product(m, d)
    assert p.num_states <= m.num_states * d.num_states
    assert p.initial_pairs() == [(0, int(d.delta[d.init, 1]))]  # initial label a = bit 0
    # numbered by (automaton state, model state); exactly the pairs reachable from init
    codes = p.orig_q.astype(np.int64) * m.num_states + p.orig_s
    assert np.all(np.diff(codes) > 0)
    seen, todo = {p.initial_pairs()[0]}, [p.initial_pairs()[0]]
    while todo:
        s, q = todo.pop()
        for t in m.col[m.row_start[m.row_group_start[s]]:m.row_start[m.row_group_start[s + 1]]]:
            nxt = (int(t), int(d.delta[q, p.letters[t]]))
            if nxt not in seen:
                seen.add(nxt)
                todo.append(nxt)
    assert seen == set(zip(p.orig_s.tolist(), p.orig_q.tolist()))


def test_product_graph_is_the_deduplicated_state_graph():
    """The state graph the product hands to the structure equals the one computed."""
    from pmc_kit.checker.graph import ModelStructure, structure
    rng = random.Random(31)
    for _ in range(40):
        m = random_model(rng, max_states=9)
        d = translate(random_formula(rng, rng.randint(1, 9), aps=APS))
        p = build_product(m, d)
        seeded = structure(p.mdp).state_successors
        fresh = ModelStructure.of(p.mdp).state_successors
        assert np.array_equal(seeded[0], fresh[0])
        for a, b in zip(np.split(seeded[1], seeded[0][1:-1]), np.split(fresh[1], fresh[0][1:-1])):
            assert sorted(a.tolist()) == sorted(b.tolist())


def _cases(rng, count, kind):
    out = []
    while len(out) < count:
        m = random_model(rng, kind=kind)
        f = random_formula(rng, rng.randint(1, 10), aps=APS)
        out.append((m, f))
    return out


def test_extracted_schedulers_attain_the_optimum():
    rng = random.Random(5)
    for m, f in _cases(rng, 150, "mdp"):
        for maximize in (True, False):
            r = check(m, f, maximize=maximize)
            target = f if maximize else Not(f)
            v = verify_policy(m, target, r.model_scheduler(), dra=r.product.dra,
                              optimum=False).value
            want = r.value if maximize else 1.0 - r.value
            assert v == pytest.approx(want, abs=1e-7), (str(f), maximize)


def test_interval_and_policy_iteration_agree():
    rng = random.Random(9)
    for m, f in _cases(rng, 100, "mdp"):
        a = check(m, f, method="interval")
        b = check(m, f, method="policy")
        assert a.value == pytest.approx(b.value, abs=1e-8)
        assert a.lower - 1e-12 <= b.value <= a.upper + 1e-12


@pytest.mark.storm
def test_differential_against_storm(tmp_path):
    """>= 500 random MDPs and DTMCs x random formulas: our values equal Storm's to 1e-6."""
    from _storm import storm_values
    rng = random.Random(2026)
    cases = []
    for i in range(560):
        kind = "dtmc" if i % 4 == 0 else "mdp"
        m = random_model(rng, kind=kind)
        f = random_formula(rng, rng.randint(1, 10), aps=APS)
        maximize = kind == "dtmc" or rng.random() < 0.5
        path = tmp_path / f"m{i}.prism"
        path.write_text(to_prism_text(m), encoding="utf-8")
        q = "P=?" if kind == "dtmc" else ("Pmax=?" if maximize else "Pmin=?")
        cases.append((m, f, maximize, {"path": str(path), "prop": f"{q} [ {to_prism(f)} ]"}))
    answers = storm_values([c[3] for c in cases])
    compared = 0
    failures = []
    for (m, f, maximize, job), ans in zip(cases, answers):
        if ans["value"] is None:
            continue  # Storm's own LTL path failed (known HOA acc-name issue); counted below
        ours = check(m, f, maximize=maximize).value
        compared += 1
        if abs(ours - ans["value"]) > 1e-6:
            failures.append((str(f), maximize, ours, ans["value"], job["path"]))
    assert not failures, failures[:5]
    assert compared >= 500, f"only {compared} cases where Storm answered"


def test_product_search_paths_agree(monkeypatch):
    """The one-shot breadth-first search and the layer-by-layer search number alike."""
    import pmc_kit.checker.product.build as P
    rng = random.Random(23)
    for _ in range(60):
        m = random_model(rng, max_states=9)
        d = translate(random_formula(rng, rng.randint(1, 9), aps=APS))
        a = build_product(m, d)
        monkeypatch.setattr(P, "_EDGE_LIMIT", -1)
        b = build_product(m, d)
        monkeypatch.undo()
        for x, y in [(a.orig_s, b.orig_s), (a.orig_q, b.orig_q), (a.mdp.col, b.mdp.col),
                     (a.mdp.row_start, b.mdp.row_start), (a.mdp.initial, b.mdp.initial)]:
            assert np.array_equal(x, y)


def test_cycle_filter_keeps_every_accepting_component(monkeypatch):
    """Restricting the end-component search to automaton states on a cycle through Inf
    avoiding Fin gives the same accepting states and counts as searching all non-Fin states."""
    import pmc_kit.checker.ltl_check as L
    import pmc_kit.checker.product.accepting as A
    rng = random.Random(41)
    nontrivial = 0
    for i in range(150):
        kind = "dtmc" if i % 4 == 0 else "mdp"
        m = random_model(rng, kind=kind)
        d = translate(random_formula(rng, rng.randint(1, 10), aps=APS))
        p = build_product(m, d)
        acc, count, _ = L.accepting_components(p)
        with monkeypatch.context() as mp:
            mp.setattr(A, "accepting_cycle_states", lambda dra, j: ~np.asarray(dra.fin[j], bool))
            # a fresh product: the components of p are kept with it
            acc0, count0, _ = L.accepting_components(build_product(m, d))
        assert np.array_equal(acc, acc0) and count == count0
        nontrivial += bool((~np.asarray(d.fin, bool)).sum()
                           > A.accepting_cycle_states(d, 0).sum()) if d.fin.shape[0] else 0
    assert nontrivial > 10  # the filter did remove automaton states in many cases
