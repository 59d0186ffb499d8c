"""Policy verification and scheduler files."""

import json

import numpy as np
import pytest

from pmc_kit.checker.ltl_check import check
from pmc_kit.checker.policy import (FiniteMemoryPolicy, read_policy, verify_policy,
                                    write_scheduler)
from pmc_kit.errors import ModelError
from pmc_kit.explicit import SparseMDP


@pytest.fixture
def mdp():
    # 0 -safe-> 1 (goal) w.p. 0.5, else 2 (trap); 0 -risky-> 1 w.p. 0.9, else 3 (bad, then trap)
    return SparseMDP.from_dict({
        0: {"safe": {1: 0.5, 2: 0.5}, "risky": {1: 0.9, 3: 0.1}},
        1: {"stay": {1: 1.0}},
        2: {"stay": {2: 1.0}},
        3: {"stay": {2: 1.0}},
    }, labels={"goal": [1], "bad": [3]})


def test_memoryless_forms_agree(mdp):
    for pol in (["risky", "stay", "stay", "stay"], {0: "risky", 1: "stay", 2: "stay", 3: "stay"},
                lambda s, q: "risky" if s == 0 else "stay", np.array([1, 2, 3, 4])):
        r = verify_policy(mdp, "F goal", pol)
        assert r.value == pytest.approx(0.9)
        assert r.optimum == pytest.approx(0.9)
        assert r.ratio == pytest.approx(1.0)


def test_summary_line(mdp):
    r = verify_policy(mdp, "F goal & G !bad", ["safe", "stay", "stay", "stay"])
    assert r.value == pytest.approx(0.5) and r.optimum == pytest.approx(0.9)
    r = verify_policy(mdp, "F goal", ["safe", "stay", "stay", "stay"])
    assert r.summary() == "policy 0.5000, Pmax 0.9000, 55.6%"


def test_bounded_and_reward(mdp):
    r = verify_policy(mdp, "F goal", ["risky", "stay", "stay", "stay"], horizon=1,
                      reward=[1.0, 1.0, 1.0, 1.0])
    assert r.bounded == pytest.approx(0.9)
    assert r.expected_reward == np.inf   # the goal is missed w.p. 0.1
    r = verify_policy(mdp, "F goal", ["risky", "stay", "stay", "stay"], horizon=0)
    assert r.bounded == pytest.approx(0.0)


def test_bad_policies_get_clear_errors(mdp):
    with pytest.raises(ModelError, match=r"picks action 'fly' in state 0, which has the actions 'safe', 'risky'"):
        verify_policy(mdp, "F goal", ["fly", "stay", "stay", "stay"])
    with pytest.raises(ModelError, match="one action per model state"):
        verify_policy(mdp, "F goal", ["safe"])
    with pytest.raises(ModelError, match="no action for the reachable state 1"):
        verify_policy(mdp, "F goal", {0: "safe"})
    with pytest.raises(ModelError, match="picks choice 0 in state 1"):
        verify_policy(mdp, "F goal", np.array([1, 0, 3, 4]))


@pytest.mark.parametrize("suffix", [".json", ".csv"])
def test_scheduler_file_round_trip(mdp, tmp_path, suffix):
    r = check(mdp, "F goal & G !bad")
    path = tmp_path / f"sched{suffix}"
    write_scheduler(str(path), r.product, r.scheduler, formula="F goal & G !bad")
    pol = read_policy(str(path), mdp)
    assert isinstance(pol, FiniteMemoryPolicy)
    v = verify_policy(mdp, "F goal & G !bad", pol)
    assert v.value == pytest.approx(r.value) == pytest.approx(0.9)
    assert not list(tmp_path.glob(".*tmp"))   # written atomically


def test_policy_file_for_another_model_is_rejected(mdp, tmp_path):
    r = check(mdp, "F goal")
    path = tmp_path / "s.json"
    write_scheduler(str(path), r.product, r.scheduler)
    other = SparseMDP.from_dict({0: {"a": {0: 1.0}}}, labels={"goal": [0]})
    with pytest.raises(ModelError, match="made for a model with 4 states"):
        read_policy(str(path), other)
    path.write_text("{not json", encoding="utf-8")
    with pytest.raises(ModelError, match="not valid JSON"):
        read_policy(str(path), mdp)
    path.write_text(json.dumps({"format": "something"}), encoding="utf-8")
    with pytest.raises(ModelError, match="not a pmc_kit scheduler"):
        read_policy(str(path), mdp)


