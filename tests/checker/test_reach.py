"""Quantitative reachability, schedulers, bounded reachability and rewards vs exact oracles."""

from __future__ import annotations

import itertools
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from _checker_models import exact_dtmc_reach, exact_opt_reach, num_schedulers, random_model
from pmc_kit.checker.dtmc import (bsccs, dtmc_reach, induced_dtmc, scheduler_bounded_reach,
                                  scheduler_reach, scheduler_reward)
from pmc_kit.checker.reach import bounded_reach, expected_reward, pmax, pmin, reach_prob
from pmc_kit.errors import LimitExceeded, ModelError
from pmc_kit.explicit import SparseMDP


def _interesting(m):
    """Some state has a value strictly between 0 and 1 (used to bias the sample only)."""
    v = np.concatenate([pmax(m, "target").values, pmin(m, "target", "stay").values])
    return bool(np.any((v > 0) & (v < 1)))


def _small_cases(count, seed0, nmax=6, limit=300, **kw):
    """Random small models, 3 in 4 of them with a value strictly between 0 and 1."""
    out = []
    rng = np.random.default_rng(seed0)
    while len(out) < count:
        n = int(rng.integers(1, nmax + 1))
        m, trans = random_model(rng, n, **kw)
        if num_schedulers(trans) > limit:
            continue
        if len(out) % 4 != 3 and not _interesting(m):
            continue
        out.append((m, trans))
    return out


CASES = _small_cases(70, 7)


@pytest.mark.parametrize("idx", range(len(CASES)))
def test_interval_and_policy_vs_exact(idx):
    m, trans = CASES[idx]
    T, Sy = m.labels["target"], m.labels["stay"]
    for stay in (None, Sy):
        sty = np.flatnonzero(Sy).tolist() if stay is not None else list(range(m.num_states))
        vmax, vmin = exact_opt_reach(trans, np.flatnonzero(T).tolist(), sty)
        for f, exact in ((pmax, vmax), (pmin, vmin)):
            ex = np.array([float(x) for x in exact])
            r = f(m, T, stay)
            assert r.bound <= 1e-10
            assert np.all(np.abs(r.values - ex) <= 1e-10 + 1e-14)
            assert np.all(r.lower <= ex + 1e-14) and np.all(ex <= r.upper + 1e-14)
            # the scheduler is optimal: its induced DTMC has the optimal values
            v = scheduler_reach(m, r.scheduler, T, stay).values
            assert np.allclose(v, ex, atol=1e-9, rtol=0)
            rp = f(m, T, stay, method="policy")
            assert np.allclose(rp.values, ex, atol=1e-12, rtol=0)
            vp = scheduler_reach(m, rp.scheduler, T, stay).values
            assert np.allclose(vp, ex, atol=1e-12, rtol=0)
            ro = f(m, T, stay, method="optimistic")
            assert ro.bound <= 1e-10 and np.all(np.abs(ro.values - ex) <= 1e-10 + 1e-14)
            assert np.all(ro.lower <= ex + 1e-14) and np.all(ex <= ro.upper + 1e-14)
            vo = scheduler_reach(m, ro.scheduler, T, stay).values
            assert np.allclose(vo, ex, atol=1e-9, rtol=0)
            ri = f(m, T, stay, scheduler=False)
            assert ri.scheduler is None and np.array_equal(ri.values, r.values)


def test_pmax_with_end_components_needs_collapsing():
    # 0 <-> 1 form an end component; 1 may also gamble: 1/2 target, 1/2 sink
    m = SparseMDP.from_dict({
        0: {"stay": {1: 1.0}, "go": {2: 0.25, 3: 0.75}},
        1: {"back": {0: 1.0}, "try": {2: 0.5, 3: 0.5}},
        2: {"a": {2: 1.0}},
        3: {"a": {3: 1.0}},
    }, labels={"goal": [2]})
    r = pmax(m, "goal")
    assert np.allclose(r.values, [0.5, 0.5, 1, 0], atol=1e-10) and r.bound <= 1e-10
    assert r.iterations < 10
    # the scheduler must leave the end component: 0 -> stay (towards 1), 1 -> try
    assert r.scheduler.tolist() == [0, 3, 4, 5]
    assert np.allclose(scheduler_reach(m, r.scheduler, "goal").values, r.values)
    # without collapsing, the upper bound is stuck at 1
    with pytest.raises(LimitExceeded, match="stuck in an end component"):
        pmax(m, "goal", collapse_mecs=False, max_iterations=500)


