"""The PMC: optimal accepting runs on transition systems, Rabin sequences, the expert."""

import itertools
import random

import networkx as nx
import numpy as np
import pytest

from pmc_kit.automata import translate
from pmc_kit.planning import (NoAcceptingRun, PMCExpert, build_rpa, letters_formula,
                                 synthesize, unique)
from pmc_kit.explicit.ts import TransitionSystem
from pmc_kit.ltl import holds, parse_ltl
from pmc_kit.ltl.randltl import random_formula
from pmc_kit.prism import load_prism

APS = ("a", "b")
PAPER_TASK = "F(A & F(B & F T)) & G F A & G F B & G !C"


def random_ts(rng, n_max=4):
    n = rng.randint(1, n_max)
    edges = []
    for r in range(n):
        for u in rng.sample(["u0", "u1", "u2"], rng.randint(1, 2)):
            for t in rng.sample(range(n), rng.randint(1, min(2, n))):
                edges.append((r, u, t, rng.randint(1, 3)))
    labels = {a: [r for r in range(n) if rng.random() < 0.45] for a in APS}
    return TransitionSystem.from_edges(n, edges, labels=labels, initial=rng.randrange(n))


def letter_of(ts, dra, r):
    return sum(1 << i for i, a in enumerate(dra.aps) if ts.labels[a][r])


def brute_force_cost(ts, dra, beta):
    """Independent optimum with networkx on a product built in plain Python (None: no run)."""
    delta = dra.delta
    start = (ts.initial, int(delta[dra.init, letter_of(ts, dra, ts.initial)]))
    G = nx.MultiDiGraph()
    todo, seen = [start], {start}
    G.add_node(start)
    while todo:
        r, q = todo.pop()
        for e in ts.edges(r):
            t = int(ts.edge_dst[e])
            y = (t, int(delta[q, letter_of(ts, dra, t)]))
            G.add_edge((r, q), y, weight=float(ts.edge_weight[e]))
            if y not in seen:
                seen.add(y)
                todo.append(y)
    simple = nx.DiGraph()
    simple.add_nodes_from(G.nodes)
    for a, b, d in G.edges(data=True):
        if not simple.has_edge(a, b) or simple[a][b]["weight"] > d["weight"]:
            simple.add_edge(a, b, weight=d["weight"])
    pre = nx.single_source_dijkstra_path_length(simple, start)
    best = None
    for i in range(dra.num_pairs):
        H = simple.subgraph([x for x in simple if not dra.fin[i][x[1]]])
        for f in H:
            if not dra.inf[i][f[1]] or f not in pre:
                continue
            back = nx.single_source_dijkstra_path_length(H.reverse(copy=False), f)
            cyc = [H[f][g]["weight"] + back[g] for g in H.successors(f) if g in back]
            if cyc:
                total = pre[f] + beta * min(cyc)
                best = total if best is None else min(best, total)
    return best


def check_run(ts, dra, phi, run):
    """The run is a real path of T x R, accepting, and its word satisfies phi."""
    rpa = run.rpa
    states = run.prefix + run.cycle + [run.cycle[0]]
    actions = run.prefix_actions + run.cycle_actions
    for x, u, y in zip(states, actions, states[1:]):
        r, t = int(rpa.region[x]), int(rpa.region[y])
        assert any(int(ts.edge_input[e]) == u and int(ts.edge_dst[e]) == t for e in ts.edges(r))
        assert rpa.q[y] == dra.delta[rpa.q[x], letter_of(ts, dra, t)]
    f = run.cycle[0]
    assert rpa.inf[run.pair][f]
    assert not any(rpa.fin[run.pair][x] for x in run.cycle)
    assert holds(phi, *run.lasso_word())


def test_random_systems_against_brute_force():
    rng = random.Random(3)
    found = missing = 0
    for _ in range(250):
        ts = random_ts(rng)
        phi = random_formula(rng, rng.randint(1, 8), aps=APS)
        dra = translate(phi)
        beta = rng.choice([0.5, 1.0, 3.0])
        want = brute_force_cost(ts, dra, beta)
        rpa = build_rpa(ts, dra)
        if want is None:
            with pytest.raises(NoAcceptingRun):
                synthesize(rpa, beta=beta)
            missing += 1
            continue
        run = synthesize(rpa, beta=beta)
        assert run.cost == pytest.approx(want), str(phi)
        check_run(ts, dra, phi, run)
        found += 1
    assert found > 50 and missing > 20


def _lassos(ts, max_len):
    """All region lassos (prefix, loop) of total length <= max_len that T can follow."""
    succ = {r: sorted({int(ts.edge_dst[e]) for e in ts.edges(r)}) for r in range(ts.num_regions)}
    paths = [[ts.initial]]
    for _ in range(max_len - 1):
        paths += [p + [t] for p in paths if len(p) == len(paths[-1]) for t in succ[p[-1]]]
    for p in paths:
        for j in range(len(p)):
            if p[j] in succ[p[-1]]:
                yield p[:j], p[j:]


