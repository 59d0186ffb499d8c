"""pmckit verify with a step-dependent scheduler (check --scheduler of a bounded property)."""

import json

import pytest
from click.testing import CliRunner

from pmc_kit.checker.bounded import check_bounded, verify_step_scheduler
from pmc_kit.checker.bounded_phase import step_bounded_of
from pmc_kit.checker.step_scheduler import StepScheduler, read_step_scheduler
from pmc_kit.cli import main
from pmc_kit.prism import build_model, parse_prism, parse_property, property_labels

GRID = "models/grid10.prism"
PROP = 'Pmax=? [ !"C" U<=40 "T" ]'


def run(*args):
    return CliRunner().invoke(main, list(args))


def js(*args) -> dict:
    r = run(*args, "--json")
    assert r.exit_code == 0, r.output
    return json.loads(r.output)


@pytest.fixture(scope="module")
def grid():
    prog = parse_prism(open(GRID).read())
    return prog, build_model(prog)


def _value(grid, prop, path, **kw):
    prog, m = grid
    spec = parse_property(prop, program=prog)
    return verify_step_scheduler(m, step_bounded_of(spec), read_step_scheduler(str(path), m),
                                 labels=property_labels(spec, m, prog), **kw)


@pytest.mark.parametrize("ext", ["json", "csv"])
def test_verify_the_scheduler_of_a_bounded_property(tmp_path, grid, ext):
    f = tmp_path / f"s.{ext}"
    best = js("check", GRID, PROP, "--scheduler", str(f))["value"]
    r = run("verify", GRID, PROP, str(f))
    assert r.exit_code == 0, r.output
    assert r.output == f"policy {best:.4f}, Pmax {best:.4f}, 100.0%\n"
    d = js("verify", GRID, PROP, str(f))
    assert d["memory"] == "steps" and d["steps"] == 40 and d["horizon"] == 40
    assert d["value"] == pytest.approx(best, abs=1e-12) and d["optimum"] == best
    assert d["query"] == "Pmax" and d["ratio"] == pytest.approx(1.0, abs=1e-12)
    assert "note" not in d


def test_another_bound_keeps_the_last_decisions(tmp_path, grid):
    f = tmp_path / "s.json"
    assert run("check", GRID, PROP, "--scheduler", str(f)).exit_code == 0
    for prop in ('Pmax=? [ !"C" U<=80 "T" ]', 'Pmax=? [ !"C" U<=20 "T" ]',
                 'Pmax=? [ F[3,60] "T" ]', 'Pmax=? [ !"C" U "T" ]'):
        d = js("verify", GRID, prop, str(f))
        # the value is that of the same scheduler, whatever the property's bound
        assert d["value"] == pytest.approx(_value(grid, prop, f).value, abs=1e-12), prop
        assert d["value"] <= d["optimum"] + 1e-12
        longer = d["horizon"] is None or d["horizon"] > 40
        assert ("note" in d) == longer, (prop, d)
        if longer:
            assert "from step" in d["note"] and "keeps its last decisions" in d["note"]
    r = run("verify", GRID, 'Pmax=? [ !"C" U<=80 "T" ]', str(f))
    assert r.exit_code == 0 and r.output.splitlines()[1].startswith(
        "note: the scheduler was made for 40 steps and the property constrains 80 steps")
    # decisions that are constant from step 0 on: the same value at every bound
    prog, m = grid
    s = read_step_scheduler(str(f), m)
    flat = StepScheduler.from_events(m.num_states, [0] * m.num_states,
                                     range(m.num_states), s.choices_at(39), 40)
    spec = parse_property('Pmax=? [ !"C" U<=80 "T" ]', program=prog)
    labels = property_labels(spec, m, prog)
    v80 = verify_step_scheduler(m, spec, flat, labels=labels).value
    assert 0 <= v80 <= check_bounded(m, spec, labels=labels).value


def test_a_pmin_scheduler_and_a_dtmc(tmp_path):
    f = tmp_path / "s.json"
    prop = 'Pmin=? [ G<=30 !"C" ]'
    best = js("check", GRID, prop, "--scheduler", str(f))["value"]
    r = run("verify", GRID, prop, str(f))
    assert r.exit_code == 0 and r.output == f"policy {best:.4f}, Pmin {best:.4f}\n"
    # --max compares the same scheduler with Pmax
    d = js("verify", GRID, prop, str(f), "--max")
    assert d["query"] == "Pmax" and d["value"] == pytest.approx(best, abs=1e-12)
    assert d["optimum"] >= d["value"]
    g = tmp_path / "d.json"
    best = js("check", "models/die.prism", 'P=? [ F<=5 "done" ]', "--scheduler", str(g))["value"]
    r = run("verify", "models/die.prism", 'P=? [ F<=5 "done" ]', str(g))
    assert r.exit_code == 0 and r.output == f"policy {best:.4f}, P {best:.4f}, 100.0%\n"


def test_a_large_bound_is_verified_with_a_sound_bound(tmp_path):
    f = tmp_path / "s.json"
    prop = 'Pmax=? [ G<=1000000 !"C" ]'
    c = js("check", GRID, prop, "--scheduler", str(f))
    assert c["bound"] > 0
    d = js("verify", GRID, prop, str(f))
    assert 0 < d["bound"] <= 1e-10 and 0 < d["optimum_bound"] <= 1e-10
    assert abs(d["value"] - d["optimum"]) <= d["bound"] + d["optimum_bound"]
    r = run("verify", GRID, prop, str(f))
    assert r.exit_code == 0 and "policy 0.9960 (± " in r.output and ", 100.0%" in r.output


def test_ltl_formulas(tmp_path):
    f = tmp_path / "s.json"
    assert run("check", GRID, PROP, "--scheduler", str(f)).exit_code == 0
    # an unbounded until on labels, as LTL: the same as the PRISM property
    assert js("verify", GRID, "!C U T", str(f)) == js("verify", GRID, 'Pmax=? [ !"C" U "T" ]',
                                                       str(f))
    g = tmp_path / "min.json"
    assert run("check", GRID, 'Pmin=? [ F<=30 "T" ]', "--scheduler", str(g)).exit_code == 0
    assert js("verify", GRID, "F T", str(g))["query"] == "Pmin"  # what it was made for
    for formula in ("F (A & F T)", 'Pmax=? [ G ("A" => F<=3 "T") ]'):
        r = run("verify", GRID, formula, str(f))
        assert r.exit_code == 2, r.output
        assert r.output.startswith(f"error: {f}: a step-dependent scheduler (made for 40 "
                                   f"steps) is verified against a step-bounded PRISM property")
    r = run("verify", GRID, PROP, str(f), "--horizon", "5")
    assert r.exit_code == 2 and "--horizon does not apply to a step-dependent scheduler" \
        in r.output
