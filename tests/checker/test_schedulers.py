"""Optimal schedulers that make progress: the optimal probability first, then the least
expected number of steps (exact brute-force oracles over all memoryless schedulers)."""

from __future__ import annotations

import random
from fractions import Fraction

import numpy as np
import pytest

from _checker_models import exact_lex_opt, exact_scheduler_value_steps
from _randmodels import APS, random_model
from pmc_kit.checker import ssp
from pmc_kit.checker.dtmc import induced_dtmc, scheduler_reach
from pmc_kit.checker.graph import structure
from pmc_kit.checker.ltl_check import check
from pmc_kit.checker.policy import verify_policy
from pmc_kit.checker.reach import reach_prob
from pmc_kit.checker.schedulers import component_stay_choices
from pmc_kit.explicit import GridWorld, SparseMDP
from pmc_kit.ltl import Not
from pmc_kit.ltl.randltl import random_formula
from pmc_kit.prism import load_prism

METHODS = ("topological", "interval", "optimistic", "policy")


def _trans(m: SparseMDP) -> dict:
    """``{s: {choice: {t: p}}}`` in the model's choice order (for the exact oracles)."""
    out = {}
    for s in range(m.num_states):
        acts = {}
        for c in m.choices(s):
            cols, probs = m.successors(c)
            d: dict[int, float] = {}
            for t, p in zip(cols.tolist(), probs.tolist()):
                d[t] = d.get(t, 0.0) + p
            acts[int(c)] = d
        out[s] = acts
    return out


def _num_schedulers(m) -> int:
    return int(np.prod(np.diff(m.row_group_start).astype(object)))


def _reach_cases(count: int, seed: int):
    rng = random.Random(seed)
    out = []
    while len(out) < count:
        m = random_model(rng, kind="mdp", max_states=6)
        if _num_schedulers(m) <= 200 and m.labels["a"].any():
            out.append(m)
    return out


REACH = _reach_cases(48, 11)


@pytest.mark.parametrize("idx", range(len(REACH)))
def test_reach_schedulers_are_lexicographically_optimal(idx):
    """Exactly optimal values, and among the optimal schedulers the least expected number
    of steps until the target or a state of value 0 is entered, in every state."""
    m = REACH[idx]
    trans = _trans(m)
    n = m.num_states
    target = np.flatnonzero(m.labels["a"]).tolist()
    for stay in (None, m.labels["b"]):
        sty = list(range(n)) if stay is None else np.flatnonzero(stay).tolist()
        for maximize in (True, False):
            opt, steps = exact_lex_opt(trans, target, sty, maximize)
            done = set(target) | {s for s in range(n) if opt[s] == 0}
            for method in METHODS:
                r = reach_prob(m, m.labels["a"], stay, maximize=maximize, method=method)
                pick = [int(r.scheduler[s] - m.row_group_start[s]) for s in range(n)]
                v, t = exact_scheduler_value_steps(trans, pick, target, sty, done)
                where = (method, maximize, stay is not None)
                assert v == opt, where
                assert t == steps, where
                # the induced DTMC, solved by one sparse LU, agrees
                lin = scheduler_reach(m, r.scheduler, m.labels["a"], stay).values
                assert np.allclose(lin, [float(x) for x in opt], atol=1e-12, rtol=0), where


def test_idling_in_an_end_component_of_optimal_choices_is_avoided():
    # 0 <-> 1 <-> 2 and 'wait' loops keep Pmax = 1; only the way to 3 (the goal) decides,
    # and from 0 the direct 'far' jump (1/4 goal, else back to 0) is slower than walking
    m = SparseMDP.from_dict({
        0: {"wait": {0: 1.0}, "next": {1: 1.0}, "far": {3: 0.25, 0: 0.75}},
        1: {"wait": {1: 1.0}, "back": {0: 1.0}, "next": {2: 1.0}},
        2: {"wait": {2: 1.0}, "back": {1: 1.0}, "win": {3: 0.5, 2: 0.5}},
        3: {"a": {3: 1.0}},
    }, labels={"goal": [3]})
    for method in METHODS:
        r = reach_prob(m, "goal", method=method)
        names = [m.action_names[m.choice_action[c]] for c in r.scheduler[:3]]
        # 'far' takes 4 steps on average from 0; next, next, win takes 1 + 1 + 2
        assert names == ["next", "next", "win"] or names == ["far", "next", "win"], names
        v = scheduler_reach(m, r.scheduler, "goal").values
        assert v.tolist() == [1.0, 1.0, 1.0, 1.0]


def test_pmin_zero_states_stay_and_undecided_states_hurry():
    # Pmin: 0 can avoid the goal forever (stay at 1); 2 must gamble, fast or slowly
    m = SparseMDP.from_dict({
        0: {"go": {1: 1.0}, "risk": {3: 0.5, 1: 0.5}},
        1: {"stay": {1: 1.0}, "leave": {3: 1.0}},
        2: {"slow": {2: 0.9, 3: 0.05, 4: 0.05}, "fast": {3: 0.5, 4: 0.5}},
        3: {"a": {3: 1.0}},
        4: {"a": {4: 1.0}},
    }, labels={"goal": [3]})
    for method in METHODS:
        r = reach_prob(m, "goal", maximize=False, method=method)
        names = [m.action_names[m.choice_action[c]] for c in r.scheduler[:3]]
        assert names == ["go", "stay", "fast"], (method, names)


