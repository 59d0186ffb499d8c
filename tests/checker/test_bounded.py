"""Step-bounded properties: bounded value iteration against Storm (exact mode), the
unrolled-X LTL check, step-dependent schedulers and their files."""

from __future__ import annotations

import json
import random
from pathlib import Path

import numpy as np
import pytest

from pmc_kit.checker.bounded import check_bounded, verify_step_scheduler
from pmc_kit.checker.ltl_check import check
from pmc_kit.checker.property import check_property
from pmc_kit.checker.step_scheduler import (StepScheduler, read_step_scheduler,
                                            write_step_scheduler)
from pmc_kit.errors import ModelError
from pmc_kit.explicit import SparseMDP
from pmc_kit.prism import build_model, parse_prism, parse_properties, property_labels
from _storm import storm_values
from _randmodels import random_model, to_prism_text

MODELS = Path(__file__).resolve().parents[2] / "models"

OPERANDS = ['"a"', '!"b"', '("a" | "c")', '("b" & !"c")', 'true', '"c"', '!("a" & "b")']


def _window(rng: random.Random) -> str:
    kind = rng.choice(["<=", "<", "=", ">=", ">", "[]"])
    if kind == "[]":
        lo = rng.randint(0, 3)
        return f"[{lo},{lo + rng.randint(0, 3)}]"
    return f"{kind}{rng.randint(1 if kind == '<' else 0, 5)}"


def _path(rng: random.Random, window: str | None = None) -> str:
    op = rng.choice("FGU")
    w = window or _window(rng)
    x = rng.choice(OPERANDS)
    p = f"{rng.choice(OPERANDS)} U{w} {x}" if op == "U" else f"{op}{w} {x}"
    return f"!({p})" if rng.random() < 0.15 else p


def _head(rng: random.Random, kind: str) -> str:
    if rng.random() < 0.15:
        return rng.choice(["P>=0.37", "P<0.61", "P>0.2", "P<=0.83"])
    return "P=?" if kind == "dtmc" else rng.choice(["Pmax=?", "Pmin=?"])


def _cases(tmp: Path, seed: int, n_models: int, per_model: int):
    """(path, program, model, spec, exact) for random models and properties."""
    rng = random.Random(seed)
    out = []
    for i in range(n_models):
        kind = "dtmc" if i % 3 == 0 else "mdp"
        m0 = random_model(rng, kind=kind, max_states=8)
        path = tmp / f"r{seed}_{i}.prism"
        path.write_text(to_prism_text(m0))
        prog = parse_prism(path.read_text(), source=str(path))
        m = build_model(prog)
        texts = [f"{_head(rng, kind)} [ {_path(rng)} ]" for _ in range(per_model)]
        # long windows (Storm's default engine: bounded iteration, exact up to rounding)
        texts.append(f"{_head(rng, kind)} [ {_path(rng, rng.choice(['<=60', '[7,300]', '=45']))} ]")
        for spec in parse_properties("\n".join(texts), program=prog):
            if spec.bounded is None:  # >=0: the unbounded operator
                continue
            out.append((path, prog, m, spec, spec.bounded.horizon <= 5))
    return out


def _ours(m, prog, spec, **kw):
    return check_property(m, spec, property_labels(spec, m, prog), **kw)


@pytest.mark.storm
def test_random_models_against_storm(tmp_path):
    cases = _cases(tmp_path, 11, 40, 8)
    assert len(cases) >= 300
    assert {c[3].bounded.op for c in cases} == {"F", "G", "U"}
    assert any(c[3].bounded.hi is None for c in cases) and any(c[3].bounded.negated
                                                               for c in cases)
    jobs = [{"path": str(p), "prop": s.storm_query(m.kind), "exact": ex}
            for p, _, m, s, ex in cases]
    answers = storm_values(jobs, timeout=900)
    bad = []
    for (p, prog, m, spec, _), ans in zip(cases, answers):
        assert ans["error"] is None, (spec.text, jobs[len(bad)]["prop"], ans["error"])
        r = _ours(m, prog, spec, precision=1e-12)
        if abs(r.value - ans["value"]) > 1e-9:
            bad.append((p.name, spec.text, r.value, ans["value"]))
        if not spec.is_query:
            assert spec.holds(r.initial_values) == spec.holds(ans["value"]), spec.text
    assert not bad, bad[:10]


