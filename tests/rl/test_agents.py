"""Every agent reaches the checker's optimum on a small MDP (verified exactly), smoke
runs on the paper's grid, and the numpy network against torch autograd.  DQN and
DIQL need torch (the rl extra); tabular Q-learning and the model-based agent do not."""

import importlib

import numpy as np
import pytest

from pmc_kit.checker.ltl_check import check
from pmc_kit.checker.policy import verify_policy
from pmc_kit.rl import model_based, qlearning
from pmc_kit.rl.common import translate_formula
from pmc_kit.rl.env import ProductEnv
from pmc_kit.rl.evaluate import Evaluator
from pmc_kit.rl.mlp import MLP, Adam

SMALL_PMAX = 0.9  # Pmax(!c U g) on the small MDP of conftest.py

SMALL_ARGS = {
    "qlearning": ("qlearning", dict(total_steps=3000, alpha=0.2)),
    "dqn": ("dqn", dict(total_steps=3000, learning_starts=100, exploration_fraction=0.4)),
    "dqn-torch": ("dqn", dict(total_steps=2000, learning_starts=100, exploration_fraction=0.4,
                              backend="torch")),
    "diql": ("diql", dict(total_steps=3000, learning_starts=100, exploration_fraction=0.4)),
    "model-based": ("model_based", dict(total_steps=1000, replan_every=100, known_threshold=5)),
}
#: the agents whose modules import torch
DEEP = {"dqn", "diql"}


def _agent(module: str):
    return importlib.import_module(f"pmc_kit.rl.{module}")


def _params(names, module_of):
    """``names`` as parameters, those of the deep agents marked ``rl``."""
    return [pytest.param(n, marks=pytest.mark.rl) if module_of(n) in DEEP else n for n in names]


@pytest.mark.parametrize("name", _params(SMALL_ARGS, lambda n: SMALL_ARGS[n][0]))
def test_agent_reaches_optimum_on_small_mdp(small, name):
    m, phi, dra = small
    module, kw = SMALL_ARGS[name]
    mod = _agent(module)
    env = ProductEnv(m, dra, max_steps=50)
    ev = Evaluator(env, phi)
    assert ev.prob_opt == pytest.approx(SMALL_PMAX, abs=1e-9)
    for seed in (0, 1):
        res = mod.train(env, mod.Args(seed=seed, **kw), evaluator=ev, eval_every=500)
        # verified independently: the greedy policy as a callable on (s, q)
        pr = verify_policy(m, phi, ev.policy_callable(res.table), dra=dra)
        assert pr.value == pytest.approx(pr.optimum, abs=1e-9), (name, seed, res.final)
        assert res.final["prob"] == pytest.approx(SMALL_PMAX, abs=1e-9)
        assert res.curve[0]["step"] == 0 and res.curve[-1]["step"] == kw["total_steps"]


def test_evaluator_return_matches_simulation(small):
    m, phi, dra = small
    env = ProductEnv(m, dra, max_steps=20)
    ev = Evaluator(env, phi)
    table = np.full((env.n, env.Q), env.action_names.index("a"), np.int64)
    e = ev.evaluate(table)
    assert e.prob == pytest.approx(0.9) and e.bounded == pytest.approx(0.9)
    assert e.ret == pytest.approx(0.9 * 100 - 0.1 * 100 - 1)  # step, then accept/reject
    assert e.ret_opt == pytest.approx(e.ret)
    # Monte Carlo with the env agrees
    rets = []
    for seed in range(400):
        _, info = env.reset(seed=seed)
        tot, done = 0.0, False
        while not done:
            _, r, term, trunc, info = env.step(table[info["s"], info["q"]])
            tot += r
            done = term or trunc
        rets.append(tot)
    assert np.mean(rets) == pytest.approx(e.ret, abs=8)


def test_evaluator_optimum_table_is_optimal(grid10):
    phi, dra = translate_formula("!C U (A & (!C U T))")
    env = ProductEnv(grid10, dra)
    ev = Evaluator(env, phi)
    t = ev.optimal_table()
    t[t < 0] = 0
    e = ev.evaluate(t)
    assert 0 < e.prob_opt < 1
    assert e.prob == pytest.approx(e.prob_opt, abs=1e-9)
    assert e.bounded <= e.bounded_opt + 1e-12 and e.ret <= e.ret_opt + 1e-9


@pytest.mark.parametrize("module", _params(["qlearning", "dqn", "diql", "model_based"],
                                            lambda n: n))
def test_smoke_300_steps_on_paper_grid(grid10, module):
    mod = _agent(module)
    phi, dra = translate_formula("F(A & F(B & F T)) & G F A & G F B & G !C")
    env = ProductEnv(grid10, dra)
    ev = Evaluator(env, phi)
    kw = {"learning_starts": 50} if module in DEEP else {}
    res = mod.train(env, mod.Args(total_steps=300, seed=3, **kw), evaluator=ev, eval_every=100)
    assert [r["step"] for r in res.curve] == [0, 100, 200, 300]
    assert res.table.shape == (env.n, env.Q)
    assert ev.prob_opt == 0.0  # G !C cannot hold forever when every move can slip onto C
    assert 0.99 < ev.bounded_opt < 1.0
    assert all(0 <= r["bounded"] <= r["bounded_opt"] + 1e-12 for r in res.curve)


