"""The library behind ``pmckit check``/``verify``: check_file's report, CheckResult's
fields and policy, verify_policy on every kind of policy, experiment progress."""

from __future__ import annotations

import json
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import pytest
from click.testing import CliRunner

from pmc_kit.checker.ltl_check import check
from pmc_kit.checker.policy import verify_policy
from pmc_kit.checker.policy_file import read_policy, write_policy
from pmc_kit.checker.run import check_file, ltl_property
from pmc_kit.cli import main
from pmc_kit.prism import load_prism

ROOT = Path(__file__).resolve().parents[1]
DIE = str(ROOT / "models" / "die.prism")
GRID = str(ROOT / "models" / "grid10.prism")

# Knuth and Yao's die: every face has probability 1/6 (Knuth & Yao 1976)
DIE_PROPS = {"six": Fraction(1, 6), "six_expr": Fraction(1, 6), "high": Fraction(1, 2),
             "fast": Fraction(3, 4), "not_one": Fraction(5, 6)}


def run(*args):
    return CliRunner().invoke(main, list(args), prog_name="pmckit")


def test_an_ltl_formula_is_checked_as_the_property_it_stands_for():
    ltl = check_file(DIE, "F six")
    prop = check_file(DIE, 'P=? [ F "six" ]')
    assert (ltl.kind, prop.kind) == ("ltl", "property")
    assert ltl.specs[0].kind == "Pmax" and ltl.specs[0].text == "F six"
    (a,), (b,) = ltl.results, prop.results
    assert a.query == b.query == "P"
    assert abs(a.value - 1 / 6) <= a.bound + 1e-15 and abs(b.value - 1 / 6) <= b.bound + 1e-15
    assert ltl.as_dict()["query"] == "P" and prop.as_dict()["query"] == "P"
    assert set(ltl.seconds) >= {"build", "translate", "product", "mec", "solve", "total"}


def test_check_file_on_a_properties_file_matches_the_exact_values():
    rep = check_file(DIE, props_file=str(ROOT / "models" / "die.props"))
    assert rep.kind == "properties" and len(rep.rows) == len(rep.results) == len(rep.specs) == 7
    by_name = {r["name"]: r for r in rep.rows}
    for name, exact in DIE_PROPS.items():
        assert abs(by_name[name]["value"] - float(exact)) <= by_name[name]["bound"] + 1e-12, name
    assert by_name["fair"]["result"] is True and by_name["unfair"]["result"] is False
    assert json.loads(json.dumps(rep.as_dict()))["properties"][0]["name"] == "six"


def test_check_file_over_ranges_gives_one_row_per_combination():
    gambler = str(ROOT / "tests" / "prism" / "results" / "gambler.pm")
    rep = check_file(gambler, "F goal", constants="N=4:2:8,p=0.5")
    assert rep.is_sweep and rep.constants == ("N", "p")
    assert [r["constants"]["N"] for r in rep.rows] == [4, 6, 8]
    # a fair gambler who may stop betting reaches N from N/2 with probability 1/2
    assert all(abs(r["value"] - 0.5) < 1e-9 for r in rep.rows)
    assert rep.as_dict()["formula"] == "F goal"


def test_check_result_carries_query_exactness_and_sizes():
    m = load_prism(GRID)
    res = check(m, "F(A & F T)", maximize=False)
    assert res.query == "Pmin" and res.model is m
    assert res.exact == (res.bound == 0)
    d = res.as_dict()
    assert d["model"] == {"states": m.num_states, "choices": m.num_choices,
                          "transitions": m.num_transitions}
    assert d["automaton"]["states"] == res.product.dra.num_states
    assert d["product"]["states"] == res.product.num_states
    assert ltl_property("F a", maximize=False).kind == "Pmin"


@pytest.mark.parametrize("formula, maximize", [("!C U (A & (!C U T))", True),
                                                ("!C U (A & (!C U T))", False),
                                                ("G !C & F(A & F T)", True)])
def test_the_policy_of_a_check_attains_the_optimum_in_every_form(tmp_path, formula, maximize):
    m = load_prism(GRID)
    res = check(m, formula, maximize=maximize)
    pol = res.policy()
    assert pol.query == res.query and pol.formula == formula
    table = {key: int(c) for key, c in res.model_scheduler().items()}
    path = tmp_path / "s.json"
    write_policy(str(path), pol)
    for given in (pol, table, lambda s, q: table.get((s, q)), str(path), path,
                  read_policy(str(path), m)):
        r = verify_policy(m, formula, given, maximize=maximize,
                          dra=pol.automaton)
        assert r.optimum == pytest.approx(res.value, abs=2 * res.bound + 1e-9)
        assert r.value == pytest.approx(res.value, abs=2 * res.bound + 1e-9)


def test_write_policy_writes_what_check_scheduler_writes(tmp_path):
    cli_file = tmp_path / "cli.json"
    r = run("check", GRID, "!C U (A & (!C U T))", "--min", "--scheduler", str(cli_file))
    assert r.exit_code == 0, r.output
    m = load_prism(GRID)
    lib_file = tmp_path / "lib.json"
    write_policy(str(lib_file), check(m, "!C U (A & (!C U T))", maximize=False).policy())
    assert lib_file.read_bytes() == cli_file.read_bytes()
    with pytest.raises(TypeError):
        write_policy(str(lib_file), {(0, 0): "UP"})


def test_verify_policy_takes_a_step_scheduler_file(tmp_path):
    f = tmp_path / "steps.json"
    prop = 'Pmax=? [ F<=10 "T" ]'
    r = run("check", GRID, prop, "--scheduler", str(f))
    assert r.exit_code == 0, r.output
    m = load_prism(GRID)
    opt = check_file(GRID, prop).results[0]
    v = verify_policy(m, "F T", str(f))          # unbounded F: the scheduler keeps going
    assert v.query == "Pmax" and v.optimum == pytest.approx(1.0, abs=1e-9)
    assert 0 < v.value <= 1 and v.value >= opt.value - 1e-9
    with pytest.raises(Exception, match="does not apply to a step-dependent scheduler"):
        verify_policy(m, "F T", str(f), horizon=3)


def test_experiment_progress_is_printed_by_the_cli_on_a_terminal(tmp_path, monkeypatch):
    import pmc_kit.cli as cli
    cfg = tmp_path / "c.toml"
    cfg.write_text(f'name = "tiny"\nmodel = "{GRID}"\nformula = "F T"\nmethods = ["qlearning"]\n'
                   'seeds = [0, 1]\nsteps = 60\n', encoding="utf-8")
    monkeypatch.setattr(cli, "_interactive", lambda: True)
    r = run("experiment", str(cfg), "--backend", "serial", "-o", str(tmp_path / "out"))
    assert r.exit_code == 0, r.output
    lines = [ln for ln in r.stderr.splitlines() if "runs]" in ln]
    done = [ln for ln in lines if "P(phi)" in ln]
    assert [ln.split("]")[0] for ln in done] == ["[1/2 runs", "[2/2 runs"]
    assert done[-1].split("]")[1].split()[0] == "120/120"
    assert "qlearning seed 1: P(phi)" in done[-1]


def test_pmckit_ltl_loads_neither_numpy_nor_the_checker():
    code = ("import sys; from pmc_kit.cli import main; sys.argv = ['pmckit', 'ltl', '--simplify',"
            " 'F F a']\ntry:\n    main()\nexcept SystemExit:\n    pass\n"
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('numpy', 'scipy') or "
            "m.startswith(('pmc_kit.checker', 'pmc_kit.prism', 'pmc_kit.automata'))))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines() == ["F a", "[]"]
