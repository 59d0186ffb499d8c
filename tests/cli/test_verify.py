"""pmckit verify: the policy's value of FORMULA beside the optimum, and policy files."""

import json

import pytest
from click.testing import CliRunner

from pmc_kit.cli import main

GRID = "models/grid10.prism"
TASK = "!C U (A & (!C U T))"


def run(*args):
    return CliRunner().invoke(main, list(args))


def value(*args) -> dict:
    r = run(*args, "--json")
    assert r.exit_code == 0, r.output
    return json.loads(r.output)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("sched")
    out = {}
    for name, extra in (("max", ()), ("min", ("--min",))):
        p = d / f"{name}.json"
        r = run("check", GRID, TASK, *extra, "--scheduler", str(p))
        assert r.exit_code == 0, r.output
        out[name] = p
        c = d / f"{name}.csv"
        assert run("check", GRID, TASK, *extra, "--scheduler", str(c)).exit_code == 0
        out[name + "_csv"] = c
    out["pmax"] = value("check", GRID, TASK)["value"]
    out["pmin"] = value("check", GRID, TASK, "--min")["value"]
    return out


def test_min_scheduler_verifies_to_pmin(files):
    """The scheduler of check --min has the memory of !phi; verified against phi it
    gives Pmin, and the line says so."""
    r = run("verify", GRID, TASK, str(files["min"]))
    assert r.exit_code == 0, r.output
    assert r.output.strip() == "policy 0.0000, Pmin 0.0000"
    d = value("verify", GRID, TASK, str(files["min"]))
    assert d["query"] == "Pmin" and d["memory"] == "composed"
    assert d["optimum"] == pytest.approx(files["pmin"], abs=1e-15)
    assert d["value"] == pytest.approx(d["optimum"], abs=1e-9)
    assert files["pmin"] < 1e-9 < files["pmax"]
    # --max compares the same policy with Pmax
    r = run("verify", GRID, TASK, str(files["min"]), "--max")
    assert r.exit_code == 0 and r.output.startswith("policy 0.0000, Pmax 0.9978, 0.0%")
    # and the CSV scheduler says the same
    d = value("verify", GRID, TASK, str(files["min_csv"]))
    assert d["query"] == "Pmin" and d["value"] == pytest.approx(files["pmin"], abs=1e-9)


def test_max_scheduler_verifies_to_pmax(files):
    d = value("verify", GRID, TASK, str(files["max"]))
    assert d["query"] == "Pmax" and d["memory"] == "same language"
    assert d["value"] == pytest.approx(files["pmax"], abs=1e-9)
    r = run("verify", GRID, TASK, str(files["max"]), "--min")
    assert r.exit_code == 0 and ", Pmin 0.0000" in r.output and "%" not in r.output
    d = value("verify", GRID, TASK, str(files["max_csv"]))
    assert d["value"] == pytest.approx(files["pmax"], abs=1e-9)


@pytest.mark.parametrize("other", ["F T", "G !C", "F(B & F A)", "!A U T"])
def test_a_scheduler_against_another_formula_lies_between_the_optima(files, other):
    lo = value("check", GRID, other, "--min")["value"]
    hi = value("check", GRID, other)["value"]
    for name in ("max", "min"):
        d = value("verify", GRID, other, str(files[name]))
        assert d["memory"] == "composed"
        assert lo - 1e-9 <= d["value"] <= hi + 1e-9
        assert d["optimum"] == pytest.approx(lo if name == "min" else hi, abs=1e-12)


def test_prism_property_syntax(tmp_path, files):
    prop = 'Pmax=? [ !"C" U (x=2 & y=7) ]'
    p = tmp_path / "p.json"
    assert run("check", GRID, prop, "--scheduler", str(p)).exit_code == 0
    best = value("check", GRID, prop)["value"]
    d = value("verify", GRID, prop, str(p))
    assert d["query"] == "Pmax" and d["value"] == pytest.approx(best, abs=1e-9)
    # the property's direction is the optimum's
    low = value("check", GRID, prop.replace("Pmax", "Pmin"))["value"]
    d = value("verify", GRID, prop.replace("Pmax", "Pmin"), str(p))
    assert d["query"] == "Pmin" and d["optimum"] == pytest.approx(low, abs=1e-12)
    assert d["value"] == pytest.approx(best, abs=1e-9)
    # a Pmax scheduler of TASK against the property; the property's atoms against LTL
    d = value("verify", GRID, 'Pmin=? [ !"C" U (x=2 & y=7) ]', str(files["max"]))
    assert low - 1e-9 <= d["value"] <= best + 1e-9
    d = value("verify", GRID, "F T", str(p))
    assert value("check", GRID, "F T", "--min")["value"] - 1e-9 <= d["value"] <= 1 + 1e-9


