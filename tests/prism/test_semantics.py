"""Semantics of the PRISM build on small programs, checked by hand and against Storm."""

from __future__ import annotations

import numpy as np
import pytest

from pmc_kit.errors import LimitExceeded, ModelError, PrismSyntaxError
from pmc_kit.prism import (ExploreOptions, build, build_model, info_dict, load_prism, parse_constants,
                           parse_prism)
from _storm import storm_info

FEATURES = {
    "zero_probability_update": """
dtmc
module m
  x : [0..3] init 0;
  [] x=0 -> 0:(x'=3) + 1:(x'=1);
  [] x=1 -> 0.0:(x'=7) + 1:(x'=2);
  [] x>=2 -> true;
endmodule
""",
    "dtmc_with_nondeterminism": """
dtmc
module m
  x : [0..3] init 0;
  [] x=0 -> 0.5:(x'=1) + 0.5:(x'=2);
  [] x=0 -> (x'=1);
  [] x=0 -> (x'=3);
  [] x>0 -> true;
endmodule
""",
    "sync_products": """
mdp
module a
  x : [0..2] init 0;
  [s] x=0 -> 0.5:(x'=1) + 0.5:(x'=2);
  [s] x=0 -> (x'=2);
  [t] x>0 -> (x'=0);
  [] x=2 -> (x'=1);
endmodule
module b
  y : [0..2] init 0;
  [s] y<2 -> 0.3:(y'=y+1) + 0.7:true;
  [s] y=0 -> (y'=2);
  [u] true -> (y'=0);
endmodule
module c
  z : bool init false;
  [s] !z -> (z'=true);
  [t] z -> (z'=false);
  [s] z -> true;
endmodule
""",
    "sync_blocked_when_a_module_has_no_enabled_command": """
mdp
module a
  x : [0..2] init 0;
  [go] x<2 -> (x'=x+1);
endmodule
module b
  y : [0..1] init 0;
  [go] y=0 -> (y'=1);
  [] y=1 -> (y'=0);
endmodule
""",
    "renamed_actions_and_formulas": """
mdp
const int N = 3;
formula near = x>=N-1;
module a
  x : [0..N] init 0;
  [inc] !near -> (x'=x+1);
  [inc] near -> (x'=N);
  [reset] x=N -> (x'=0);
endmodule
module b = a [x=y, inc=inc2, reset=reset] endmodule
""",
    "several_initial_states": """
dtmc
module m
  x : [0..4];
  b : bool;
  [] x<4 -> 0.5:(x'=x+1) + 0.5:(b'=!b);
  [] x=4 -> true;
endmodule
init x<2 & !b | x=3 endinit
label "even" = mod(x, 2)=0;
""",
    "old_keywords_and_global": """
nondeterministic
global g : [0..3] init 1;
module m
  [] g<3 -> (g'=g+1);
  [] g>0 -> 1/3:(g'=g-1) + 2/3:true;
endmodule
module n
  k : [0..1] init 0;
  [] k=0 & g=3 -> (k'=1)&(g'=0);
endmodule
""",
    "expressions": """
dtmc
const double p = 0.25;
const double q = 1 - p;
const K = 3;
const int M = 4;
const bool flag = true;
module m
  x : [-2..M] init -2;
  y : [0..20] init 0;
  [] x<M & (flag => x<10) -> p:(x'=x+1)&(y'=min(20, max(y, pow(2, x+2)))) + q:(x'=max(-2, x-1));
  [] x=M <=> true -> (y'=x>0 ? floor(y/3) : ceil(y/2));
endmodule
label "mid" = x != 0 & (x+y)/2 >= 1.5;
label "old_func" = func(mod, y, 3) = 1 | func(max, x, y) > 5;
""",
    "no_keyword_is_mdp": """
module m
  x : [0..1] init 0;
  [a] x=0 -> (x'=1);
  [b] x=0 -> true;
  [a] x=1 -> (x'=0);
endmodule
""",
    "deadlocks": """
dtmc
module m
  x : [0..5] init 0;
  [] x<3 -> 0.5:(x'=x+1) + 0.5:(x'=x+2);
endmodule
""",
}


