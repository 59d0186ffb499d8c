"""pmckit check on step-bounded PRISM properties: values, errors, schedulers, --storm."""

import json

import pytest
from click.testing import CliRunner

from pmc_kit.checker.bounded import verify_step_scheduler
from pmc_kit.checker.step_scheduler import read_step_scheduler
from pmc_kit.cli import main
from pmc_kit.prism import build_model, parse_prism, parse_property, property_labels


def run(*args):
    return CliRunner().invoke(main, list(args))


@pytest.mark.parametrize("prop,col", [('Pmax=? [ F<0 "A" ]', 11), ('Pmax=? [ G<0 "A" ]', 11),
                                      ('Pmax=? [ "A" U<0 "T" ]', 15),
                                      ('Pmax=? [ G (!"A" | F<0 "T") ]', 21)])
def test_strict_bound_below_one_step_is_an_error(prop, col):
    r = run("check", "models/grid10.prism", prop)
    assert r.exit_code == 2
    assert f"error: line 1, column {col}: the strict time bound" in r.output
    assert "<0 admits no step" in r.output and "^" in r.output


def test_bounds_of_zero_are_the_current_state():
    for prop in ('Pmax=? [ F<=0 "A" ]', 'Pmax=? [ F=0 "A" ]', 'Pmax=? [ F[0,0] "A" ]'):
        d = json.loads(run("check", "models/grid10.prism", prop, "--json").output)
        assert d["value"] == 0.0
    d = json.loads(run("check", "models/grid10.prism", 'Pmax=? [ G<=0 !"A" ]', "--json").output)
    assert d["value"] == 1.0


def test_large_bounds_are_fast_and_nested_ones_unrolled():
    r = run("check", "models/grid10.prism", 'Pmax=? [ F<=200 "A" ]', "--json")
    assert r.exit_code == 0, r.output
    assert json.loads(r.output)["value"] == 1.0
    d = json.loads(run("check", "models/grid10.prism", 'Pmax=? [ !"C" U<=10000000 "T" ]',
                       "--json").output)
    assert 0.99 < d["value"] < 1.0
    r = run("check", "models/grid10.prism", 'Pmax=? [ F (F<=5000 "A") ]')
    assert r.exit_code == 2 and "MAX_UNROLL=100" in r.output
    r = run("check", "models/grid10.prism", 'Pmax=? [ G ("B" => F<=20 "A") ]')
    assert r.exit_code == 2 and "limit of 20000 states" in r.output
    d = json.loads(run("check", "models/grid10.prism", 'Pmax=? [ F<=5 G !"C" ]', "--json").output)
    assert d["value"] == 0.0


def test_bounded_probability_is_true_or_false():
    r = run("check", "models/grid10.prism", 'P>=0.5 [ F<=30 "T" ]')
    assert r.exit_code == 0 and "false  (Pmin = " in r.output
    r = run("check", "models/grid10.prism", 'P<0.6 [ F<=10 "A" ]', "--json")
    d = json.loads(r.output)
    assert d["result"] is True and d["query"] == "Pmax" and d["value"] < 0.6


def test_step_scheduler_file(tmp_path):
    prop = 'Pmax=? [ !"C" U<=40 "T" ]'
    f = tmp_path / "s.json"
    r = run("check", "models/grid10.prism", prop, "--scheduler", str(f), "--json")
    assert r.exit_code == 0, r.output
    value = json.loads(r.output)["value"]
    doc = json.loads(f.read_text())
    assert doc["format"] == "pmc_kit-scheduler" and doc["version"] == 2
    assert doc["memory"] == {"kind": "steps", "bound": 40}
    assert len(doc["states"]) == 100 and doc["states"][0]["decisions"][0][0] == 0
    prog = parse_prism(open("models/grid10.prism").read())
    m = build_model(prog)
    spec = parse_property(prop, program=prog)
    v = verify_step_scheduler(m, spec, read_step_scheduler(str(f), m),
                              labels=property_labels(spec, m, prog))
    assert v.value == pytest.approx(value, abs=1e-12)
    g = tmp_path / "s.csv"
    assert run("check", "models/grid10.prism", prop, "--scheduler", str(g)).exit_code == 0
    assert g.read_text().splitlines()[:5] == ["# pmc_kit-scheduler version 2", "# memory: steps",
                                             "# bound: 40", f"# property: {prop}",
                                             "index,x,y,from_step,action,choice"]


@pytest.mark.storm
def test_storm_cross_check_of_bounded_properties():
    for prop in ('Pmax=? [ G<=20 !"C" ]', 'Pmin=? [ !"C" U[3,10] "B" ]', 'Pmax=? [ F>=3 "B" ]'):
        d = json.loads(run("check", "models/grid10.prism", prop, "--storm", "--json").output)
        assert d["storm"]["error"] is None, d["storm"]
        assert d["storm"]["difference"] < 1e-9, (prop, d)