def test_random_models_against_unrolled_ltl(tmp_path):
    cases = _cases(tmp_path, 5, 25, 6)
    checked = 0
    for _, prog, m, spec, small in cases:
        if not small:
            continue
        labels = property_labels(spec, m, prog)
        r = check_property(m, spec, labels, precision=1e-12)
        o = check(m, spec.ltl(), maximize=spec.maximize_for(m), labels=labels,
                  precision=1e-12)
        assert r.value == pytest.approx(o.value, abs=1e-9), spec.text
        assert np.allclose(r.initial_values, o.initial_values, atol=1e-9)
        checked += 1
    assert checked >= 100


def test_exported_schedulers_are_optimal(tmp_path):
    cases = [c for c in _cases(tmp_path, 23, 30, 5) if c[2].kind == "mdp"]
    for k, (_, prog, m, spec, _) in enumerate(cases):
        labels = property_labels(spec, m, prog)
        r = check_property(m, spec, labels, scheduler=True, precision=1e-12)
        sched = r.scheduler
        assert sched.bound == spec.bounded.horizon
        v = verify_step_scheduler(m, spec, sched, labels=labels)
        assert v.value == pytest.approx(r.value, abs=1e-9), spec.text
        assert np.allclose(v.values, r.values, atol=1e-9)
        # the file round trip keeps the decisions
        f = tmp_path / (f"s{k}.csv" if k % 2 else f"s{k}.json")
        write_step_scheduler(str(f), m, sched, property_text=spec.text)
        back = read_step_scheduler(str(f), m)
        assert np.array_equal(back.ptr, sched.ptr) and np.array_equal(back.choices, sched.choices)
        assert np.array_equal(back.steps, sched.steps)
        # a memoryless scheduler is no better than the optimum
        first = StepScheduler.from_events(m.num_states, np.zeros(m.num_states, np.int64),
                                          np.arange(m.num_states),
                                          np.asarray(m.row_group_start[:-1]), sched.bound)
        w = verify_step_scheduler(m, spec, first, labels=labels).values
        if spec.maximize:
            assert not np.any(w > r.values + 1e-9), spec.text
        else:
            assert not np.any(w < r.values - 1e-9), spec.text


def _chain_with_choice() -> SparseMDP:
    # 0 -a-> 1 (goal after 1 step, then stuck), 0 -b-> 2 -> 3 -> 1 (goal late, stays)
    # with F=k the best choice at 0 depends on the steps left
    return SparseMDP.from_dict({0: {"a": {1: 1.0}, "b": {2: 1.0}}, 1: {"x": {4: 1.0}},
                                2: {"x": {3: 1.0}}, 3: {"x": {5: 1.0}}, 4: {"x": {4: 1.0}},
                                5: {"x": {5: 1.0}}},
                               labels={"g": [1, 5]})


def test_step_dependent_decisions():
    from pmc_kit.prism import StepBounded
    from pmc_kit.ltl import Ap
    m = _chain_with_choice()
    r = check_bounded(m, StepBounded("F", 1, 1, Ap("g")), scheduler=True)
    assert r.value == 1.0 and m.action_names[m.choice_action[r.scheduler.choices_at(0)[0]]] == "a"
    r = check_bounded(m, StepBounded("F", 3, 3, Ap("g")), scheduler=True)
    assert r.value == 1.0 and m.action_names[m.choice_action[r.scheduler.choices_at(0)[0]]] == "b"
    # G>=k: from step 3 on always g: only b (5 is g forever)
    r = check_bounded(m, StepBounded("G", 3, None, Ap("g")), scheduler=True)
    assert r.value == 1.0
    r = check_bounded(m, StepBounded("G", 3, None, Ap("g")), maximize=False)
    assert r.value == 0.0


def _cycle(n: int) -> SparseMDP:
    return SparseMDP.from_dict({s: {(s + 1) % n: 1.0} for s in range(n)}, labels={"a": [0]},
                               kind="dtmc")