def test_complete_on_tiny_systems():
    """If some short lasso of T satisfies phi, an accepting run is found (and conversely
    every run found reads a satisfying word, checked in check_run)."""
    rng = random.Random(17)
    for _ in range(60):
        ts = random_ts(rng, n_max=3)
        phi = random_formula(rng, rng.randint(1, 6), aps=APS)
        names = sorted(ts.labels)
        word = lambda rs: [frozenset(a for a in names if ts.labels[a][r]) for r in rs]
        exists = any(holds(phi, word(p), word(c)) for p, c in _lassos(ts, 5))
        if exists:
            run = synthesize(build_rpa(ts, translate(phi)))
            check_run(ts, translate(phi), phi, run)


def test_reasons_when_there_is_no_run():
    ts = TransitionSystem.from_edges(2, [(0, "go", 1), (1, "go", 0)], labels={"a": [0], "b": []})
    with pytest.raises(NoAcceptingRun, match="no accepting product state"):
        synthesize(build_rpa(ts, translate(parse_ltl("F b"))))
    with pytest.raises(NoAcceptingRun, match="every cycle"):
        synthesize(build_rpa(ts, translate(parse_ltl("F G a"))))


def test_unique():
    assert unique([2, 2, 1, 1, 0, 1]) == [2, 1, 0, 1]
    assert unique([]) == []


@pytest.fixture(scope="module")
def grid10():
    return load_prism("models/grid10.prism")


def test_paper_grid_plan_satisfies_task(grid10):
    ts = TransitionSystem.from_mdp(grid10)
    phi = parse_ltl(PAPER_TASK)
    dra = translate(phi)
    run = synthesize(build_rpa(ts, dra))
    check_run(ts, dra, phi, run)
    pre, cyc = run.rabin_sequence()
    assert pre and cyc


def test_plan_and_expert_with_wrong_labels(grid10):
    """Plan on an estimated labelling that swaps A and B: the plan is still a valid run for
    those labels, and the expert steers towards the (wrong) estimated regions."""
    ts = TransitionSystem.from_mdp(grid10)
    wrong = dict(ts.labels)
    wrong["A"], wrong["B"] = ts.labels["B"], ts.labels["A"]
    ts_h = ts.with_labels(wrong)
    phi = parse_ltl(PAPER_TASK)
    dra = translate(phi)
    run = synthesize(build_rpa(ts_h, dra))
    check_run(ts_h, dra, phi, run)
    expert = PMCExpert(ts_h, dra, run.rabin_sequence(), mode="safe")
    # following the expert on the noise-free system satisfies the task for the labels it
    # believes: the automaton (reading the estimated labels) visits Inf again and again
    r = int(grid10.initial[0])
    q = int(dra.delta[dra.init, letter_of(ts_h, dra, r)])
    visits = 0
    for _ in range(400):
        u = expert.action(r, q)
        assert u is not None
        (e,) = [e for e in ts_h.edges(r) if ts_h.edge_input[e] == u]
        r = int(ts_h.edge_dst[e])
        q = int(dra.delta[q, letter_of(ts_h, dra, r)])
        visits += bool(dra.inf[run.pair][q])
        assert not (dra.fin[run.pair][q] and visits)
    assert visits >= 5


@pytest.mark.parametrize("mode", ["paper", "safe"])
@pytest.mark.parametrize("model, formula, sample", [
    ("models/grid10.prism", PAPER_TASK, None),
    ("models/grid10_slip.prism", PAPER_TASK, 40),
    ("models/grid10.prism", "F(A & F T)", None),
    ("models/grid25.prism", "F(A & F T)", 60),
])
def test_fast_expert_equals_literal_expert(model, formula, sample, mode):
    m = load_prism(model)
    ts = TransitionSystem.from_mdp(m)
    dra = translate(parse_ltl(formula))
    run = synthesize(build_rpa(ts, dra))
    expert = PMCExpert(ts, dra, run.rabin_sequence(), mode=mode)
    states = range(m.num_states)
    if sample:
        states = random.Random(1).sample(list(states), sample)
    compared = 0
    for s, q in itertools.product(states, range(dra.num_states)):
        fast = expert.action(s, q)
        lit = expert.action_literal(s, q)
        assert fast == lit, (m.state_name(s), q)
        compared += fast is not None
    assert compared > 0


def test_letters_formula_is_the_disjunction_of_cubes():
    dra = translate(parse_ltl("F(A & F T)"))
    mask = np.zeros(1 << len(dra.aps), bool)
    mask[[1, 3]] = True
    f = letters_formula(dra, mask)
    assert set(f.aps()) <= set(dra.aps)
    for letter in range(1 << len(dra.aps)):
        word = [frozenset(a for i, a in enumerate(dra.aps) if letter >> i & 1)]
        assert holds(f, word, word) == bool(mask[letter])
