"""--const the PRISM way, through the command line: every command and path, the rules
(given twice, defined in the file, unknown, undefined but unused), and ranges."""

from __future__ import annotations

import json
from fractions import Fraction

import pytest
from click.testing import CliRunner

from pmc_kit.cli import main

# Pmax of reaching x=N in a walk that moves up with probability 1/2 per step:
# within k steps it is 2^-N if k >= N (else 0), and 1 eventually
WALK = """mdp
const int N;
const int seed;          // declared, used nowhere: it may stay undefined
module walk
  x : [0..N] init 0;
  [up] x<N -> 0.5:(x'=x+1) + 0.5:true;
  [] x=N -> true;
endmodule
label "done" = x=N;
rewards "steps"
  [up] true : 1;
endrewards
"""

# a DTMC chain of N steps with success probability p per step: P(F done) = 1 and
# P(F<=k done) = P(Binomial(k, p) >= N)
CHAIN = """dtmc
const int N;
const double p;
const int M = 4;
module chain
  x : [0..N] init 0;
  [] x<N -> p:(x'=x+1) + 1-p:true;
  [] x=N -> true;
endmodule
label "done" = x=N;
"""

PROPS = """// k bounds the steps; b is a threshold; spare is never used
const int k;
const double b = 0.5;
const int spare;
const int k2 = k + N;
"reach":   P=? [ F "done" ]
"within":  P=? [ F<=k "done" ]
"within2": P=? [ F<=k2 "done" ]
"likely":  P>=b [ F<=k "done" ]
"""


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def ok(*args) -> str:
    r = run(*args)
    assert r.exit_code == 0, r.output
    return r.output


def fails(*args) -> str:
    """The error line of a refused command (exit 2, no traceback)."""
    r = run(*args)
    assert r.exit_code == 2, r.output
    assert "Traceback" not in r.output
    assert r.exception is None or isinstance(r.exception, SystemExit)
    lines = r.output.strip().splitlines()
    assert lines[0].startswith("error: "), r.output
    return lines[0][len("error: "):]


@pytest.fixture
def files(tmp_path):
    walk, chain, props = tmp_path / "walk.pm", tmp_path / "chain.pm", tmp_path / "chain.props"
    walk.write_text(WALK, encoding="utf-8")
    chain.write_text(CHAIN, encoding="utf-8")
    props.write_text(PROPS, encoding="utf-8")
    return walk, chain, props


def binom_tail(k: int, n: int, p: Fraction) -> float:
    """P(Binomial(k, p) >= n), exactly."""
    from math import comb
    return float(sum(comb(k, i) * p ** i * (1 - p) ** (k - i) for i in range(n, k + 1)))


# ----------------------------------------------------------------- every path

def test_const_with_ltl_prism_property_and_props_file(files):
    walk, chain, props = files
    d = json.loads(ok("check", walk, 'F "done"', "--const", "N=3", "--json"))
    assert d["value"] == pytest.approx(1.0)
    d = json.loads(ok("check", walk, 'Pmax=? [ F "done" ]', "--const", "N=3", "--json"))
    assert d["value"] == pytest.approx(1.0)
    # a bound from a model constant given with --const
    d = json.loads(ok("check", walk, 'Pmax=? [ F<=N "done" ]', "--const", "N=3", "--json"))
    assert d["value"] == pytest.approx(1 / 8, abs=1e-12)
    d = json.loads(ok("check", chain, "--props", props, "--const", "N=2,p=0.5,k=4", "--json"))
    got = {r["name"]: r["result"] for r in d["properties"]}
    assert got["reach"] == pytest.approx(1.0)
    assert got["within"] == pytest.approx(binom_tail(4, 2, Fraction(1, 2)), abs=1e-12)
    assert got["within2"] == pytest.approx(binom_tail(6, 2, Fraction(1, 2)), abs=1e-12)
    assert got["likely"] is True      # 11/16 >= 0.5