def test_ap_definitions(tmp_path):
    p = tmp_path / "near.json"
    ap = "near=x>=7 & y>=7"
    assert run("check", GRID, "!C U near", "--ap", ap, "--scheduler", str(p)).exit_code == 0
    best = value("check", GRID, "!C U near", "--ap", ap)["value"]
    d = value("verify", GRID, "!C U near", str(p), "--ap", ap)
    assert d["value"] == pytest.approx(best, abs=1e-9)
    r = run("verify", GRID, "F T", str(p))
    assert r.exit_code == 2 and "memory automaton reads the proposition 'near'" in r.output
    d = value("verify", GRID, "F T", str(p), "--ap", ap)
    assert d["memory"] == "composed"


def test_version_1_files_are_still_read(tmp_path, files):
    doc = json.loads(files["max"].read_text())
    v1 = {"format": "pmc_kit-scheduler", "version": 1, "formula": doc["formula"],
          "memory": "automaton state (the DRA of the formula)", "model": doc["model"],
          "automaton_hoa": doc["memory"]["hoa"],
          "rows": [{k: r[k] for k in ("state", "index", "dra", "action", "choice")}
                   for r in doc["rows"]]}
    p = tmp_path / "v1.json"
    p.write_text(json.dumps(v1))
    d = value("verify", GRID, TASK, str(p))
    assert d["query"] == "Pmax" and d["value"] == pytest.approx(files["pmax"], abs=1e-9)
    # a version-1 min scheduler (memory of !phi, no query): Pmax by default, and right
    doc = json.loads(files["min"].read_text())
    v1.update(automaton_hoa=doc["memory"]["hoa"], rows=doc["rows"])
    p.write_text(json.dumps(v1))
    d = value("verify", GRID, TASK, str(p), "--min")
    assert d["value"] == pytest.approx(files["pmin"], abs=1e-9)


def test_files_without_an_automaton(tmp_path, files):
    """(s, q) rows without an automaton: only with the automaton they were made with."""
    text = files["max_csv"].read_text()
    v1 = tmp_path / "v1.csv"
    v1.write_text("".join(l + "\n" for l in text.splitlines() if not l.startswith("#")))
    r = run("verify", GRID, TASK, str(v1))
    assert r.exit_code == 2 and str(v1) in r.output
    assert "no automaton and does not name the formula" in r.output
    doc = json.loads(files["max"].read_text())
    doc.update(version=1, automaton_hoa=None)
    del doc["memory"]
    p = tmp_path / "noaut.json"
    p.write_text(json.dumps(doc))
    d = value("verify", GRID, TASK, str(p))
    assert d["value"] == pytest.approx(files["pmax"], abs=1e-9)
    r = run("verify", GRID, "F T", str(p))
    assert r.exit_code == 2 and r.output.startswith(f"error: {p}: the file has no automaton")


def test_memoryless_files(tmp_path):
    from pmc_kit.checker.policy import verify_policy
    from pmc_kit.prism import load_prism
    m = load_prism(GRID)
    acts = ["RIGHT" if x < 8 else "UP" for x, _y in m.valuations.tolist()]
    rows = [{"state": {"x": x, "y": y}, "index": s, "action": a}
            for s, ((x, y), a) in enumerate(zip(m.valuations.tolist(), acts))]
    doc = {"format": "pmc_kit-policy", "version": 2, "memory": {"kind": "none"},
           "model": {"states": 100, "choices": 500}, "rows": rows}
    p = tmp_path / "ml.json"
    p.write_text(json.dumps(doc))
    d = value("verify", GRID, "F T", str(p))
    assert d["memory"] == "memoryless"
    assert d["value"] == pytest.approx(verify_policy(m, "F T", acts).value, abs=1e-12)


def malformed(tmp_path, files, edit, suffix=".json"):
    doc = json.loads(files["max"].read_text())
    out = edit(doc)
    p = tmp_path / f"bad{suffix}"
    if isinstance(out, bytes):
        p.write_bytes(out)
    else:
        p.write_text(out if isinstance(out, str) else json.dumps(doc))
    return p


def _row(i, **kw):
    def edit(doc):
        doc["rows"][i].update(kw)
        for k, v in list(kw.items()):
            if v is None:
                del doc["rows"][i][k]
    return edit