def _write(tmp_path, name):
    """The model as Storm reads it: Storm needs a model type keyword, knows
    neither 'nondeterministic' nor func(max, ...), and reads <=> differently."""
    text = FEATURES[name].replace("nondeterministic", "mdp").replace("func(max, x, y)", "max(x, y)")
    text = text.replace("x=M <=> true", "(x=M) = true")  # Storm has no <=>
    if name == "no_keyword_is_mdp":
        text = "mdp\n" + text
    f = tmp_path / f"{name}.prism"
    f.write_text(text)
    return f


@pytest.mark.storm
@pytest.mark.parametrize("name", sorted(FEATURES))
def test_feature_models_match_storm(tmp_path, name):
    f = _write(tmp_path, name)
    st = storm_info(f)
    info = info_dict(load_prism(f))
    assert (info["states"], info["choices"], info["transitions"]) == \
        (st["states"], st["choices"], st["transitions"])
    assert info["labels"] == st["labels"]
    assert len(info["initial"]) == st["initial"]


def model(name, **kw):
    return build_model(parse_prism(FEATURES[name]), **kw)


def by_name(m):
    return {m.state_name(s): s for s in range(m.num_states)}


def dist(m, a):
    succ, prob = m.successors(a)
    return {m.state_name(int(t)): round(float(p), 12) for t, p in zip(succ, prob)}


def test_zero_probability_updates_are_dropped():
    m = model("zero_probability_update")
    assert m.num_states == 3
    assert sorted(by_name(m)) == ["(x=0)", "(x=1)", "(x=2)"]


def test_dtmc_nondeterminism_is_uniform():
    m = model("dtmc_with_nondeterminism")
    assert m.kind == "dtmc" and m.num_choices == m.num_states
    s0 = int(m.initial[0])
    assert dist(m, s0) == {"(x=1)": round(0.5 / 3 + 1 / 3, 12), "(x=2)": round(0.5 / 3, 12),
                           "(x=3)": round(1 / 3, 12)}


def test_synchronisation_is_a_product():
    m = model("sync_products")
    s0 = int(m.initial[0])
    assert m.state_name(s0) == "(x=0, y=0, z=0)"
    acts = [m.action_names[m.choice_action[a]] for a in m.choices(s0)]
    # [u] alone (b only); [s]: 2 commands of a x 2 of b x 1 of c = 4 combinations
    assert acts.count("s") == 4 and acts.count("u") == 1 and "t" not in acts
    ds = [dist(m, a) for a in m.choices(s0) if m.action_names[m.choice_action[a]] == "s"]
    assert {"(x=1, y=1, z=1)": 0.15, "(x=1, y=0, z=1)": 0.35,
            "(x=2, y=1, z=1)": 0.15, "(x=2, y=0, z=1)": 0.35} in ds
    assert {"(x=2, y=2, z=1)": 1.0} in ds
    m.check()


def test_blocked_synchronisation():
    m = model("sync_blocked_when_a_module_has_no_enabled_command")
    names = by_name(m)
    s = names["(x=1, y=1)"]
    assert [m.action_names[m.choice_action[a]] for a in m.choices(s)] == [""]


def test_renaming_renames_variables_actions_and_formula_bodies():
    m = model("renamed_actions_and_formulas")
    assert m.variables == ("x", "y")
    assert {"inc", "inc2", "reset"} <= set(m.action_names)
    names = by_name(m)
    assert len(names) == 16
    # y follows the formula 'near' renamed to y: from y=2 inc2 jumps to y=3
    s = names["(x=0, y=2)"]
    a = next(a for a in m.choices(s) if m.action_names[m.choice_action[a]] == "inc2")
    assert dist(m, a) == {"(x=0, y=3)": 1.0}
    # reset is shared, so both must be at N to reset
    s = names["(x=3, y=2)"]
    assert "reset" not in [m.action_names[m.choice_action[a]] for a in m.choices(s)]


def test_init_block_gives_several_initial_states():
    m = model("several_initial_states")
    init = sorted(m.state_name(int(s)) for s in m.initial)
    assert init == ["(x=0, b=0)", "(x=1, b=0)", "(x=3, b=0)", "(x=3, b=1)"]
    assert m.labels["init"].sum() == 4
    assert list(m.initial) == list(range(4))
    even = {m.state_name(s) for s in np.flatnonzero(m.labels["even"])}
    assert all(int(n.split("=")[1].split(",")[0]) % 2 == 0 for n in even)


