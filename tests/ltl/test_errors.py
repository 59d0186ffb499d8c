"""Every malformed formula gets one clear message with line, column and a caret."""

import subprocess
import sys

import pytest
from click.testing import CliRunner

from pmc_kit.cli import main
from pmc_kit.errors import LtlSyntaxError, PmcKitError
from pmc_kit.ltl import parse_ltl

# (input, expected fragment of the message, line, column)
BAD = [
    ("F(a & F T", 'missing ")" to close the "(" at line 1, column 2', 1, 10),
    ("(a U b", 'missing ")" to close the "("', 1, 7),
    ("F(a))", 'unexpected ")" without a matching "("', 1, 5),
    (")", 'unexpected ")" without a matching "("', 1, 1),
    ("()", 'empty parentheses', 1, 2),
    ("a &", 'missing right operand for the and operator "&"', 1, 4),
    ("a U", 'missing right operand for the until operator "U"', 1, 4),
    ("& a", 'missing left operand for the and operator "&"', 1, 1),
    ("(-> b)", 'missing left operand for the implication operator "->"', 1, 2),
    ("(| b)", 'missing left operand for the or operator "|"', 1, 2),
    ("a & | b", 'missing right operand for the and operator "&"', 1, 5),
    ("G", 'missing operand for the always operator "G"', 1, 2),
    ("F ()", 'empty parentheses', 1, 4),
    ("!", 'missing operand for the not operator "!"', 1, 2),
    ("a b", 'unexpected proposition "b" after a complete formula (missing operator?)', 1, 3),
    ("a $ b", "unexpected character '$'", 1, 3),
    ("a @", "unexpected character '@'", 1, 3),
    ("", "empty formula", 1, 1),
    ("   ", "empty formula", 1, 1),
    ('"at door', "unterminated quoted proposition", 1, 1),
    ('""', "empty quoted proposition", 1, 1),
    ("a & U", '"U" is a keyword; write it in double quotes', 1, 5),
    ("a U U b", '"U" is a keyword', 1, 5),
    ("W", 'missing left operand for the weak until operator "W"', 1, 1),
    ("G & a", 'missing operand for the always operator "G"', 1, 3),
    ("F M", 'missing operand for the eventually operator "F"', 1, 3),
    ("a & 2", "unexpected number '2'", 1, 5),
    ("a - b", "did you mean '->'", 1, 3),
    ("a\n& (b\n| )", 'missing right operand for the or operator "|"', 3, 3),
    ("a U b) | c", 'unexpected ")" without a matching "("', 1, 6),
    ("X(a) (b)", 'unexpected "(" after a complete formula', 1, 6),
]


@pytest.mark.parametrize("text, fragment, line, column", BAD)
def test_messages(text, fragment, line, column):
    with pytest.raises(LtlSyntaxError) as info:
        parse_ltl(text)
    e = info.value
    assert fragment in e.reason
    assert (e.line, e.column) == (line, column)
    assert isinstance(e, PmcKitError) and isinstance(e, ValueError)
    # the context shows the offending line and a caret under the column
    src_line, caret = e.context.split("\n")
    assert caret.index("^") - 2 == column - 1
    expected_src = text.splitlines()[line - 1] if text.splitlines() else ""
    assert src_line[2:] == expected_src.replace("\t", " ")


@pytest.mark.parametrize("text, fragment, line, column", BAD)
def test_cli_exit_code_and_no_traceback(text, fragment, line, column):
    r = CliRunner().invoke(main, ["ltl", text])
    assert r.exit_code == 2, r.output
    assert r.output.startswith("error: ")
    assert f"line {line}, column {column}" in r.output
    assert fragment in r.output
    assert "Traceback" not in r.output
    assert r.output.rstrip().endswith("^")


def test_table_is_large_enough():
    assert len(BAD) >= 15


def test_real_process_prints_no_traceback():
    r = subprocess.run([sys.executable, "-m", "pmc_kit.cli", "ltl", "F(a &"],
                       capture_output=True, text=True)
    assert r.returncode == 2
    assert r.stdout == ""
    assert r.stderr.startswith("error: line 1, column 6: missing right operand")
    assert "Traceback" not in r.stderr


def test_file_errors_name_the_file_line(tmp_path):
    p = tmp_path / "tasks.ltl"
    p.write_text("F a\n# comment\nG(a -> \n", encoding="utf-8")
    r = CliRunner().invoke(main, ["ltl", "-F", str(p)])
    assert r.exit_code == 2
    assert r.output.startswith(f"error: {p}: line 3, column 7: missing right operand")
    assert r.output.splitlines()[1] == "  G(a -> "
    # nothing printed for the good first line: the file is checked as a whole
    assert "F a" not in r.output