def test_const_on_info_plan_verify_learn(files, tmp_path):
    walk, _, _ = files
    assert "states:      4" in ok("info", walk, "--const", "N=3")
    assert json.loads(ok("info", walk, "--const", "N=5", "--json"))["states"] == 6
    assert "cycle" in ok("plan", walk, 'F "done"', "--const", "N=3", "--support", "all")
    sched = tmp_path / "s.json"
    ok("check", walk, 'Pmax=? [ F "done" ]', "--const", "N=3", "--scheduler", sched)
    d = json.loads(ok("verify", walk, 'F "done"', sched, "--const", "N=3", "--reward", "steps",
                      "--json"))
    assert d["value"] == pytest.approx(1.0)
    assert d["expected_reward"] == pytest.approx(6.0)   # 3 steps of mean length 2
    out = ok("learn", walk, 'F "done"', "--const", "N=2", "--method", "qlearning", "--steps",
             "200", "--eval-every", "0", "--quiet")
    assert "P(phi)" in out


def test_model_constant_used_nowhere_may_stay_undefined(files):
    walk, _, _ = files   # seed is never given
    d = json.loads(ok("check", walk, 'F "done"', "--const", "N=2", "--json"))
    assert d["model"]["states"] == 3
    assert fails("check", walk, 'F "done"') == \
        f"{walk}: undefined constant N (give a value with --const N=...)"


def test_properties_file_asks_only_for_the_constants_its_properties_use(files, tmp_path):
    _, chain, _ = files
    p = tmp_path / "u.props"
    p.write_text('const int x; // unused\nconst int y = x + 1;\nP=? [ F "done" ]\n')
    d = json.loads(ok("check", chain, "--props", p, "--const", "N=2,p=0.5", "--json"))
    assert d["properties"][0]["value"] == pytest.approx(1.0)
    # a constant used through another constant, a formula or a label must be given
    for defs, use in [("const int k;\nconst int j = 2*k;\n", 'F<=j "done"'),
                      ("const int k;\nformula f = x>=k;\n", "F f"),
                      ('const int k;\nlabel "l" = x>=k;\n', 'F "l"')]:
        p.write_text(defs + f"P=? [ {use} ]\n")
        assert fails("check", chain, "--props", p, "--const", "N=2,p=0.5") == \
            f"{p}: undefined constant k, used by the properties (give a value with --const k=...)"
        ok("check", chain, "--props", p, "--const", "N=2,p=0.5,k=1")


# ----------------------------------------------------------------- the rules

def test_a_constant_given_twice(files):
    walk, chain, props = files
    msg = "--const: constant N is given twice (N=5 and N=6)"
    assert fails("info", walk, "--const", "N=5,N=6") == msg
    assert fails("check", walk, 'F "done"', "--const", "N=5,N=6") == msg
    assert fails("check", chain, "--props", props, "--const", "N=5,N=6") == msg


def test_a_constant_defined_in_the_file_cannot_be_given(files):
    walk, chain, props = files
    assert fails("info", chain, "--const", "N=2,p=0.5,M=5") == (
        f"{chain}, line 4: constant M is defined in the model (M = 4); only undefined "
        "constants can be given with --const")
    assert fails("check", chain, "--props", props, "--const", "N=2,p=0.5,k=1,b=0.7") == (
        f"{props}, line 3: constant b is defined in the properties file (b = 0.5); only "
        "undefined constants can be given with --const")
    assert fails("check", chain, 'P=? [ F "done" ]', "--const", "N=2,p=0.5,M=5").startswith(
        f"{chain}, line 4: constant M is defined in the model (M = 4)")


def test_an_unknown_constant_lists_the_undefined_ones(files):
    walk, chain, props = files
    assert fails("check", chain, "--props", props, "--const", "N=2,p=0.5,zz=1") == (
        f"--const: unknown constant zz (undefined constants: {chain}: N, p; {props}: k, spare)")
    assert fails("info", walk, "--const", "N=2,a=1,b=2") == (
        f"--const: unknown constants a, b (undefined constants: {walk}: N, seed)")
    # a property constant given to a command without properties is unknown
    assert fails("check", chain, 'F "done"', "--const", "N=2,p=0.5,k=3").startswith(
        "--const: unknown constant k")


