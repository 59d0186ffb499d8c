"""DIQL's PMC: initialisation on sensed labels, and the expert against the PMC's plan."""

import numpy as np
import pytest

from pmc_kit.planning import PMCExpert, build_rpa, synthesize
from pmc_kit.explicit.ts import TransitionSystem
from pmc_kit.rl.common import translate_formula
from pmc_kit.rl.env import ProductEnv
from pmc_kit.rl.sensing import Sensor

pytestmark = pytest.mark.rl  # pmc_initialise lives in the DIQL agent, which needs torch


def pmc_initialise(*args, **kw):
    from pmc_kit.rl.diql import pmc_initialise as initialise
    return initialise(*args, **kw)


@pytest.mark.parametrize("formula", ["F(A & F T)", "F(B & F(A & F T))"])
def test_expert_action_is_first_step_of_pmc_plan(grid10, formula):
    phi, dra = translate_formula(formula)
    env = ProductEnv(grid10, dra)
    sensor = Sensor(grid10, dra.aps, p1=1.0, rng=np.random.default_rng(0))
    ts = TransitionSystem.from_mdp(grid10, support="intended")
    s0 = int(grid10.initial[0])
    run, rounds, walked = pmc_initialise(ts, dra, sensor, s0)
    assert rounds == 1 and walked == 0 and sensor.errors() == 0
    expert = PMCExpert(ts.with_labels(sensor.estimated_labels()), dra, run.rabin_sequence())
    _, info = env.reset(seed=0)
    assert expert.action(info["s"], info["q"]) == run.first_action()
    # along the whole prefix, the expert's instruction is the plan's next action, and the
    # plan's automaton states are the env's (the env reads the same, true, labels)
    regions, _ = run.regions()
    for k, (p, u) in enumerate(zip(run.prefix, run.prefix_actions)):
        s, q = int(run.rpa.region[p]), int(run.rpa.q[p])
        assert s == regions[k]
        assert expert.action(s, q) == u
    assert env.action_names[list(env.action_names).index(ts.input_names[u])] == ts.input_names[u]


def test_initialisation_resenses_until_a_run_exists(grid10):
    """With a poor sensor, early L_H may lack a label the task needs; the loop senses
    again until T x R has an accepting run, and the run is then valid for L_H."""
    phi, dra = translate_formula("F(A & F(B & F T))")
    ts = TransitionSystem.from_mdp(grid10, support="intended")
    rounds_seen = []
    for seed in range(30):
        sensor = Sensor(grid10, dra.aps, p1=0.55, rng=np.random.default_rng(seed))
        run, rounds, _ = pmc_initialise(ts, dra, sensor, int(grid10.initial[0]))
        rounds_seen.append(rounds)
        labels = sensor.estimated_labels()
        assert synthesize(build_rpa(ts.with_labels(labels), dra)).cost == pytest.approx(run.cost)
    assert max(rounds_seen) > 1  # some seeds needed several rounds


def test_radius_initialisation_walks(grid10):
    phi, dra = translate_formula("F(A & F T)")
    ts = TransitionSystem.from_mdp(grid10, support="intended")
    env = ProductEnv(grid10, dra)
    _, info = env.reset(seed=0)
    rng = np.random.default_rng(0)
    state = {"s": info["s"]}

    def walk():
        _, _, te, tr, inf = env.step(int(rng.integers(env.num_actions)))
        if te or tr:
            _, inf = env.reset()
        state["s"] = inf["s"]
        return inf["s"]

    sensor = Sensor(grid10, dra.aps, p1=1.0, rng=np.random.default_rng(1), radius=2)
    run, rounds, walked = pmc_initialise(ts, dra, sensor, state["s"], walk=walk)
    assert walked > 0
    assert sensor.estimated_labels()["A"].any() and sensor.estimated_labels()["T"].any()