def test_old_keyword_nondeterministic_and_no_keyword():
    assert model("old_keywords_and_global").kind == "mdp"
    assert model("no_keyword_is_mdp").kind == "mdp"
    assert parse_prism("probabilistic module m x:bool; [] true -> true; endmodule").model_type == "dtmc"


def test_deadlocks_fixed_and_reported():
    r = build(parse_prism(FEATURES["deadlocks"]))
    m = r.model
    assert r.deadlocks == 2
    dead = {m.state_name(s) for s in np.flatnonzero(m.labels["deadlock"])}
    assert dead == {"(x=3)", "(x=4)"}
    for s in np.flatnonzero(m.labels["deadlock"]):
        (a,) = m.choices(int(s))
        assert dist(m, a) == {m.state_name(int(s)): 1.0}
    with pytest.raises(ModelError, match="deadlock in state"):
        model("deadlocks", fix_deadlocks=False)


def test_expression_semantics():
    m = model("expressions")
    names = by_name(m)
    assert m.state_name(int(m.initial[0])) == "(x=-2, y=0)"
    s = names["(x=-2, y=0)"]
    (a,) = m.choices(s)
    # pow(2, 0) = 1; max(-2, -3) = -2 -> self loop with 0.75
    assert dist(m, a) == {"(x=-1, y=1)": 0.25, "(x=-2, y=0)": 0.75}
    mid = {m.state_name(s) for s in np.flatnonzero(m.labels["mid"])}
    for n in names:
        x, y = (int(t.split("=")[1]) for t in n.strip("()").split(", "))
        assert (n in mid) == (x != 0 and (x + y) / 2 >= 1.5)
        assert bool(m.labels["old_func"][names[n]]) == (y % 3 == 1 or max(x, y) > 5)


def test_state_order_is_deterministic_and_bfs():
    a = model("sync_products")
    b = model("sync_products")
    for f in ("row_group_start", "row_start", "col", "prob", "choice_action"):
        assert np.array_equal(getattr(a, f), getattr(b, f))
    # successors within a choice are sorted by index
    for c in range(a.num_choices):
        succ, _ = a.successors(c)
        assert np.all(np.diff(succ) > 0)
    # breadth first: every state but the initial ones is reached from an earlier state
    seen = set(a.initial.tolist())
    for s in range(a.num_states):
        assert s in seen
        for c in a.choices(s):
            seen.update(a.successors(c)[0].tolist())


def test_constants_given_as_strings_and_dicts():
    text = "dtmc const int N; const double p; const bool b;\nmodule m x : [0..N] init 0;\n" \
           "[] x<N & b -> p:(x'=x+1) + 1-p:true;\n[] x=N | !b -> true;\nendmodule\n"
    prog = parse_prism(text)
    assert prog.undefined_constants == ("N", "p", "b")
    m1 = build_model(prog, parse_constants("N=4, p=0.5,b=true"))
    m2 = build_model(prog, {"N": 4, "p": 0.5, "b": True})
    assert m1.num_states == m2.num_states == 5
    assert build_model(prog, {"N": 4, "p": 0.5, "b": False}).num_states == 1
    with pytest.raises(ModelError, match="undefined constant"):
        build_model(prog, {"N": 4})


def test_max_states_limit():
    text = "dtmc module m x : [0..100] init 0; [] x<100 -> (x'=x+1); [] x=100 -> true; endmodule"
    with pytest.raises(LimitExceeded):
        build_model(parse_prism(text), max_states=50)


def test_hash_table_path_matches_direct_table():
    prog = parse_prism(FEATURES["sync_products"])
    a = build_model(prog)
    b = build_model(prog, options=ExploreOptions(direct_table_max=0))
    for f in ("row_group_start", "row_start", "col", "prob", "choice_action"):
        assert np.array_equal(getattr(a, f), getattr(b, f))


def test_hash_table_many_keys():
    from pmc_kit._hashing import HashTable
    rng = np.random.default_rng(1)
    t = HashTable(capacity_bits=4)
    seen = {}
    for _ in range(20):
        keys = np.unique(rng.integers(0, 1 << 40, size=3000))
        idx, new = t.get_or_add(keys)
        for k, i, n in zip(keys.tolist(), idx.tolist(), new.tolist()):
            assert n == (k not in seen)
            if n:
                seen[k] = i
            assert seen[k] == i
    assert t.count == len(seen) and sorted(seen.values()) == list(range(len(seen)))


