import subprocess
import sys

from click.testing import CliRunner

import pmc_kit
from pmc_kit.cli import main
from pmc_kit.ltl import parse_ltl


def run(*args):
    return CliRunner().invoke(main, list(args))


def test_version():
    r = run("--version")
    assert r.exit_code == 0
    assert r.output.strip() == f"pmckit {pmc_kit.__version__}"


def test_paper_formula_prints_spot_syntax_and_round_trips():
    r = run("ltl", "◇(A ∧ ◇T)")
    assert r.exit_code == 0
    assert r.output == "F(A & F T)\n"
    assert parse_ltl(r.output.strip()) is parse_ltl("◇(A ∧ ◇T)")


def test_formats_and_rewrites():
    assert run("ltl", "--nnf", "!(a U G b)").output == "!a R F !b\n"
    assert run("ltl", "--simplify", "F G F a").output == "G F a\n"
    assert run("ltl", "--format", "prism", "F(A & F T)").output == 'F ("A" & (F "T"))\n'
    assert run("ltl", "--format", "latex", "G a").output == "\\Box \\mathit{a}\n"
    bad = run("ltl", "--format", "dot", "a")
    assert bad.exit_code == 2 and bad.output.startswith("error: invalid value for '--format'")


def test_file_of_formulas(tmp_path):
    p = tmp_path / "t.ltl"
    p.write_text("# tasks\nF(a & F t)\n\n◇□b\n", encoding="utf-8")
    r = run("ltl", "-F", str(p))
    assert r.exit_code == 0
    assert r.output == "F(a & F t)\nF G b\n"


def test_formula_and_file_are_exclusive(tmp_path):
    p = tmp_path / "t.ltl"
    p.write_text("a\n", encoding="utf-8")
    assert run("ltl", "a", "-F", str(p)).exit_code == 2
    assert run("ltl").exit_code == 2


def test_shipped_tasks_file():
    r = run("ltl", "-F", "models/tasks.ltl", "--simplify")
    assert r.exit_code == 0, r.output
    assert len(r.output.splitlines()) >= 5


def test_console_script_entry_point():
    r = subprocess.run([sys.executable, "-m", "pmc_kit.cli", "ltl", "G F a"],
                       capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout == "G F a\n"