def test_scheduler_avoids_idle_loops_with_ties():
    # every choice of 0 and 1 is optimal by value (Pmax = 1 everywhere), but 'idle' never reaches
    m = SparseMDP.from_dict({
        0: {"idle": {0: 1.0}, "next": {1: 1.0}},
        1: {"idle": {1: 1.0}, "back": {0: 1.0}, "win": {2: 1.0}},
        2: {"a": {2: 1.0}},
    }, labels={"goal": [2]})
    for method in ("interval", "policy"):
        r = pmax(m, "goal", method=method)
        assert r.values.tolist() == [1.0, 1.0, 1.0]
        assert scheduler_reach(m, r.scheduler, "goal").values.tolist() == [1.0, 1.0, 1.0]


def test_slow_convergence_raises_clear_error():
    eps = 1e-4
    m = SparseMDP.from_dict({
        0: {"a": {0: 1 - 2 * eps, 1: eps, 2: eps}},
        1: {"a": {1: 1.0}},
        2: {"a": {2: 1.0}},
    }, labels={"goal": [1]})
    with pytest.raises(LimitExceeded, match="interval iteration did not reach precision"):
        pmax(m, "goal", method="interval", max_iterations=100, fallback=False)
    r = pmax(m, "goal", method="interval", precision=1e-6, fallback=False)
    assert abs(r.values[0] - 0.5) <= 1e-6 and r.bound <= 1e-6 and r.method == "interval"
    o = pmax(m, "goal", precision=1e-6, method="optimistic", fallback=False)
    assert o.lower[0] <= 0.5 <= o.upper[0] and o.bound <= 1e-6
    # (65,000 sweeps: by default the slow convergence is noticed after 1,000 of them and an
    # exact solve answers; the model's floating-point probabilities give 0.5 + 5.5e-14)
    e6 = pmax(m, "goal", method="interval", precision=1e-6)
    assert abs(e6.values[0] - 0.5) <= 1e-13 and e6.iterations <= 1000
    assert e6.method == "sparse LU (interval iteration converged too slowly)"
    with pytest.raises(LimitExceeded):
        pmax(m, "goal", method="optimistic", max_iterations=100, fallback=False)
    # by default the exhausted budget falls back to an exact solve
    for method in ("interval", "optimistic"):
        e = pmax(m, "goal", max_iterations=100, method=method)
        assert abs(e.values[0] - 0.5) <= 1e-13 and e.method.startswith("sparse LU (")
        assert "max_iterations" in e.method or "too slowly" in e.method
    assert r.lower[0] <= 0.5 <= r.upper[0]
    assert abs(dtmc_reach(m, "goal").values[0] - 0.5) < 1e-12


def test_precision_below_float_resolution_stalls_with_clear_error():
    m = SparseMDP.from_dict({
        0: {"a": {0: 0.3, 1: 0.3, 2: 0.4}, "b": {1: 0.1, 0: 0.9}},
        1: {"a": {0: 0.5, 3: 0.25, 2: 0.25}},
        2: {"a": {2: 1.0}},
        3: {"a": {3: 1.0}},
    }, labels={"goal": [3]})
    with pytest.raises(LimitExceeded, match="stalled"):
        pmax(m, "goal", method="interval", precision=1e-30, fallback=False)
    assert pmax(m, "goal", method="interval", precision=1e-13).bound <= 1e-13
    # by default the stalled iteration falls back to policy iteration with exact solves
    r = pmax(m, "goal", method="interval", precision=1e-30)
    assert r.method == "policy iteration (interval iteration stalled)"
    exact = pmax(m, "goal", method="policy").values
    assert np.allclose(r.values, exact, atol=1e-15, rtol=0)


def test_errors():
    m = SparseMDP.from_dict({0: {"a": {0: 1.0}}}, labels={"goal": [0]})
    with pytest.raises(ModelError, match="unknown label 'nope'"):
        pmax(m, "nope")
    with pytest.raises(ValueError, match="unknown method"):
        pmax(m, "goal", method="magic")
    with pytest.raises(ModelError, match="scheduler picks choice"):
        induced_dtmc(m, [3])
    m2 = SparseMDP.from_dict({0: {"a": {0: 1.0}, "b": {0: 1.0}}})
    with pytest.raises(ValueError, match="needs a DTMC"):
        reach_prob(m2, [0], method="linear")


