"""Topological sound iteration (``method="topological"``) vs exact oracles and policy iteration."""

from __future__ import annotations

import numpy as np
import pytest

from _checker_models import exact_opt_reach, num_schedulers, random_mdp_dict, random_model
from pmc_kit.checker import topo
from pmc_kit.checker.dtmc import scheduler_reach
from pmc_kit.checker.graph import scc
from pmc_kit.checker.options import SolverOptions
from pmc_kit.checker.reach import pmax, pmin, reach_prob
from pmc_kit.errors import LimitExceeded
from pmc_kit.explicit import SparseMDP


def _cases(count, seed, nmax=7, limit=400, **kw):
    out = []
    rng = np.random.default_rng(seed)
    while len(out) < count:
        n = int(rng.integers(1, nmax + 1))
        m, trans = random_model(rng, n, **kw)
        if num_schedulers(trans) <= limit:
            out.append((m, trans))
    return out


CASES = _cases(60, 11)


@pytest.fixture(params=["iterate", "solve"])
def mode(request):
    """Both level solvers: interval iteration only, and solve-and-verify on every level
    (the options of the topological method)."""
    return SolverOptions(method="topological",
                         policy_min_groups=1 if request.param == "solve" else 10**12)


def _check_against(m, T, stay, f, exact, precision=1e-10, options=None):
    r = f(m, T, stay, method="topological", precision=precision, options=options)
    assert r.method == "topological"
    assert r.bound <= precision
    assert np.all(r.upper - r.lower <= 2 * precision + 1e-15)
    assert np.all(r.lower <= exact + 1e-14) and np.all(exact <= r.upper + 1e-14)
    assert np.all(np.abs(r.values - exact) <= precision + 1e-14)
    v = scheduler_reach(m, r.scheduler, T, stay).values
    assert np.allclose(v, exact, atol=1e-9, rtol=0)
    return r


@pytest.mark.parametrize("idx", range(len(CASES)))
def test_topological_vs_exact(idx, mode):
    m, trans = CASES[idx]
    T, Sy = m.labels["target"], m.labels["stay"]
    for stay in (None, Sy):
        sty = np.flatnonzero(Sy).tolist() if stay is not None else list(range(m.num_states))
        vmax, vmin = exact_opt_reach(trans, np.flatnonzero(T).tolist(), sty)
        for f, exact in ((pmax, vmax), (pmin, vmin)):
            ex = np.array([float(x) for x in exact])
            _check_against(m, T, stay, f, ex, options=mode)


def _layered(rng, layers: int, width: int, *, p_back: float = 0.0) -> SparseMDP:
    """Layers of small random MDPs (end components, self-loops) feeding the next layers:
    many SCCs, many topological levels, MECs to collapse."""
    trans = {}
    n = layers * width + 2
    goal, sink = n - 2, n - 1
    for L in range(layers):
        base = L * width
        local = random_mdp_dict(rng, width, max_actions=3, max_succ=3, p_absorb=0.0, p_self=0.3)
        for s, acts in local.items():
            out = {}
            for a, dist in acts.items():
                d = {base + t: p * 0.75 for t, p in dist.items()}
                r = rng.random()
                if L + 1 < layers and r < 0.6:
                    nxt = base + width + int(rng.integers(width * (layers - L - 1)))
                else:
                    nxt = goal if r < 0.8 else sink
                if p_back and L > 0 and rng.random() < p_back:
                    nxt = int(rng.integers(base))  # an edge back: merges layers into one SCC
                d[nxt] = d.get(nxt, 0.0) + 0.25
                out[a] = d
            if rng.random() < 0.3:  # a choice staying inside the layer: end components
                out["loop"] = {base + int(rng.integers(width)): 1.0}
            trans[base + s] = out
    trans[goal] = {"a": {goal: 1.0}}
    trans[sink] = {"a": {sink: 1.0}}
    return SparseMDP.from_dict(trans, labels={"goal": [goal]})


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("p_back", [0.0, 0.05])
def test_topological_vs_policy_many_sccs(seed, p_back, mode):
    rng = np.random.default_rng(100 + seed)
    m = _layered(rng, layers=25, width=8, p_back=p_back)
    k, _ = scc(m)
    assert k > 10 or p_back > 0
    for f in (pmax, pmin):
        exact = f(m, "goal", method="policy").values
        r = _check_against(m, "goal", None, f, exact, precision=1e-8, options=mode)
        assert r.values[-2] == 1.0 and r.values[-1] == 0.0