def _walk_time(m, sched, goal) -> float:
    """Expected steps to ``goal`` from the initial state under ``sched`` (exact solve)."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla
    chain = induced_dtmc(m, sched)
    S = structure(chain)
    X = np.flatnonzero(~np.asarray(goal, bool))
    M = (sp.identity(len(X)) - S.matrix[X][:, X]).tocsc()
    T = np.zeros(S.num_states)
    T[X] = spla.spsolve(M, np.ones(len(X)))
    return float(T[int(chain.initial[0])])


def test_accepting_components_return_to_inf_fastest():
    # G F a: the whole model is one end component; from 0 (labelled a) two cycles return
    # to 0: via 1 (2 steps) or via 2, 3 (3 steps); 'idle' keeps 1 in the component forever
    # without ever visiting a again
    m = SparseMDP.from_dict({
        0: {"long": {2: 1.0}, "short": {1: 1.0}},
        1: {"idle": {1: 1.0}, "wander": {2: 1.0}, "back": {0: 1.0}},
        2: {"on": {3: 1.0}},
        3: {"back": {0: 1.0}},
    }, labels={"a": [0]})
    r = check(m, "G F a")
    assert r.value == 1.0 and r.accepting.all()
    p = r.product
    act = [m.action_names[m.choice_action[c]] for c in p.orig_choice[r.scheduler]]
    for i, s in enumerate(p.orig_s.tolist()):
        assert act[i] == {0: "short", 1: "back", 2: "on", 3: "back"}[s], (s, act[i])


def test_component_stay_choices_by_brute_force():
    """Every stay policy of a small end component, exactly: ours has the least expected
    time to the next Inf state from every state of the component."""
    import itertools
    rng = np.random.default_rng(3)
    for _ in range(30):
        n = int(rng.integers(2, 6))
        trans = {}
        for s in range(n):
            acts = {}
            for a in range(int(rng.integers(1, 4))):
                succ = rng.choice(n, size=int(rng.integers(1, min(3, n) + 1)), replace=False)
                w = rng.integers(1, 5, size=len(succ))
                acts[f"a{a}"] = {int(t): float(x) / float(w.sum()) for t, x in zip(succ, w)}
            trans[s] = acts
        # make it strongly connected: a ring choice
        for s in range(n):
            trans[s]["ring"] = {(s + 1) % n: 1.0}
        m = SparseMDP.from_dict(trans)
        inf = np.zeros(n, bool)
        inf[rng.choice(n, size=int(rng.integers(1, n)), replace=False)] = True
        S = structure(m)
        ours = component_stay_choices(S, np.ones(n, bool), np.ones(S.num_choices, bool), inf)

        def times(pick):
            P = S.matrix[np.asarray(pick)].toarray()
            P[:, inf] = 0.0
            try:
                return np.linalg.solve(np.eye(n) - P, np.ones(n))
            except np.linalg.LinAlgError:
                return None

        best = None
        for pick in itertools.product(*[range(S.row_group_start[s], S.row_group_start[s + 1]) for s in range(n)]):
            t = times(pick)
            if t is None or not np.all(np.isfinite(t)) or np.any(t < 0):
                continue
            best = t if best is None else np.minimum(best, t)
        assert np.allclose(times(ours), best, rtol=1e-9, atol=0)


def _ltl_cases(count, seed):
    rng = random.Random(seed)
    out = []
    while len(out) < count:
        m = random_model(rng, kind="mdp", max_states=5)
        f = random_formula(rng, rng.randint(1, 8), aps=APS)
        out.append((m, f))
    return out


@pytest.mark.parametrize("chunk", range(4))
def test_ltl_schedulers_reach_the_components_lexicographically(chunk):
    """On the product: the exact optimum, and the least expected time to the accepting
    components (or to a state from which the formula has become impossible)."""
    checked = 0
    for m, f in _ltl_cases(50, 21 + chunk):
        for maximize in (True, False):
            r = check(m, f, maximize=maximize)
            # the scheduler attains the optimum on the model (finite memory: the DRA)
            target = f if maximize else Not(f)
            v = verify_policy(m, target, r.model_scheduler(), dra=r.product.dra,
                              optimum=False).value
            assert v == pytest.approx(r.value if maximize else 1.0 - r.value, abs=1e-9)
            pm = r.product.mdp
            if _num_schedulers(pm) > 200:
                continue
            trans = _trans(pm)
            acc = np.flatnonzero(r.accepting).tolist()
            opt, steps = exact_lex_opt(trans, acc, list(range(pm.num_states)), True)
            done = set(acc) | {s for s in range(pm.num_states) if opt[s] == 0}
            pick = [int(r.scheduler[s] - pm.row_group_start[s]) for s in range(pm.num_states)]
            val, t = exact_scheduler_value_steps(trans, pick, acc, range(pm.num_states), done)
            assert val == opt
            assert all(t[s] == steps[s] for s in range(pm.num_states) if s not in set(acc))
            checked += 1
    assert checked >= 60


GRID = "models/grid10.prism"


@pytest.mark.parametrize("formula, horizon, at_least", [
    ("F(A & F T)", 1000, 0.99),
    ("F(A & F T)", 100, 0.99),
    ("F(A & F(B & F T))", 100, 0.99),
])
def test_grid_schedulers_finish_the_task(formula, horizon, at_least):
    m = load_prism(GRID)
    r = check(m, formula)
    assert r.value == 1.0
    pr = verify_policy(m, formula, r.model_scheduler(), dra=r.product.dra, horizon=horizon)
    assert pr.value == 1.0 and pr.bounded >= at_least


def test_slip_grid_scheduler_finishes_the_task():
    for m in (load_prism("models/grid10_slip.prism"), GridWorld.paper(noise="slip").build()):
        f = "F(A & F(B & F T))"
        r = check(m, f)
        pr = verify_policy(m, f, r.model_scheduler(), dra=r.product.dra, horizon=200)
        assert r.value == 1.0 and pr.value == 1.0 and pr.bounded >= 0.99
        goal = r.product.inf.any(axis=0)
        assert _walk_time(r.product.mdp, r.scheduler, goal) < 60


def test_reach_avoid_scheduler_keeps_the_optimum_and_decides_quickly():
    m = load_prism(GRID)
    f = "!C U (A & (!C U T))"
    for method in METHODS:
        r = check(m, f, method=method)
        pr = verify_policy(m, f, r.model_scheduler(), dra=r.product.dra, horizon=1000,
                           optimum=False)
        assert r.lower - 1e-12 <= pr.value <= r.upper + 1e-12
        assert pr.bounded >= pr.value - 1e-6


def test_no_scheduler_work_without_a_scheduler(monkeypatch):
    """``check(..., scheduler=False)`` and ``pmckit check`` without ``--scheduler`` never
    solve the time problem."""
    from click.testing import CliRunner

    from pmc_kit.cli import main

    def boom(*a, **k):
        raise AssertionError("the scheduler was computed")

    monkeypatch.setattr(ssp, "min_expected_steps", boom)
    import pmc_kit.checker.schedulers as SC
    monkeypatch.setattr(SC, "min_expected_steps", boom)
    m = load_prism(GRID)
    r = check(m, "!C U (A & (!C U T))", scheduler=False)
    assert r.scheduler is None and "scheduler" not in r.seconds
    res = CliRunner().invoke(main, ["check", GRID, "F(A & F T) & G F A"])
    assert res.exit_code == 0, res.output
    res = CliRunner().invoke(main, ["check", GRID, 'Pmax=? [ !"C" U "T" ]'])
    assert res.exit_code == 0, res.output
    with pytest.raises(AssertionError, match="the scheduler was computed"):
        check(m, "!C U (A & (!C U T))")


def test_ssp_solver_on_a_chain_with_a_closed_form():
    # a walk on 0..N with the goal at N: 'step' moves right w.p. 1/2 (else stays): 2 (N - s)
    # steps; 'jump' moves right by 2 w.p. 3/10, else back to 0: worth it only at 0, where
    # T(0) = (1 + 3/10 T(2)) / (3/10)
    N = 30
    trans = {}
    for s in range(N):
        trans[s] = {"step": {s + 1: 0.5, s: 0.5}, "jump": {min(s + 2, N): 0.3, 0: 0.7}}
    trans[N] = {"a": {N: 1.0}}
    m = SparseMDP.from_dict(trans)
    S = structure(m)
    goal = np.zeros(N + 1, bool)
    goal[N] = True
    res = ssp.min_expected_steps(S, np.arange(N), np.ones(S.num_choices, bool), goal)
    exact = [Fraction(2 * (N - s)) for s in range(N)]
    exact[0] = (1 + Fraction(3, 10) * exact[2]) / Fraction(3, 10)
    assert np.allclose(res.steps, [float(x) for x in exact], rtol=1e-12, atol=0)
    assert res.policy.tolist() == [1] + S.row_group_start[1:N].tolist()  # 'jump' at 0, else 'step'


def test_cli_scheduler_file_finishes_the_task(tmp_path):
    """``pmckit check --scheduler`` writes the progressing scheduler: read back, it
    reaches the task within 1000 steps with probability at least 0.99."""
    from click.testing import CliRunner

    from pmc_kit.checker.policy import read_policy
    from pmc_kit.cli import main

    m = load_prism(GRID)
    for name in ("s.json", "s.csv"):
        path = str(tmp_path / name)
        res = CliRunner().invoke(main, ["check", GRID, "F(A & F T)", "--scheduler", path])
        assert res.exit_code == 0, res.output
        assert "scheduler:   written to" in res.output
        pr = verify_policy(m, "F(A & F T)", read_policy(path, m), horizon=1000)
        assert pr.value == 1.0 and pr.bounded >= 0.99