@pytest.mark.rl
def test_numpy_mlp_gradient_matches_torch():
    import torch
    rng = np.random.default_rng(0)
    d, k, B = 13, 4, 32
    net = MLP((d, 16, 16, k), rng)
    X = rng.random((B, d)).astype(np.float32)
    a = rng.integers(0, k, B)
    y = rng.standard_normal(B).astype(np.float32)
    loss = net.mse_step_grad(X, a, y)
    tn = torch.nn.Sequential(torch.nn.Linear(d, 16), torch.nn.ReLU(), torch.nn.Linear(16, 16),
                             torch.nn.ReLU(), torch.nn.Linear(16, k))
    with torch.no_grad():
        for j, layer in enumerate((tn[0], tn[2], tn[4])):
            layer.weight.copy_(torch.from_numpy(net.W[j].T.copy()))
            layer.bias.copy_(torch.from_numpy(net.b[j].copy()))
    out = tn(torch.from_numpy(X))
    L = ((out.gather(1, torch.from_numpy(a).unsqueeze(1)).squeeze(1) - torch.from_numpy(y)) ** 2).mean()
    L.backward()
    assert loss == pytest.approx(float(L.detach()), rel=1e-5)
    for j, layer in enumerate((tn[0], tn[2], tn[4])):
        np.testing.assert_allclose(net.gW[j], layer.weight.grad.numpy().T, rtol=1e-4, atol=1e-6)
        np.testing.assert_allclose(net.gb[j], layer.bias.grad.numpy(), rtol=1e-4, atol=1e-6)
    np.testing.assert_allclose(net(X), out.detach().numpy(), rtol=1e-5, atol=1e-6)


@pytest.mark.rl
def test_numpy_adam_matches_torch():
    import torch
    rng = np.random.default_rng(1)
    p = rng.standard_normal(50).astype(np.float32)
    tp = torch.nn.Parameter(torch.from_numpy(p.copy()))
    opt_t = torch.optim.Adam([tp], lr=1e-2)
    opt_n = Adam(p.size, lr=1e-2)
    for _ in range(20):
        g = rng.standard_normal(50).astype(np.float32)
        tp.grad = torch.from_numpy(g.copy())
        opt_t.step()
        opt_n.step(p, g)
    np.testing.assert_allclose(p, tp.detach().numpy(), rtol=1e-5, atol=1e-6)


def test_model_based_plan_is_the_checkers_optimum_once_known(small):
    m, phi, dra = small
    env = ProductEnv(m, dra)
    # exact counts proportional to the true probabilities
    counts = np.zeros((env.n, env.num_actions, env.n), np.int64)
    for s in range(env.n):
        for a in env.enabled(s):
            c = int(env.choice_table[s, a])
            succ, pr = m.successors(c)
            counts[s, a, succ] = np.round(pr * 1000).astype(int)
    ev = Evaluator(env, phi)
    for objective in ("ltl", "accept"):
        table = model_based.plan(env, counts, env.letters, None, objective)
        t = np.where(table >= 0, table, 0)
        assert ev.evaluate(t).prob == pytest.approx(check(m, phi, dra=dra).value)


def test_model_based_accept_objective_on_paper_task(grid10):
    """Pmax(phi) = 0 on the paper's task; the 'accept' plan on the exact model still
    reaches an accepting automaton state within the horizon as often as possible."""
    phi, dra = translate_formula("F(A & F(B & F T)) & G F A & G F B & G !C")
    env = ProductEnv(grid10, dra)
    counts = np.zeros((env.n, env.num_actions, env.n), np.int64)
    for s in range(env.n):
        for a in env.enabled(s):
            succ, pr = grid10.successors(int(env.choice_table[s, a]))
            counts[s, a, succ] = np.round(pr * 1000).astype(int)
    t = model_based.plan(env, counts, env.letters, None, "accept")  # gamma = 0.99
    e = Evaluator(env, phi).evaluate(np.where(t >= 0, t, 0))
    # discounting trades a little probability for speed: 0.958 against 0.993
    assert 0.95 * e.bounded_opt <= e.bounded <= e.bounded_opt + 1e-12
    assert e.ret > 0


@pytest.mark.rl
def test_diql_with_sensor_radius_smoke(grid10):
    from pmc_kit.rl import diql
    phi, dra = translate_formula("F(A & F T)")
    env = ProductEnv(grid10, dra)
    res = diql.train(env, diql.Args(total_steps=300, learning_starts=50, radius=4, seed=0,
                                    expert_mode="paper", backend="torch"))
    assert res.extra["init_steps"] > 0 and res.steps == 300
    assert res.final is None  # no evaluator given


def test_import_is_lazy():
    import subprocess
    import sys
    code = "import sys, pmc_kit.rl; assert 'torch' not in sys.modules; pmc_kit.rl.ProductEnv"
    subprocess.run([sys.executable, "-c", code], check=True)