@pytest.mark.parametrize("k", [0, 1, 2, 3, 999_999, 1_000_000, 10_000_001])
def test_periodic_iterates_skip_whole_periods(k):
    from pmc_kit.prism import StepBounded
    from pmc_kit.ltl import Ap, TRUE
    m = _cycle(3)
    r = check_bounded(m, StepBounded("F", k, k, Ap("a")))
    assert r.value == (1.0 if k % 3 == 0 else 0.0)
    assert r.steps["prefix"][0] <= 20 and r.steps["prefix"][1] == k
    # the same with a prefix constraint: true U=k a
    r2 = check_bounded(m, StepBounded("U", k, k, Ap("a"), TRUE))
    assert r2.value == r.value
    if k < 10_000:
        r3 = check_bounded(m, StepBounded("F", k, k, Ap("a")), detect_cycles=False)
        assert r3.value == r.value and r3.steps["prefix"][0] == k


def test_large_bounds_stop_early_on_grid10():
    prog = parse_prism((MODELS / "grid10.prism").read_text())
    m = build_model(prog)
    spec = parse_properties('Pmax=? [ F<=10000000 "T" ]', program=prog)[0]
    r = _ours(m, prog, spec)
    assert r.value == 1.0 and r.exact and r.bound == 0.0
    done, asked = r.steps["window"]
    assert asked == 10_000_000 and done < 1000
    small = _ours(m, prog, parse_properties(f'Pmax=? [ F<={done + 5} "T" ]', program=prog)[0])
    assert small.value == r.value


def test_step_scheduler_file_errors(tmp_path):
    m = _chain_with_choice()
    f = tmp_path / "s.json"
    f.write_text(json.dumps({"format": "pmc_kit-scheduler", "version": 2,
                             "memory": {"kind": "steps", "bound": 3},
                             "states": [{"index": 0, "decisions": [[0, "zz"]]}]}))
    with pytest.raises(ModelError, match="unknown action 'zz'"):
        read_step_scheduler(str(f), m)
    f.write_text(json.dumps({"format": "pmc_kit-scheduler", "version": 2,
                             "memory": {"kind": "steps", "bound": 3},
                             "states": [{"index": s, "decisions": [[1, 0]]} for s in range(6)]}))
    with pytest.raises(ModelError, match="must start at step 0"):
        read_step_scheduler(str(f), m)
    f.write_text('{"format": "pmc_kit-scheduler", "version": 2, "memory": {"kind": "automaton"}}')
    with pytest.raises(ModelError, match="not a pmc_kit step scheduler"):
        read_step_scheduler(str(f), m)


NESTED = ['G (!"a" | F<=2 "b")', 'F<=3 (G "a")', '(F<=2 "a") & (G !"c")', 'X (F<=2 "a")',
          'F ("b" & X (F<=2 "a"))', '(F "a") & ("b" U<=2 "c")', 'F<=2 "a" & G !"c"',
          '(F[1,3] "a") | (G "b")']


@pytest.mark.storm
def test_nested_bounded_operators_against_storm(tmp_path):
    # Storm reads these texts itself (its LTL path); we unroll them into X
    rng = random.Random(3)
    cases = []
    for i in range(6):
        kind = "dtmc" if i % 2 else "mdp"
        path = tmp_path / f"n{i}.prism"
        path.write_text(to_prism_text(random_model(rng, kind=kind, max_states=6)))
        prog = parse_prism(path.read_text(), source=str(path))
        m = build_model(prog)
        for f in NESTED:
            head = "P=?" if kind == "dtmc" else rng.choice(["Pmax=?", "Pmin=?"])
            spec = parse_properties(f"{head} [ {f} ]", program=prog)[0]
            assert spec.bounded is None and spec.unrolled
            cases.append((path, prog, m, spec))
    answers = storm_values([{"path": str(p), "prop": s.text, "exact": True}
                            for p, _, _, s in cases], timeout=900)
    for (p, prog, m, spec), ans in zip(cases, answers):
        assert ans["error"] is None, (spec.text, ans["error"])
        assert _ours(m, prog, spec, precision=1e-12).value == pytest.approx(ans["value"],
                                                                            abs=1e-9), spec.text
