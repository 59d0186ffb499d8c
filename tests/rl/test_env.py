"""The product environment: Gymnasium's checker, CheckRabin rewards, encodings."""

import pytest

from pmc_kit.automata.dra import DRA
from pmc_kit.rl.common import translate_formula
from pmc_kit.rl.env import ProductEnv, RewardConfig, dra_state_kinds

PAPER = "F(A & F(B & F T)) & G F A & G F B & G !C"


@pytest.mark.rl
def test_env_passes_gymnasium_checker(small, grid10):
    from gymnasium.utils.env_checker import check_env
    m, phi, dra = small
    check_env(ProductEnv(m, dra), skip_render_check=True)
    _, dra2 = translate_formula(PAPER)
    check_env(ProductEnv(grid10, dra2, encoding="coords"), skip_render_check=True)
    check_env(ProductEnv(grid10, dra2, encoding="onehot"), skip_render_check=True)


def test_rejecting_sink_of_g_not_c():
    # q0 --c--> q1 (sink), q0 accepting Buchi state with a self-loop otherwise
    dra = DRA(("c",), [[0, 1], [1, 1]], 0, [[False, False]], [[True, False]])
    acc, fin, rej = dra_state_kinds(dra)
    assert acc.tolist() == [True, False] and rej.tolist() == [False, True]
    assert not fin.any()


def test_rabin_fin_states_are_not_rejecting():
    # F G a: pair (Fin = {q1}, Inf = {q0}); q0 after a, q1 after !a
    dra = DRA(("a",), [[1, 0], [1, 0]], 1, [[False, True]], [[True, False]])
    acc, fin, rej = dra_state_kinds(dra)
    assert acc.tolist() == [True, False]
    assert fin.tolist() == [False, True]
    assert not rej.any()


@pytest.mark.rl  # observation_space is gymnasium's
def test_check_rabin_rewards_and_termination(small):
    m, phi, dra = small
    env = ProductEnv(m, dra, reward=RewardConfig(accept=7.0, reject=-5.0, step=-0.5))
    obs, info = env.reset(seed=1)
    assert info["s"] == 0 and env.observation_space.contains(obs)
    a_idx, b_idx = env.action_names.index("a"), env.action_names.index("b")
    obs, r, term, trunc, info = env.step(a_idx)
    assert (info["s"], r, term, trunc) == (1, -0.5, False, False)
    totals = {2: 0, 3: 0}
    for seed in range(200):
        env.reset(seed=seed)
        env.step(a_idx)
        _, r, term, trunc, info = env.step(a_idx)
        assert term and not trunc
        assert r == (7.0 if info["s"] == 2 else -5.0)
        totals[info["s"]] += 1
    assert 160 <= totals[2] <= 195  # 0.9 of 200


def test_truncation_at_horizon(small):
    m, phi, dra = small
    env = ProductEnv(m, dra, max_steps=3)
    env.reset(seed=0)
    b_back = env.action_names.index("b")
    a_idx = env.action_names.index("a")
    outs = [env.step(a) for a in (a_idx, b_back, a_idx)]
    assert [o[3] for o in outs] == [False, False, True]
    assert not any(o[2] for o in outs)


def test_initial_automaton_state_reads_initial_label(small):
    m, phi, dra = small
    env = ProductEnv(m, dra)
    _, info = env.reset(seed=0, options={"state": 2})
    assert env.accepting[info["q"]]  # the goal's own label is read first


def test_coords_encoding(grid10):
    _, dra = translate_formula("F T")
    env = ProductEnv(grid10, dra, encoding="coords")
    obs, info = env.reset(seed=0)
    assert obs.shape == (2 + dra.num_states,)
    assert obs[:2] == pytest.approx([4 / 9, 1 / 9])
    assert obs[2 + info["q"]] == 1.0


def test_disabled_action_acts_like_first_choice():
    from pmc_kit.explicit import SparseMDP
    m = SparseMDP.from_dict({0: {"a": {1: 1.0}, "b": {0: 1.0}}, 1: {"a": {1: 1.0}}},
                            labels={"g": [1]})
    _, dra = translate_formula("F g")
    env = ProductEnv(m, dra)
    env.reset(seed=0, options={"state": 1})
    b = env.action_names.index("b")
    assert not env.mask[1, b]
    _, _, _, _, info = env.step(b)
    assert info["s"] == 1 and info["action_mask"].tolist() == env.mask[1].tolist()
