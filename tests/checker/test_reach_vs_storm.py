"""Cross-check Pmax/Pmin (and rewards) against Storm on random MDPs and DTMCs.

stormpy runs in a subprocess with a timeout (it can crash); the tests are
skipped when stormpy is not installed.
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

from _checker_models import random_model
from _storm import StormCrash, run_storm, to_storm_files
from pmc_kit.checker.reach import expected_reward, pmax, pmin, reach_prob

pytestmark = pytest.mark.storm

N_MDP = 300
N_DTMC = 100
N_LARGE = 20  # MDPs with 100..400 states (exercise the vectorised rounds)
TOL = 1e-6

MDP_PROPS = ['Pmax=? [F "target"]', 'Pmin=? [F "target"]',
             'Pmax=? ["stay" U "target"]', 'Pmin=? ["stay" U "target"]',
             'Rmin=? [F "target"]', 'Rmax=? [F "target"]']
DTMC_PROPS = ['P=? [F "target"]', 'P=? ["stay" U "target"]', 'R=? [F "target"]']


def _models():
    rng = np.random.default_rng(2024)
    out = []
    for i in range(N_MDP + N_DTMC + N_LARGE):
        dtmc = N_MDP <= i < N_MDP + N_DTMC
        n = int(rng.integers(1, 31)) if i < N_MDP + N_DTMC else int(rng.integers(100, 401))
        m, _ = random_model(rng, n, dtmc=dtmc, max_actions=int(rng.integers(1, 5)),
                            max_succ=int(rng.integers(1, 5)),
                            p_absorb=float(rng.choice([0.15, 0.3, 0.4])),
                            p_target=float(rng.choice([0.08, 0.15, 0.25])))
        rew = rng.integers(0, 5, size=n).astype(float)
        out.append((m, rew, dtmc))
    return out


@pytest.fixture(scope="module")
def storm_results(tmp_path_factory):
    d = str(tmp_path_factory.mktemp("storm"))
    models = _models()
    jobs = []
    for i, (m, rew, dtmc) in enumerate(models):
        job = to_storm_files(m, os.path.join(d, f"m{i}"), state_reward=rew)
        job["props"] = DTMC_PROPS if dtmc else MDP_PROPS
        jobs.append(job)
    try:
        res = run_storm(jobs, timeout=240)
    except StormCrash as e:  # crash or timeout of the external tool, not of pmc_kit
        pytest.skip(f"stormpy run failed: {e}")
    return models, res


def _close(ours, storm):
    ours, storm = np.asarray(ours), np.asarray(storm)
    inf_o, inf_s = np.isinf(ours), np.isinf(storm)
    assert np.array_equal(inf_o, inf_s), (ours, storm)
    fin = ~inf_o
    return np.all(np.abs(ours[fin] - storm[fin]) <= TOL * np.maximum(1, np.abs(storm[fin])))


@pytest.mark.parametrize("chunk", range(10))
def test_against_storm(storm_results, chunk):
    models, res = storm_results
    per = math.ceil(len(models) / 10)
    for i in range(chunk * per, min(len(models), (chunk + 1) * per)):
        m, rew, dtmc = models[i]
        T, Sy = m.labels["target"], m.labels["stay"]
        storm = res[i]
        if dtmc:
            for method in ("interval", "linear"):
                assert _close(reach_prob(m, T, method=method).values, storm[0]), (i, method)
                assert _close(reach_prob(m, T, Sy, method=method).values, storm[1]), (i, method)
            assert _close(expected_reward(m, T, state_reward=rew).values, storm[2]), i
            continue
        for method in ("interval", "optimistic", "policy"):
            assert _close(pmax(m, T, method=method).values, storm[0]), (i, "Pmax F", method)
            assert _close(pmin(m, T, method=method).values, storm[1]), (i, "Pmin F", method)
            assert _close(pmax(m, T, Sy, method=method).values, storm[2]), (i, "Pmax U", method)
            assert _close(pmin(m, T, Sy, method=method).values, storm[3]), (i, "Pmin U", method)
        assert _close(expected_reward(m, T, state_reward=rew).values, storm[4]), (i, "Rmin")
        assert _close(expected_reward(m, T, state_reward=rew, maximize=True).values,
                      storm[5]), (i, "Rmax")