def test_target_as_indices_and_masks_agree():
    m, _ = CASES[3]
    T = m.labels["target"]
    a = pmax(m, T).values
    b = pmax(m, np.flatnonzero(T)).values
    c = pmax(m, "target").values
    assert np.array_equal(a, b) and np.array_equal(a, c)


DTMC_CASES = _small_cases(40, 11, nmax=9, dtmc=True)


@pytest.mark.parametrize("idx", range(len(DTMC_CASES)))
def test_dtmc_methods_vs_exact(idx):
    m, trans = DTMC_CASES[idx]
    T, Sy = m.labels["target"], m.labels["stay"]
    P = [{t: Fraction(p) for t, p in next(iter(trans[s].values())).items()} for s in range(len(trans))]
    ex = np.array([float(x) for x in exact_dtmc_reach(P, set(np.flatnonzero(T).tolist()),
                                                      set(np.flatnonzero(Sy).tolist()))])
    for method in ("linear", "interval", "policy"):
        assert np.allclose(dtmc_reach(m, T, Sy, method=method).values, ex, atol=1e-10, rtol=0)
    # BSCCs: in a DTMC every path ends in a BSCC with probability 1
    k, lab = bsccs(m)
    assert k >= 1
    assert np.allclose(dtmc_reach(m, lab >= 0).values, 1.0)


def _naive_bounded(m, T, Sy, steps, maximize):
    n = m.num_states
    x = [1.0 if T[s] else 0.0 for s in range(n)]
    for _ in range(steps):
        y = list(x)
        for s in range(n):
            if T[s] or not Sy[s]:
                continue
            vals = [sum(p * x[int(t)] for t, p in zip(*m.successors(a))) for a in m.choices(s)]
            y[s] = max(vals) if maximize else min(vals)
        x = y
    return np.array(x)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31), st.integers(1, 10), st.integers(0, 12))
def test_bounded_reach_vs_naive(seed, n, steps):
    rng = np.random.default_rng(seed)
    m, _ = random_model(rng, n)
    T, Sy = m.labels["target"], m.labels["stay"]
    for mx in (True, False):
        got = bounded_reach(m, T, steps, Sy, maximize=mx)
        assert np.allclose(got, _naive_bounded(m, T, Sy, steps, mx), atol=1e-12)
    # bounded values increase to the unbounded one
    assert np.all(bounded_reach(m, T, steps, Sy) <= pmax(m, T, Sy).upper + 1e-12)
    sched = pmax(m, T, Sy).scheduler
    d = induced_dtmc(m, sched)
    assert np.allclose(scheduler_bounded_reach(m, sched, T, steps, Sy),
                       _naive_bounded(d, T, Sy, steps, True), atol=1e-12)


def _exact_reward_dtmc(P, r, target):
    """Exact expected reward until target for a DTMC (inf where not reached a.s.)."""
    n = len(P)
    prob = exact_dtmc_reach(P, target, set(range(n)))
    fin = [s for s in range(n) if prob[s] == 1 and s not in target]
    idx = {s: i for i, s in enumerate(fin)}
    A = [[Fraction(0)] * len(fin) for _ in fin]
    b = [Fraction(r[s]) for s in fin]
    for s in fin:
        A[idx[s]][idx[s]] += 1
        for t, p in P[s].items():
            if t in idx:
                A[idx[s]][idx[t]] -= p
    from _checker_models import _solve_exact
    x = _solve_exact(A, b) if fin else []
    out = []
    for s in range(n):
        if s in target:
            out.append(0.0)
        elif s in idx:
            out.append(float(x[idx[s]]))
        else:
            out.append(np.inf)
    return np.array(out)


@pytest.mark.parametrize("idx", range(30))
def test_rewards_vs_exact_brute_force(idx):
    m, trans = CASES[idx]
    rng = np.random.default_rng(idx)
    n = m.num_states
    r = rng.integers(0, 4, size=n).astype(float)
    tgt = set(np.flatnonzero(m.labels["target"]).tolist())
    acts = [list(trans[s].values()) for s in range(n)]
    vals = []
    for pick in itertools.product(*[range(len(a)) for a in acts]):
        P = [{t: Fraction(p) for t, p in acts[s][pick[s]].items()} for s in range(n)]
        vals.append(_exact_reward_dtmc(P, r, tgt))
    vals = np.array(vals)
    for mx, ex in ((False, vals.min(axis=0)), (True, vals.max(axis=0))):
        res = expected_reward(m, "target", state_reward=r, maximize=mx)
        fin = np.isfinite(ex)
        assert np.array_equal(np.isfinite(res.values), fin)
        assert np.allclose(res.values[fin], ex[fin], rtol=1e-9, atol=1e-9)
        v = scheduler_reward(m, res.scheduler, "target", state_reward=r).values
        assert np.allclose(v[fin], ex[fin], rtol=1e-9, atol=1e-9)
    # choice rewards equal to the state rewards give the same result
    cr = r[m.choice_state]
    a = expected_reward(m, "target", choice_reward=cr).values
    b = expected_reward(m, "target", state_reward=r).values
    assert np.array_equal(a, b)