def test_quotient_levels_are_topological():
    rng = np.random.default_rng(5)
    for _ in range(20):
        m = _layered(rng, layers=int(rng.integers(2, 12)), width=int(rng.integers(1, 6)),
                     p_back=float(rng.choice([0.0, 0.1])))
        from pmc_kit.checker.graph import structure
        from pmc_kit.checker.policyiter import group_offsets as _group_offsets
        S = structure(m)
        B = S.matrix
        offs = _group_offsets(S.choice_state)
        level, L = topo.quotient_levels(B, offs)
        assert level.min() == 0 and level.max() == L - 1
        k, lab = scc(m)
        G = B.tocoo()
        src, dst = S.choice_state[G.row], G.col
        # edges never go up; edges within a level stay inside one SCC
        assert np.all(level[dst] <= level[src])
        same = level[dst] == level[src]
        assert np.all(lab[dst[same]] == lab[src[same]])
        # one SCC: one level
        for c in range(k):
            assert len(np.unique(level[lab == c])) == 1


def test_catch_all_level():
    rng = np.random.default_rng(9)
    m = _layered(rng, layers=20, width=3)
    for f in (pmax, pmin):
        exact = f(m, "goal", method="policy").values
        _check_against(m, "goal", None, f, exact, precision=1e-9,
                       options=SolverOptions(max_levels=3))


def test_end_component_collapsed_and_scheduler_leaves_it():
    m = SparseMDP.from_dict({
        0: {"stay": {1: 1.0}, "go": {2: 0.25, 3: 0.75}},
        1: {"back": {0: 1.0}, "try": {2: 0.5, 3: 0.5}},
        2: {"a": {2: 1.0}},
        3: {"a": {3: 1.0}},
    }, labels={"goal": [2]})
    r = pmax(m, "goal", method="topological")
    assert np.allclose(r.values, [0.5, 0.5, 1, 0], atol=1e-10) and r.bound <= 1e-10
    assert np.allclose(scheduler_reach(m, r.scheduler, "goal").values, r.values)


def test_grid_solve_and_verify_matches_interval():
    """A 12x12 grid with slips (one big SCC): solve-and-verify brackets interval iteration."""
    n = 12
    trans = {}
    idx = lambda x, y: x * n + y  # noqa: E731
    bad = {idx(i, i) for i in range(3, 8)}
    goal = idx(n - 2, n - 2)
    moves = [(0, 1), (1, 0), (0, -1), (-1, 0), (0, 0)]
    for x in range(n):
        for y in range(n):
            s = idx(x, y)
            if s in bad or s == goal:
                trans[s] = {"a": {s: 1.0}}
                continue
            acts = {}
            for a, (dx, dy) in enumerate(moves):
                d = {}
                for b, (ex, ey) in enumerate(moves):
                    t = idx(min(max(x + ex, 0), n - 1), min(max(y + ey, 0), n - 1))
                    d[t] = d.get(t, 0.0) + (0.75 if a == b else 0.0625)
                acts[f"m{a}"] = d
            trans[s] = acts
    m = SparseMDP.from_dict(trans, labels={"goal": [goal], "bad": sorted(bad)})
    solve = SolverOptions(policy_min_groups=1)
    for f in (pmax, pmin):
        a = f(m, "goal", method="interval", options=solve)
        b = f(m, "goal", method="topological", options=solve)
        p = f(m, "goal", method="policy", options=solve)
        assert b.bound <= 1e-10
        assert np.all(b.lower <= a.upper + 1e-15) and np.all(a.lower <= b.upper + 1e-15)
        assert np.all(b.lower <= p.values + 1e-13) and np.all(p.values <= b.upper + 1e-13)
        v = scheduler_reach(m, b.scheduler, "goal").values
        assert np.allclose(v, p.values, atol=1e-9)