def test_values_are_coerced_to_the_declared_types(files):
    walk, chain, _ = files
    assert fails("info", walk, "--const", "N=0.5") == f"{walk}: constant N is int, but was given 0.5"
    assert fails("info", walk, "--const", "N=true") == f"{walk}: constant N is int, but was given true"
    assert fails("info", chain, "--const", "N=2,p=x") == \
        f"{chain}: constant p: cannot read the value 'x'"
    # with a range the values are read before anything is built
    assert fails("info", chain, "--const", "N=1:2,p=x") == \
        "--const: constant p: cannot read the value 'x'"
    assert fails("info", walk, "--const", "N") == "--const: 'N' is not of the form NAME=VALUE"
    d = json.loads(ok("check", chain, 'P=? [ F<=2 "done" ]', "--const", "N=1,p=1", "--json"))
    assert d["value"] == pytest.approx(1.0)     # p=1 is the double 1.0


def test_cyclic_constants_are_located(tmp_path):
    m = tmp_path / "c.pm"
    m.write_text("dtmc\nconst int a = b + 1;\nconst int b = a;\nmodule m x : [0..1] init 0;\n"
                 "[] true -> true;\nendmodule\n")
    msg = fails("info", m)
    assert msg.startswith(f"{m}: line 2, column 11: constant 'a' is defined in terms of itself "
                          "(a -> b -> a)"), msg


# ----------------------------------------------------------------- ranges

def test_range_rows_equal_single_runs(files):
    walk, chain, props = files
    d = json.loads(ok("check", chain, 'P=? [ F<=3 "done" ]', "--const", "N=1:2,p=0.25:0.25:0.75",
                      "--json"))
    assert d["constants"] == ["N", "p"]
    assert [(r["constants"]["N"], r["constants"]["p"]) for r in d["rows"]] == [
        (1, 0.25), (1, 0.5), (1, 0.75), (2, 0.25), (2, 0.5), (2, 0.75)]
    for row in d["rows"]:
        n, p = row["constants"]["N"], row["constants"]["p"]
        single = json.loads(ok("check", chain, 'P=? [ F<=3 "done" ]', "--const", f"N={n},p={p}",
                               "--json"))
        assert (row["value"], row["model"], row["query"]) == \
            (single["value"], single["model"], single["query"])
        assert row["value"] == pytest.approx(binom_tail(3, n, Fraction(str(p))), abs=1e-12)
    # with --props: one row per combination of model and property constants
    d = json.loads(ok("check", chain, "--props", props, "--const", "p=0.5,N=1:2,k=0:2:4",
                      "--json"))
    assert [r["constants"] for r in d["rows"]] == [
        {"N": n, "p": 0.5, "k": k} for n in (1, 2) for k in (0, 2, 4)]   # declaration order
    for row in d["rows"]:
        c = row["constants"]
        single = json.loads(ok("check", chain, "--props", props, "--const",
                               f"N={c['N']},p={c['p']},k={c['k']}", "--json"))
        assert single["model"] == row["model"]
        for a, b in zip(row["properties"], single["properties"]):
            assert (a["name"], a["result"], a["value"]) == (b["name"], b["result"], b["value"])
        within = {r["name"]: r["value"] for r in row["properties"]}["within"]
        assert within == pytest.approx(binom_tail(c["k"], c["N"], Fraction(1, 2)), abs=1e-12)
    d = json.loads(ok("check", walk, 'F "done"', "--const", "N=1:3", "--json"))
    for row in d["rows"]:
        single = json.loads(ok("check", walk, 'F "done"', "--const", f"N={row['constants']['N']}",
                               "--json"))
        assert (row["value"], row["model"]) == (single["value"], single["model"])