def test_large_sparse_code_space_uses_hash_table():
    # 3 variables with huge ranges: the product (2^60) is far beyond a direct table
    text = """dtmc
module m
  a : [0..1048575] init 0;
  b : [0..1048575] init 0;
  c : [0..1048575] init 0;
  [] a<100 & b<100000 -> 0.5:(a'=a+1)&(c'=mod((a+1)*7919+b, 1048576))
                       + 0.5:(b'=b+1000)&(c'=mod(a*7919+b+1000, 1048576));
  [] a=100 | b>=100000 -> true;
endmodule
"""
    m = build_model(parse_prism(text))
    m.check()
    assert m.num_states == 101 * 101 - 1
    codes = m.valuations @ np.array([1 << 40, 1 << 20, 1])
    assert len(np.unique(codes)) == m.num_states


def test_reward_structures():
    from pmc_kit.prism import build_rewards
    root = __import__("pathlib").Path(__file__).resolve().parents[2]
    text = (root / "models" / "die.prism").read_text() + """
rewards "mixed"
  s=7 : d;
  s=7 & d=6 : 0.5;
  [] s=0 : 10;
endrewards
rewards
  true : 1;
endrewards
"""
    prog = parse_prism(text)
    m = build_model(prog)
    r = build_rewards(prog, m)
    assert sorted(r) == ["", "coin_flips", "mixed"]
    cs = m.choice_state
    s_of = m.valuations[:, 0]
    d_of = m.valuations[:, 1]
    assert np.array_equal(r["coin_flips"].choice, (s_of[cs] < 7).astype(float))
    assert not r["coin_flips"].state.any()
    assert np.array_equal(r["mixed"].state, np.where(s_of == 7, d_of + 0.5 * (d_of == 6), 0.0))
    assert np.array_equal(r["mixed"].choice, np.where(s_of[cs] == 0, 10.0, 0.0))
    assert np.array_equal(r[""].state, np.ones(m.num_states))


STRATEGY_MODELS = sorted(FEATURES)


@pytest.mark.parametrize("name", STRATEGY_MODELS)
def test_full_space_strategy_gives_the_same_model(name):
    prog = parse_prism(FEATURES[name])
    models = []
    for strategy in ("layered", "full"):
        models.append(build_model(prog, options=ExploreOptions(strategy=strategy)))
    a, b = models
    for f in ("row_group_start", "row_start", "col", "prob", "choice_action", "valuations", "initial"):
        assert np.array_equal(getattr(a, f), getattr(b, f)), f
    assert a.labels.keys() == b.labels.keys()
    for k in a.labels:
        assert np.array_equal(a.labels[k], b.labels[k])


def test_explore_options_refuse_an_unknown_strategy():
    from pmc_kit.errors import OptionError
    with pytest.raises(OptionError, match="strategy must be one of auto, layered, full"):
        ExploreOptions(strategy="fast")


def test_full_space_falls_back_for_errors_in_reachable_states():
    full = ExploreOptions(strategy="full")
    text = "dtmc\nmodule m\n  x : [0..3] init 0;\n  [] x<3 -> (x'=x+1);\n  [] x=3 -> (x'=x+1);\nendmodule\n"
    with pytest.raises(PrismSyntaxError, match="sets x to 4"):
        build_model(parse_prism(text), options=full)
    # an error only in an unreachable state is no error
    text = "dtmc\nmodule m\n  x : [0..3] init 0;\n  [] x<2 -> (x'=x+1);\n  [] x=2 -> true;\n" \
           "  [] x=3 -> (x'=x+1);\nendmodule\n"
    assert build_model(parse_prism(text), options=full).num_states == 3
    with pytest.raises(ModelError, match="deadlock"):
        build_model(parse_prism(FEATURES["deadlocks"]), fix_deadlocks=False, options=full)


def test_deep_model_switches_to_full_space_and_is_fast():
    import time
    text = ("dtmc\nconst int N;\nmodule walk\n  x : [0..N] init 0;\n"
            "  [] x<N -> 0.5:(x'=x+1) + 0.5:(x'=max(0,x-1));\n  [] x=N -> true;\nendmodule\n")
    t = time.perf_counter()
    m = build_model(parse_prism(text), {"N": 50000})
    assert m.num_states == 50001 and m.num_transitions == 100001
    assert time.perf_counter() - t < 20
    assert [int(v) for v in m.valuations[:5, 0]] == [0, 1, 2, 3, 4]  # breadth first