def test_limits_and_errors():
    eps = 1e-4
    m = SparseMDP.from_dict({
        0: {"a": {0: 1 - 2 * eps, 1: eps, 2: eps}},
        1: {"a": {1: 1.0}},
        2: {"a": {2: 1.0}},
    }, labels={"goal": [1]})
    # solve-and-verify needs no iterations on this slowly converging self-loop ...
    r = pmax(m, "goal", method="topological", max_iterations=100)
    assert r.lower[0] <= 0.5 <= r.upper[0] and r.bound <= 1e-10
    # ... interval iteration (solve-and-verify off) hits the iteration limit
    iterate = SolverOptions(policy_min_groups=10**9)
    with pytest.raises(LimitExceeded):
        pmax(m, "goal", method="topological", max_iterations=100, fallback=False,
             options=iterate)
    # (the exact value of the model's floating-point probabilities is 0.5 + 5.4e-14)
    r = pmax(m, "goal", method="topological", precision=1e-6, options=iterate)
    assert r.lower[0] <= 0.5 + 1e-13 and 0.5 <= r.upper[0] and r.bound <= 1e-6
    # ... unless the level falls back to an exact solve (the default)
    r = pmax(m, "goal", method="topological", max_iterations=100, options=iterate)
    assert r.lower[0] <= 0.5 + 1e-13 and 0.5 <= r.upper[0] and r.bound <= 1e-14
    assert r.method == "topological, sparse LU on the quotient (interval iteration reached " \
                       "max_iterations)"
    # collapse_mecs=False keeps the old diagnostic
    m2 = SparseMDP.from_dict({
        0: {"stay": {1: 1.0}, "go": {2: 0.25, 3: 0.75}},
        1: {"back": {0: 1.0}, "try": {2: 0.5, 3: 0.5}},
        2: {"a": {2: 1.0}},
        3: {"a": {3: 1.0}},
    }, labels={"goal": [2]})
    with pytest.raises(LimitExceeded, match="stuck in an end component"):
        pmax(m2, "goal", method="topological", collapse_mecs=False, max_iterations=500,
             options=iterate)


def test_no_scheduler_same_values():
    m, _ = CASES[3]
    a = reach_prob(m, "target", method="topological")
    b = reach_prob(m, "target", method="topological", scheduler=False)
    assert b.scheduler is None and np.array_equal(a.values, b.values)


def test_catch_all_level_is_used():
    from pmc_kit.checker.graph import structure
    from pmc_kit.checker.policyiter import group_offsets as _group_offsets
    m = _layered(np.random.default_rng(3), layers=10, width=2)
    S = structure(m)
    offs = _group_offsets(S.choice_state)
    _, L = topo.quotient_levels(S.matrix, offs)
    _, L3 = topo.quotient_levels(S.matrix, offs, max_levels=3)
    assert L > 3 and L3 == 3


@pytest.mark.storm
def test_topological_vs_storm_exact(tmp_path):
    """Medium random MDPs (30..300 states) and layered ones vs Storm's exact engine."""
    import os

    from _storm import StormCrash, run_storm, to_storm_files

    rng = np.random.default_rng(77)
    models = []
    for i in range(12):
        if i % 3 == 2:
            m = _layered(rng, layers=int(rng.integers(5, 30)), width=int(rng.integers(2, 10)),
                         p_back=float(rng.choice([0.0, 0.05])))
            m = SparseMDP.from_dict({s: {m.action_names[m.choice_action[c]]:
                                         dict(zip(*map(np.ndarray.tolist, m.successors(c))))
                                         for c in m.choices(s)} for s in range(m.num_states)},
                                    labels={"target": m.labels["goal"],
                                            "stay": np.ones(m.num_states, bool)})
        else:
            m, _ = random_model(rng, int(rng.integers(30, 300)), max_actions=3, max_succ=3,
                                p_absorb=0.2, p_target=0.1)
        models.append(m)
    props = ['Pmax=? [F "target"]', 'Pmin=? [F "target"]',
             'Pmax=? ["stay" U "target"]', 'Pmin=? ["stay" U "target"]']
    jobs = []
    for i, m in enumerate(models):
        job = to_storm_files(m, os.path.join(str(tmp_path), f"t{i}"))
        job["props"] = props
        jobs.append(job)
    try:
        res = run_storm(jobs, timeout=240)
    except StormCrash as e:
        pytest.skip(f"stormpy run failed: {e}")
    for pi_min in (10**12, 1):
        opts = SolverOptions(policy_min_groups=pi_min)
        for m, vals in zip(models, res):
            T, Sy = m.labels["target"], m.labels["stay"]
            for (f, stay), ref in zip([(pmax, None), (pmin, None), (pmax, Sy), (pmin, Sy)],
                                      vals):
                ref = np.asarray(ref)
                r = f(m, T, stay, method="topological", options=opts)
                assert r.bound <= 1e-10
                assert np.all(r.lower <= ref + 1e-12) and np.all(ref <= r.upper + 1e-12)
                v = scheduler_reach(m, r.scheduler, T, stay).values
                assert np.allclose(v, ref, atol=1e-9)