def test_range_tables(files):
    walk, chain, props = files
    out = ok("check", chain, "--props", props, "--const", "N=1:2,p=0.5,k=1")
    lines = out.splitlines()
    assert lines[:3] == [f"model:       {chain}", f"properties:  {props}", '"reach": P=? [ F "done" ]']
    assert lines[3].split() == ["N", "p", "k", "P"]
    assert lines[4].split() == ["1", "0.5", "1", "1"]
    within = lines[lines.index('"within": P=? [ F<=k "done" ]') + 1:][:3]
    assert [r.split()[:4] for r in within[1:]] == [["1", "0.5", "1", "0.5"], ["2", "0.5", "1", "0"]]
    likely = lines[lines.index('"likely": P>=b [ F<=k "done" ]') + 1:][:3]
    assert likely[0].split() == ["N", "p", "k", "result"]
    assert likely[1].split()[3] == "true" and likely[2].split()[3] == "false"
    out = ok("info", walk, "--const", "N=2:2:6")
    rows = [r.split() for r in out.splitlines()[2:]]
    assert [r[:4] for r in rows] == [["2", "3", "3", "5"], ["4", "5", "5", "9"],
                                     ["6", "7", "7", "13"]]
    d = json.loads(ok("info", walk, "--const", "N=6:-2:2", "--json"))
    assert [(r["constants"]["N"], r["states"]) for r in d["rows"]] == [(6, 7), (4, 5), (2, 3)]


def test_property_constants_need_no_rebuild(files, monkeypatch):
    import pmc_kit.checker.sweep as S
    _, chain, props = files
    calls = []
    real = S.build
    monkeypatch.setattr(S, "build", lambda prog, c, **kw: calls.append(dict(c)) or real(prog, c, **kw))
    d = json.loads(ok("check", chain, "--props", props, "--const", "N=1:2,p=0.5,k=0:5", "--json"))
    assert len(d["rows"]) == 12
    assert calls == [{"N": 1, "p": 0.5}, {"N": 2, "p": 0.5}]


@pytest.mark.parametrize("spec,msg", [
    ("N=3:0:5", "--const: constant N: the range 3:0:5 has step 0"),
    ("N=5:2", "--const: constant N: the range 5:2 is empty (its end is below its start; count "
              "down with 5:-1:2)"),
    ("N=2:-1:5", "--const: constant N: the range 2:-1:5 never reaches its end (the step -1 "
                 "goes the wrong way)"),
    ("N=1:0.5:3", "--const: constant N is int, but the range 1:0.5:3 contains 0.5"),
    ("N=1:2:3:4", "--const: constant N: '1:2:3:4' is not a range start:end or start:step:end"),
    ("N=1:", "--const: constant N: '1:' is not a range start:end or start:step:end"),
])
def test_bad_ranges(files, spec, msg):
    walk, _, _ = files
    assert fails("info", walk, "--const", spec) == msg
    assert fails("check", walk, 'F "done"', "--const", spec) == msg


def test_double_ranges_are_exact_decimals(files):
    _, chain, _ = files
    d = json.loads(ok("info", chain, "--const", "N=1,p=0.1:0.1:0.5", "--json"))
    assert [r["constants"]["p"] for r in d["rows"]] == [0.1, 0.2, 0.3, 0.4, 0.5]


def test_commands_that_run_once_refuse_ranges(files, tmp_path):
    walk, _, _ = files
    sched = tmp_path / "s.json"
    ok("check", walk, 'F "done"', "--const", "N=2", "--scheduler", sched)
    tail = "needs one value per constant, not a range (ranges work with pmckit check and pmckit info)"
    assert fails("plan", walk, 'F "done"', "--const", "N=2:3") == f"--const N=2:3: pmckit plan {tail}"
    assert fails("verify", walk, 'F "done"', sched, "--const", "N=2:3") == \
        f"--const N=2:3: pmckit verify {tail}"
    assert fails("learn", walk, 'F "done"', "--const", "N=2:3") == \
        f"--const N=2:3: pmckit learn {tail}"
    assert fails("check", walk, 'F "done"', "--const", "N=2:3", "--scheduler", sched) == \
        f"--const N=2:3: --scheduler {tail}"
    assert fails("check", walk, 'Pmax=? [ F "done" ]', "--const", "N=2:3", "--scheduler",
                 sched) == f"--const N=2:3: --scheduler {tail}"
