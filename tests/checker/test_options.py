"""SolverOptions: validated once, frozen, the one list of methods, and the same results
whether the settings come as options or as keyword arguments."""

from __future__ import annotations

import dataclasses
import pickle

import numpy as np
import pytest

from pmc_kit._typing import DEFAULT_METHOD, METHODS
from pmc_kit.checker.ltl_check import check
from pmc_kit.checker.options import SOUND_METHODS, SolverOptions, solver_options
from pmc_kit.checker.reach import pmax, pmin, reach_prob
from pmc_kit.checker.structure import ModelStructure, structure
from pmc_kit.errors import OptionError
from pmc_kit.explicit import SparseMDP


def _model() -> SparseMDP:
    return SparseMDP.from_dict({
        0: {"a": {0: 0.5, 1: 0.25, 2: 0.25}, "b": {1: 0.5, 3: 0.5}},
        1: {"a": {0: 0.5, 2: 0.5}, "c": {1: 1.0}},
        2: {"a": {2: 1.0}},
        3: {"a": {3: 1.0}},
    }, labels={"goal": [2], "bad": [3]})


@pytest.mark.parametrize("bad, match", [
    ({"method": "simplex"}, "unknown method 'simplex'"),
    ({"precision": 0.0}, "precision must be positive"),
    ({"precision": -1e-3}, "precision must be positive"),
    ({"max_iterations": -1}, "max_iterations must be a non-negative integer"),
    ({"max_iterations": 1.5}, "max_iterations must be a non-negative integer"),
    ({"krylov_max_solves": True}, "krylov_max_solves must be a non-negative integer"),
    ({"max_levels": 0}, "max_levels must be a positive integer"),
    ({"policy_max_rounds": 0}, "policy_max_rounds must be a positive integer"),
    ({"initial_policy": "greedy"}, "unknown initial_policy 'greedy'"),
])
def test_invalid_options_are_rejected_on_construction(bad, match):
    with pytest.raises(OptionError, match=match):
        SolverOptions(**bad)
    # also through the keyword arguments of the solvers (a ValueError, as before)
    if "method" in bad or "precision" in bad:
        with pytest.raises(ValueError, match=match):
            pmax(_model(), "goal", **bad)


def test_options_are_frozen_and_replace_validates():
    o = SolverOptions()
    with pytest.raises(dataclasses.FrozenInstanceError):
        o.method = "interval"
    assert o.replace(method="interval").method == "interval" and o.method == DEFAULT_METHOD
    with pytest.raises(OptionError):
        o.replace(precision=0.0)
    assert solver_options(o) is o
    assert solver_options(o, method=None, precision=None) is o
    assert solver_options(None, precision=1e-6) == SolverOptions(precision=1e-6)
    with pytest.raises(TypeError, match="unknown solver setting"):
        solver_options(o, tolerance=1.0)


def test_one_list_of_methods():
    from pmc_kit.checker import ltl_check
    from pmc_kit.cli import main
    assert METHODS == ("topological", "optimistic", "interval", "policy")
    assert SOUND_METHODS == METHODS[:3] and ltl_check.METHODS is METHODS
    import click
    command = main.get_command(click.Context(main), "check")
    opt = next(p for p in command.params if p.name == "method")
    assert tuple(opt.type.choices) == METHODS and opt.default == DEFAULT_METHOD
    assert SolverOptions().method == DEFAULT_METHOD
    # reach_prob and check share the default method
    assert pmax(_model(), "goal").method == DEFAULT_METHOD == check(_model(), "F goal").method


@pytest.mark.parametrize("method", ["topological", "optimistic", "interval", "policy"])
def test_keywords_and_options_give_the_same_results(method):
    m = _model()
    for f in (pmax, pmin):
        a = f(m, "goal", None, method=method, precision=1e-8)
        b = f(m, "goal", None, options=SolverOptions(method=method, precision=1e-8))
        assert np.array_equal(a.values, b.values) and np.array_equal(a.lower, b.lower)
        assert np.array_equal(a.scheduler, b.scheduler) and a.method == b.method
    c1 = check(m, "F goal & G !bad", method=method, precision=1e-8)
    c2 = check(m, "F goal & G !bad", options=SolverOptions(method=method, precision=1e-8))
    assert c1.value == c2.value and c1.bound == c2.bound and c1.method == c2.method
    # keyword arguments override single fields of the options
    c3 = check(m, "F goal & G !bad", method=method, options=SolverOptions(precision=1e-8))
    assert c3.value == c1.value


def test_check_rejects_the_dtmc_only_method_on_check():
    with pytest.raises(ValueError, match="expected one of"):
        check(_model(), "F goal", method="linear")
    with pytest.raises(ValueError, match="needs a DTMC"):
        reach_prob(_model(), "goal", method="linear")


def test_structure_is_cached_on_the_model_and_not_pickled():
    m = _model()
    S = structure(m)
    assert structure(m) is S and isinstance(S, ModelStructure)
    assert S.num_states == m.num_states and S.num_choices == m.num_choices
    assert np.array_equal(S.row_group_start, m.row_group_start)
    m2 = pickle.loads(pickle.dumps(m))
    assert m2.cache == {} and structure(m2) is not S
    assert np.array_equal(structure(m2).reverse_start, S.reverse_start)
    goal = np.zeros(m.num_states, bool)
    goal[0] = True
    r = dataclasses.replace(m, labels={"goal": goal})  # a new model: a new cache
    assert structure(r) is not S
    # objects without a cache get a fresh structure each time
    plain = type("M", (), {k: getattr(m, k) for k in ("row_group_start", "row_start", "col",
                                                      "prob")})()
    assert structure(plain) is not structure(plain)
    assert np.array_equal(structure(plain).graph_col, S.graph_col)
