"""pmckit translate: HOA out (read back), DOT, stats, files, limits."""

import json
import random

from click.testing import CliRunner

from pmc_kit.automata import parse_hoa
from pmc_kit.cli import main
from pmc_kit.ltl import holds, parse_ltl
from pmc_kit.ltl.randltl import random_lasso


def run(*args):
    return CliRunner().invoke(main, list(args))


def test_hoa_output_reads_back_with_the_same_language():
    f = "F(a & F(b & F t)) & G F a & G F b & G !c"
    r = run("translate", f)
    assert r.exit_code == 0, r.output
    assert r.output.startswith("HOA: v1\n") and "acc-name: Rabin" in r.output
    dra = parse_hoa(r.output)
    phi = parse_ltl(f)
    rng = random.Random(0)
    for _ in range(300):
        pre, loop = random_lasso(rng, aps=("a", "b", "c", "t"))
        assert dra.accepts(pre, loop) == holds(phi, pre, loop)


def test_stats_text_and_json(tmp_path):
    r = run("translate", "--stats", "F(a & F(b & F t)) & G F a & G F b & G !c")
    assert r.exit_code == 0
    assert r.output.endswith(": G !c & G F a & G F b & F(a & F(b & F t))\n")
    p = tmp_path / "f.ltl"
    p.write_text("F a\nG F a\n", encoding="utf-8")
    r = run("translate", "-F", str(p), "--stats", "--json")
    rows = [json.loads(x) for x in r.output.splitlines()]
    assert [x["formula"] for x in rows] == ["F a", "G F a"]
    assert all(set(x) >= {"formula", "states", "pairs", "edges", "seconds"} for x in rows)


def test_several_formulas_print_one_automaton_each(tmp_path):
    p = tmp_path / "f.ltl"
    p.write_text("F a\nG b\n", encoding="utf-8")
    r = run("translate", "-F", str(p))
    assert r.output.count("HOA: v1") == 2 and r.output.count("--END--") == 2


def test_nba_and_dot():
    r = run("translate", "--nba", "G F a")
    assert r.exit_code == 0 and "HOA: v1" in r.output
    r = run("translate", "--dot", "G F a")
    assert r.output.startswith("digraph")


def test_output_file(tmp_path):
    out = tmp_path / "a.hoa"
    r = run("translate", "F a", "-o", str(out))
    assert r.exit_code == 0 and r.output == ""
    assert out.read_text().startswith("HOA: v1")


def test_limits_are_clear_errors():
    r = run("translate", "--max-states", "2", "F(a & F(b & F(c & F d)))")
    assert r.exit_code == 2
    assert r.output.startswith("error: ") and "Traceback" not in r.output


def test_json_needs_stats():
    assert run("translate", "--json", "F a").exit_code == 2