def test_direction_follows_the_policy_query(mdp):
    r = check(mdp, "F goal", maximize=False)
    pol = FiniteMemoryPolicy(r.model_scheduler(), automaton=r.product.dra, query="Pmin")
    v = verify_policy(mdp, "F goal", pol)
    assert v.query == "Pmin" and v.optimum == pytest.approx(0.5)
    assert v.value == pytest.approx(0.5) and v.how == "composed"
    assert v.summary() == "policy 0.5000, Pmin 0.5000"
    v = verify_policy(mdp, "F goal", pol, maximize=True)
    assert v.query == "Pmax" and v.optimum == pytest.approx(0.9)
    assert v.summary() == "policy 0.5000, Pmax 0.9000, 55.6%"


def test_dtmc_has_one_probability():
    m = SparseMDP.from_dict({0: {1: 0.25, 2: 0.75}, 1: {1: 1.0}, 2: {2: 1.0}},
                            labels={"goal": [1]}, kind="dtmc")
    v = verify_policy(m, "F goal", [0, 1, 2])
    assert v.query == "P" and v.value == pytest.approx(0.25) == v.optimum
    assert v.summary() == "policy 0.2500, P 0.2500, 100.0%"


def test_pairs_refer_to_the_formulas_automaton_unless_dra_is_given(mdp):
    from pmc_kit.automata import translate
    d = translate("F goal")
    q0 = int(d.delta[d.init, 0])            # state 0 is not a goal
    table = {(0, q0): "risky"}
    table.update({(s, q): "stay" for s in (1, 2, 3) for q in range(d.num_states)})
    assert verify_policy(mdp, "F goal", table).value == pytest.approx(0.9)
    # the same table read with the automaton of "F bad": its states mean something else
    other = translate("F bad & F goal")
    v = verify_policy(mdp, "F goal", {(s, q): "risky" if s == 0 else "stay"
                                      for s in range(4) for q in range(other.num_states)},
                      dra=other)
    assert v.how == "composed" and v.value == pytest.approx(0.9)


def test_python_policies_get_clear_errors(mdp):
    from pmc_kit.errors import PolicyError
    with pytest.raises(PolicyError, match="keys must all be"):
        verify_policy(mdp, "F goal", {(0, 0): "safe", 1: "stay"})
    with pytest.raises(PolicyError, match="memory state 7 .* but its memory automaton has"):
        verify_policy(mdp, "F goal", {(0, 7): "safe"})
    with pytest.raises(PolicyError, match="state index 9, out of range"):
        verify_policy(mdp, "F goal", {9: "safe"})
    with pytest.raises(PolicyError, match="picks action 'fly' in state 0"):
        verify_policy(mdp, "F goal", lambda s, q: "fly")
    with pytest.raises(PolicyError, match="cannot be a string"):
        verify_policy(mdp, "F goal", "safe")


def test_only_the_pairs_the_policy_reaches_need_actions(mdp, tmp_path):
    # state 3 is reachable with "risky" only: a "safe" policy need not cover it
    v = verify_policy(mdp, "F goal", {0: "safe", 1: "stay", 2: "stay"})
    assert v.value == pytest.approx(0.5)
    with pytest.raises(ModelError, match="no action for the reachable state 3"):
        verify_policy(mdp, "F goal", {0: "risky", 1: "stay", 2: "stay"})
    assert verify_policy(mdp, "F goal", ["safe", "stay", "stay", None]).value == pytest.approx(0.5)
    r = check(mdp, "F goal", maximize=False)      # "safe"
    path = tmp_path / "part.json"
    write_scheduler(str(path), r.product, r.scheduler, formula="F goal", query="Pmin")
    doc = json.loads(path.read_text())
    doc["rows"] = [row for row in doc["rows"] if row["index"] != 3]
    path.write_text(json.dumps(doc))
    v = verify_policy(mdp, "F goal", read_policy(str(path), mdp))
    assert v.value == pytest.approx(0.5) and v.query == "Pmin"


@pytest.mark.parametrize("module", ["pmc_kit.checker.policy", "pmc_kit.checker.compose",
                                    "pmc_kit.checker.memory"])
def test_examples_in_the_docstrings_run(module):
    import doctest
    import importlib
    res = doctest.testmod(importlib.import_module(module), optionflags=doctest.ELLIPSIS)
    assert res.attempted > 0 and res.failed == 0
