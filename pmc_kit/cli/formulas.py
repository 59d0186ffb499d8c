"""``pmckit ltl`` and ``pmckit translate``: formulas and their automata."""

from __future__ import annotations

from typing import TYPE_CHECKING

import click

from ..errors import OptionError
from .options import POSITIVE, output
from .printing import Progress

if TYPE_CHECKING:  # pragma: no cover
    from ..ltl import Formula

__all__ = ["ltl_cmd", "translate_cmd", "parse_all"]


@click.command("ltl")
@click.argument("formula", required=False)
@click.option("-F", "--file", "file", type=click.Path(exists=True, dir_okay=False),
              help="Read one formula per line from FILE (blank lines and # comments skipped).")
@click.option("--nnf", is_flag=True, help="Print the negation normal form.")
@click.option("--simplify", "simp", is_flag=True, help="Apply the cheap LTL simplifications.")
@click.option("--format", "fmt", type=click.Choice(["spot", "prism", "latex"]),
              default="spot", show_default=True, help="Output syntax.")
def ltl_cmd(formula: str | None, file: str | None, nnf: bool, simp: bool, fmt: str) -> None:
    """Parse FORMULA (Spot syntax, or the paper's Unicode) and print it.

    \b
    Examples:
      pmckit ltl "◇(A ∧ ◇T)"                 prints  F(A & F T)
      pmckit ltl --nnf "!(a U G b)"          prints  !a R F !b
      pmckit ltl --format prism "F(A & F T)" prints  F ("A" & (F "T"))
    """
    parsed = [f for f, _text in parse_all(formula, file)]
    if nnf or simp:
        from ..ltl.rewrite import nnf as to_nnf, simplify
    from ..ltl.printing import to_string
    for f in parsed:
        if nnf:
            f = to_nnf(f)
        if simp:
            f = simplify(f)
        click.echo(to_string(f, fmt))


def parse_all(formula: str | None, file: str | None) -> list[tuple["Formula", str]]:
    """Parse the FORMULA argument, or every formula of ``-F FILE`` (one per line).

    All formulas are parsed before any is processed, so a bad line stops the run
    before anything is printed; its error names the file and the file's line.
    """
    from ..errors import LtlSyntaxError
    from ..ltl.parse import parse_ltl

    if (formula is None) == (file is None):
        raise OptionError("give either a FORMULA or -F FILE")
    if formula is not None:
        return [(parse_ltl(formula), formula)]
    from .._io import read_text
    content = read_text(file)  # type: ignore[arg-type]
    out = []
    for i, line in enumerate(content.splitlines(), 1):
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        try:
            out.append((parse_ltl(line), line))
        except LtlSyntaxError as e:
            raise LtlSyntaxError(e.reason, text=content, line=i + e.line - 1, column=e.column,
                                 source=file) from None
    if not out:
        raise OptionError(f"{file} contains no formula")
    return out


@click.command("translate")
@click.argument("formula", required=False)
@click.option("-F", "--file", "file", type=click.Path(exists=True, dir_okay=False),
              help="Translate every formula of FILE (one per line).")
@click.option("--nba", is_flag=True, help="Output the (generalised) Büchi automaton instead.")
@click.option("--dot", is_flag=True, help="Output GraphViz DOT instead of HOA.")
@click.option("--stats", is_flag=True,
              help="Only a line of statistics per formula (states, pairs, edges, seconds).")
@click.option("--json", "as_json", is_flag=True, help="With --stats: one JSON object per line.")
@click.option("-o", "--output", type=output(),
              help="Write the output to FILE (atomically) instead of stdout.")
@click.option("--max-states", type=click.IntRange(min=1), default=None,
              help="Stop with an error when an automaton grows beyond this many states.")
@click.option("--time-limit", type=POSITIVE, default=None, metavar="SECONDS",
              help="Stop with an error when a translation takes longer.")
def translate_cmd(formula, file, nba, dot, stats, as_json, output, max_states, time_limit):
    """Translate LTL to a deterministic Rabin automaton, printed in HOA v1 (as ltl2tgba does).

    \b
    Examples:
      pmckit translate "F(A & F T)"
      pmckit translate --stats "F(a & F(b & F t)) & G F a & G F b & G !c"
      pmckit translate -F tasks.ltl --stats --json
      pmckit translate --dot "G F a" -o gfa.dot
    """
    import json as _json
    import time as _time

    from ..automata import to_dot, to_hoa, translate, translate_nba
    from ..errors import LimitExceeded

    if as_json and not stats:
        raise OptionError("--json goes with --stats")
    items = parse_all(formula, file)
    chunks = []
    for f, text in items:
        prog = Progress(f"translating {text.strip()[:40]}")
        t0 = _time.perf_counter()
        try:
            fn = translate_nba if nba else translate
            aut = fn(f, max_states=max_states, time_limit=time_limit, progress=prog)
        except LimitExceeded as e:
            prog.done()
            raise LimitExceeded(f"{text.strip()}: {e}") from None
        prog.done()
        secs = _time.perf_counter() - t0
        if stats:
            pairs = None if nba else aut.num_pairs
            row = {"formula": str(f), "states": aut.num_states, "pairs": pairs,
                   "edges": aut.num_edges(), "seconds": round(secs, 6)}
            if nba:
                row["acc_sets"] = aut.num_acc
            if as_json:
                chunks.append(_json.dumps(row) + "\n")
            else:
                what = (f"{aut.num_acc} acceptance set{'s' if aut.num_acc != 1 else ''}" if nba
                        else f"{pairs} pair{'s' if pairs != 1 else ''}")
                chunks.append(f"{aut.num_states} states, {what}, {row['edges']} edges, "
                              f"{secs:.3f} s: {f}\n")
        elif dot:
            chunks.append(to_dot(aut))
        else:
            chunks.append(to_hoa(aut))
    text_out = "".join(chunks)
    if output:
        from .._io import atomic_write
        atomic_write(output, text_out)
    else:
        click.echo(text_out, nl=False)
