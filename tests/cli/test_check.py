"""pmckit check / verify / info / plan on the shipped models."""

import json

import pytest
from click.testing import CliRunner

from pmc_kit.cli import main
from pmc_kit.ltl import holds, parse_ltl

PAPER_TASK = "F(A & F(B & F T)) & G F A & G F B & G !C"


def run(*args):
    r = CliRunner().invoke(main, list(args))
    return r


def test_check_text_and_json():
    r = run("check", "models/grid10.prism", "F(A & F T)")
    assert r.exit_code == 0, r.output
    assert "Pmax = 1" in r.output and "product:" in r.output
    r = run("check", "models/grid10.prism", "F(A & F T)", "--json")
    d = json.loads(r.output)
    assert d["value"] == pytest.approx(1.0)
    assert set(d) >= {"value", "bound", "model", "automaton", "product", "seconds"}
    assert set(d["seconds"]) >= {"build", "translate", "product", "mec", "solve", "total"}
    assert d["model"]["states"] == 100


def test_paper_task_has_probability_zero_under_the_papers_noise():
    d = json.loads(run("check", "models/grid10.prism", PAPER_TASK, "--json").output)
    assert d["value"] == 0.0


def test_unknown_label_is_a_clear_error():
    r = run("check", "models/grid10.prism", "F goal")
    assert r.exit_code == 2
    assert "unknown label 'goal'" in r.output and "'A'" in r.output
    assert "Traceback" not in r.output


def test_bad_formula_is_a_clear_error():
    r = run("check", "models/grid10.prism", "F(A &")
    assert r.exit_code == 2 and r.output.startswith("error: line 1, column 6")


def test_scheduler_then_verify(tmp_path):
    sched = tmp_path / "s.json"
    r = run("check", "models/grid10.prism", "F(A & F T)", "--scheduler", str(sched))
    assert r.exit_code == 0, r.output
    r = run("verify", "models/grid10.prism", "F(A & F T)", str(sched), "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.output)
    assert d["value"] == pytest.approx(d["optimum"]) and d["ratio"] == pytest.approx(1.0)


def test_verify_rejects_a_policy_for_another_model(tmp_path):
    sched = tmp_path / "s.json"
    assert run("check", "models/die.prism", "F six", "--scheduler",
               str(sched)).exit_code == 0
    r = run("verify", "models/grid10.prism", "F(A & F T)", str(sched))
    assert r.exit_code == 2 and "made for a model with" in r.output


def test_info_json():
    d = json.loads(run("info", "models/grid10.prism", "--json").output)
    assert d["type"] == "mdp" and d["states"] == 100 and d["labels"]["C"] == 5


def test_plan_json_satisfies_task():
    r = run("plan", "models/grid10.prism", PAPER_TASK, "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.output)
    assert set(d) == {"prefix", "cycle", "cost", "prefix_cost", "cycle_cost"}
    assert d["cost"] == pytest.approx(d["prefix_cost"] + d["cycle_cost"])
    labels = {"A": (2, 7), "B": (5, 2), "T": (8, 8)}
    C = {(i, i) for i in range(2, 7)}

    def letter(st):
        xy = (st["state"]["x"], st["state"]["y"])
        return frozenset([k for k, v in labels.items() if v == xy] + (["C"] if xy in C else []))

    pre = [letter(s) for s in d["prefix"]]
    cyc = [letter(s) for s in d["cycle"]]
    assert holds(parse_ltl(PAPER_TASK), pre, cyc)


def test_plan_dot(tmp_path):
    dot = tmp_path / "plan.dot"
    r = run("plan", "models/grid10.prism", "F(A & F T)", "--dot", str(dot))
    assert r.exit_code == 0 and dot.read_text().startswith("digraph plan {")


@pytest.mark.storm
def test_storm_cross_check():
    d = json.loads(run("check", "models/grid10.prism", "F(A & F T)", "--storm", "--json").output)
    st = d["storm"]
    assert st["error"] is None, st
    assert st["difference"] < 1e-6


def test_verify_with_reward_structure(tmp_path):
    sched = tmp_path / "s.json"
    assert run("check", "models/die.prism", "F done", "--scheduler", str(sched)).exit_code == 0
    r = run("verify", "models/die.prism", "F done", str(sched), "--reward", "coin_flips", "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.output)
    assert d["value"] == pytest.approx(1.0)
    assert d["expected_reward"] == pytest.approx(11 / 3)   # Knuth-Yao: 11/3 expected flips
    r = run("verify", "models/die.prism", "F done", str(sched), "--reward", "steps")
    assert r.exit_code == 2 and "no reward structure 'steps'" in r.output


def test_missing_constant_is_a_clear_error(tmp_path):
    p = tmp_path / "m.prism"
    p.write_text("dtmc\nconst int N;\nmodule m\n x : [0..N] init 0;\n [] x<N -> (x'=x+1);\n"
                 " [] x=N -> true;\nendmodule\nlabel \"end\" = x=N;\n", encoding="utf-8")
    r = run("check", str(p), "F end")
    assert r.exit_code == 2 and "N" in r.output and "Traceback" not in r.output
    r = run("check", str(p), "F end", "--const", "N=3", "--json")
    assert r.exit_code == 0 and json.loads(r.output)["value"] == 1.0


def test_ap_defines_propositions_from_expressions():
    d = json.loads(run("check", "models/grid10.prism", "!C U near", "--ap", "near=x<=1 & y>=8",
                       "--json").output)
    assert 0.9 < d["value"] < 1.0
    r = run("check", "models/grid10.prism", "F near", "--ap", "near")
    assert r.exit_code == 2 and "expected NAME=EXPRESSION" in r.output
    r = run("check", "models/grid10.prism", "F near", "--ap", "near=z<3")
    assert r.exit_code == 2 and "z" in r.output and "Traceback" not in r.output