def test_zero_reward_end_component_rmin():
    # 0 <-> 1 with zero reward; exits: 0 -> goal at cost 2, 1 -> goal at cost 1
    m = SparseMDP.from_dict({
        0: {"a": {1: 1.0}, "c": {2: 1.0}},
        1: {"b": {0: 1.0}, "d": {2: 1.0}},
        2: {"x": {2: 1.0}},
    }, labels={"goal": [2]})
    cr = np.array([0.0, 2.0, 0.0, 1.0, 0.0])
    r = expected_reward(m, "goal", choice_reward=cr)
    assert r.values.tolist() == [1.0, 1.0, 0.0]
    assert scheduler_reward(m, r.scheduler, "goal", choice_reward=cr).values.tolist() == [1.0, 1.0, 0.0]
    rmax = expected_reward(m, "goal", choice_reward=cr, maximize=True)
    assert rmax.values.tolist() == [np.inf, np.inf, 0.0]
    with pytest.raises(ModelError):
        expected_reward(m, "goal", choice_reward=-cr)


def test_duck_typed_model_and_structure_cache():
    from types import SimpleNamespace

    m, _ = CASES[5]
    duck = SimpleNamespace(row_group_start=np.asarray(m.row_group_start),
                           row_start=np.asarray(m.row_start), col=np.asarray(m.col),
                           prob=np.asarray(m.prob), labels=dict(m.labels))
    for f in (pmax, pmin):
        a, b = f(m, "target", "stay"), f(duck, "target", "stay")
        assert np.array_equal(a.values, b.values) and np.array_equal(a.scheduler, b.scheduler)


def _grid(k, hole=0.02):
    """k x k grid, moves N/E/S/W succeed with 1 - 2*0.09 - hole, slip sideways, fall into a hole."""
    trans = {}
    H = k * k
    for x in range(k):
        for y in range(k):
            s = x * k + y
            acts = {"wait": {s: 1.0}}
            for name, (dx, dy) in zip("NESW", [(-1, 0), (0, 1), (1, 0), (0, -1)]):
                def d(ax, ay):
                    return min(max(x + ax, 0), k - 1) * k + min(max(y + ay, 0), k - 1)
                dist = {}
                for (ax, ay), p in [((dx, dy), 1 - 0.18 - hole), ((dy, dx), 0.09), ((-dy, -dx), 0.09)]:
                    t = d(ax, ay)
                    dist[t] = dist.get(t, 0) + p
                dist[H] = hole
                acts[name] = dist
            trans[s] = acts
    trans[H] = {"wait": {H: 1.0}}
    return SparseMDP.from_dict(trans, labels={"goal": [H - 1], "hole": [H]})


def test_grid_world_interval_vs_policy_and_scheduler():
    m = _grid(25)
    r = pmax(m, "goal")
    p = pmax(m, "goal", method="policy")
    assert r.bound <= 1e-10 and r.iterations > 10
    assert np.max(np.abs(r.values - p.values)) <= 1e-10
    assert np.all(r.lower <= p.values + 1e-12) and np.all(p.values <= r.upper + 1e-12)
    v = scheduler_reach(m, r.scheduler, "goal").values
    assert np.max(np.abs(v - p.values)) <= 1e-9
    o = pmax(m, "goal", method="optimistic")
    assert o.bound <= 1e-10 and np.max(np.abs(o.values - p.values)) <= 1e-10
    assert np.all(o.lower <= p.values + 1e-12) and np.all(p.values <= o.upper + 1e-12)
    # Pmin: waiting forever is optimal
    assert np.array_equal(pmin(m, "goal").values[:-2], np.zeros(m.num_states - 2))
    # bounded reachability converges to the unbounded value from below
    b = bounded_reach(m, "goal", 400)
    assert np.all(b <= r.upper + 1e-12) and np.max(r.values - b) < 1e-3