def _set(**kw):
    def edit(doc):
        for path, v in kw.items():
            obj = doc
            keys = path.split("__")
            for k in keys[:-1]:
                obj = obj[k]
            obj[keys[-1]] = v
    return edit


BAD = {
    "not utf-8": (lambda doc: json.dumps(doc).encode()[:40] + b"\xff\xfe" +
                  json.dumps(doc).encode()[40:], "not UTF-8 text (byte 0xff at offset 40)"),
    "not json": (lambda doc: '{"format": "pmc_kit-scheduler",\n  "rows": [}',
                 "not valid JSON (line 2, column 12"),
    "no index": (_row(3, index=None), 'row 4 has no "index"'),
    "index a string": (_row(3, index="x"), "row 4: \"index\" must be an integer, got 'x'"),
    "row a list": (lambda doc: doc["rows"].__setitem__(2, [1, 2, "UP"]),
                   "row 3 must be an object, got list"),
    "no action": (_row(0, action=None), 'row 1 has no "action"'),
    "unknown action": (_row(0, action="FLY", choice=None),
                       "row 1: the policy picks action 'FLY' in state (x=4, y=1), which has "
                       "the actions 'UP'"),
    "index out of range": (_row(5, index=100, state=None),
                           "row 6: state index 100 is out of range (the model has 100 states)"),
    "bad hoa": (_set(memory__hoa="HOA: v1\nStates: two\n"),
                "the policy's automaton (HOA) does not parse: line 2, column 9"),
    "nondeterministic hoa": (_set(memory__hoa="HOA: v1\nStates: 1\nStart: 0\nAP: 1 \"A\"\n"
                                          "Acceptance: 1 Inf(0)\n--BODY--\nState: 0 {0}\n"
                                          "[t] 0\n[0] 0\n--END--\n"),
                             "cannot be its memory: only deterministic"),
    "another model": (_set(model__states=101), "made for a model with 101 states"),
    "uncovered pair": (lambda doc: doc["rows"].pop(0),
                       "the policy has no action for the reachable state (x=4, y=1) with "
                       "memory state"),
    "wrong valuation": (_row(1, state={"x": 9, "y": 9}),
                        "row 2: state index 1 is (x=3, y=1) in this model, but the row says "
                        "(x=9, y=9)"),
    "memory out of range": (_row(1, dra=17), "row 2: memory state 17 is out of range"),
    "two actions": (lambda doc: doc["rows"].append(
        {"index": 0, "dra": doc["rows"][0]["dra"],
         "action": "LEFT" if doc["rows"][0]["action"] != "LEFT" else "UP"}),
                    "a second, different action for state (x=4, y=1)"),
    "choice mismatch": (_row(0, choice=9), "row 1: \"choice\": 9 of state (x=4, y=1)"),
    "steps": (_set(memory={"kind": "steps"}),
              "(index 0) has no decisions; every state needs one from step 0"),
    "unknown kind": (_set(memory={"kind": "stack"}), "unknown memory kind 'stack'"),
    "version 3": (_set(version=3), '"version": 3 is not supported'),
    "dra mixed": (_row(2, dra=None), 'some rows give a memory state ("dra") and others do not'),
}


@pytest.mark.parametrize("case", list(BAD))
def test_malformed_policy_files(tmp_path, files, case):
    edit, message = BAD[case]
    p = malformed(tmp_path, files, edit)
    r = run("verify", GRID, TASK, str(p))
    assert r.exit_code == 2, r.output
    first = r.output.splitlines()[0]
    assert first.startswith(f"error: {p}: "), r.output
    assert message in r.output, r.output
    assert "Traceback" not in r.output


def test_malformed_csv(tmp_path, files):
    text = files["max_csv"].read_text()
    p = tmp_path / "bad.csv"
    p.write_text(text.replace(",UP,", ",FLY,", 1))
    r = run("verify", GRID, TASK, str(p))
    assert r.exit_code == 2 and r.output.startswith(f"error: {p}: line ")
    assert "picks action 'FLY'" in r.output
    lines = text.splitlines()
    body = [i for i, l in enumerate(lines) if not l.startswith("#")]
    lines[body[2]] = lines[body[2]].replace(",", ";")
    p.write_text("\n".join(lines) + "\n")
    r = run("verify", GRID, TASK, str(p))
    assert r.exit_code == 2 and f"line {body[2] + 1}: 1 fields, but the header has" in r.output
    p.write_text("# pmc_kit-scheduler version 2\nx,y,dra\n")
    r = run("verify", GRID, TASK, str(p))
    assert r.exit_code == 2 and "the header has no column 'index', 'action'" in r.output
