"""finite_horizon (and bounded_reach on it) against an exact rational recursion."""

from __future__ import annotations

import random
from fractions import Fraction

import numpy as np
import pytest

from pmc_kit.checker.horizon import bounded_reach, finite_horizon

from _randmodels import random_model


def _exact(m, steps, reward, cont, maximize):
    """``v_{k+1}(s) = opt_a sum_t P(s,a,t) (reward[t] + cont[t] v_k(t))`` in fractions."""
    n = m.num_states
    rw = [Fraction(float(x)) for x in reward]
    v = [Fraction(0)] * n
    opt = max if maximize else min
    for _ in range(steps):
        new = []
        for s in range(n):
            vals = []
            for a in m.choices(s):
                cols, probs = m.successors(a)
                vals.append(sum(Fraction(float(p)) * (rw[t] + (v[t] if cont[t] else 0))
                                for t, p in zip(cols.tolist(), probs.tolist())))
            new.append(opt(vals))
        v = new
    return v


@pytest.mark.parametrize("seed", range(40))
def test_finite_horizon_matches_the_exact_recursion(seed):
    rng = random.Random(seed)
    m = random_model(rng, kind="dtmc" if seed % 4 == 0 else "mdp", max_states=8)
    n = m.num_states
    nr = np.random.default_rng(seed)
    reward = np.round(nr.random(n) * 8) / 8 * (nr.random(n) < 0.6)
    cont = nr.random(n) < 0.7
    steps = int(nr.integers(0, 7))
    for maximize in (True, False):
        want = _exact(m, steps, reward, cont, maximize)
        got = finite_horizon(m, steps, reward, cont, maximize=maximize)
        assert np.allclose(got, [float(x) for x in want], atol=1e-12, rtol=0)
        # only some states asked for: the same values there, 0 elsewhere
        some = nr.random(n) < 0.5
        part = finite_horizon(m, steps, reward, cont, maximize=maximize, states=some)
        assert np.array_equal(part[some], got[some]) and not part[~some].any()


@pytest.mark.parametrize("seed", range(30))
def test_bounded_reach_is_the_step_bounded_until(seed):
    rng = random.Random(100 + seed)
    m = random_model(rng, max_states=8)
    T, S = m.labels["a"], m.labels["b"]
    for steps in (0, 1, 3, 6):
        for maximize in (True, False):
            # reward 1 on entering the target; the run goes on through stay & ~target
            want = _exact(m, steps, T.astype(float), S & ~T, maximize)
            x = bounded_reach(m, T, steps, S, maximize=maximize)
            assert np.all(x[T] == 1.0) and np.all(x[~S & ~T] == 0.0)
            act = S & ~T
            exp = np.array([float(v) for v in want])
            assert np.allclose(x[act], exp[act] if steps else 0.0, atol=1e-12, rtol=0)


def test_negative_steps_and_bad_reward():
    m = random_model(random.Random(1), max_states=4)
    with pytest.raises(ValueError, match="non-negative"):
        finite_horizon(m, -1, np.zeros(m.num_states), None)
    with pytest.raises(ValueError, match="reward has shape"):
        finite_horizon(m, 2, np.zeros(m.num_states + 1), np.ones(m.num_states, bool))
