"""The ``pmckit`` command line.

This is the only module that prints or exits.  Every user mistake arrives here as
a :class:`~pmc_kit.errors.PmcKitError`, or as one of click's usage errors (missing
argument, bad option value, unknown option), and is printed as ``error: <message>``
with exit code 2, without a traceback.  Warnings of pmc_kit (:class:`~pmc_kit.errors.
PmcKitWarning`) are printed as ``warning: <message>``.  Progress lines go to stderr
only when it is a terminal.
"""

from __future__ import annotations

import math
import sys
import warnings
from typing import TYPE_CHECKING

import click

from . import __version__
from ._io import check_output_dir, check_output_file
from ._typing import DEFAULT_METHOD, METHODS
from ._values import comma_list
from .errors import OptionError, PmcKitError, PmcKitWarning

if TYPE_CHECKING:  # pragma: no cover
    from .ltl import Formula

__all__ = ["main"]


def _usage_message(e: click.ClickException) -> str:
    """One of click's errors as ``error: ...`` (click's wording, our style), plus the
    command's usage line when the problem is the shape of the command line."""
    msg = e.format_message().strip().rstrip(".")
    msg = msg[:1].lower() + msg[1:]
    out = f"error: {msg}"
    ctx = getattr(e, "ctx", None)
    if ctx is None:
        return out
    if isinstance(e, getattr(click.exceptions, "NoSuchCommand", ())) and \
            isinstance(ctx.command, click.Group) and not getattr(e, "possibilities", None):
        out += "\ncommands: " + ", ".join(ctx.command.list_commands(ctx))
    elif isinstance(e, (click.MissingParameter, click.NoSuchOption)) or type(e) is click.UsageError:
        out += "\n" + ctx.get_usage().replace("Usage:", "usage:", 1)
    return out


def _show_warning(message, category, filename, lineno, file=None, line=None, *, _orig):
    if issubclass(category, PmcKitWarning):
        click.echo(f"warning: {message}", err=True)
    else:  # pragma: no cover - warnings of other libraries keep their format
        _orig(message, category, filename, lineno, file, line)


def _interactive() -> bool:
    """Whether progress lines may be shown: stderr is a terminal."""
    err = sys.stderr
    try:
        return bool(err is not None and err.isatty())
    except (AttributeError, ValueError):
        return False


class _Group(click.Group):
    """A click group that turns pmc_kit errors and click's usage errors into
    ``error: ...`` and exit code 2, and pmc_kit warnings into ``warning: ...``."""

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True, **extra):
        if not standalone_mode:
            return super().main(args, prog_name, complete_var, standalone_mode, **extra)
        try:
            rv = super().main(args, prog_name, complete_var, False, **extra)
        except getattr(click.exceptions, "NoArgsIsHelpError", ()) as e:  # plain `pmckit`
            e.show()
            sys.exit(e.exit_code)
        except click.ClickException as e:
            click.echo(_usage_message(e), err=True)
            sys.exit(2)
        except click.Abort:
            click.echo("error: interrupted", err=True)
            sys.exit(130)
        sys.exit(rv if isinstance(rv, int) else 0)

    def invoke(self, ctx: click.Context):
        with warnings.catch_warnings():
            warnings.simplefilter("default", PmcKitWarning)
            orig = warnings.showwarning
            warnings.showwarning = lambda *a, **k: _show_warning(*a, **k, _orig=orig)
            try:
                return super().invoke(ctx)
            except PmcKitError as e:
                click.echo(f"error: {e}", err=True)
                sys.exit(2)
            except KeyboardInterrupt:
                click.echo("error: interrupted", err=True)
                sys.exit(130)
            except BrokenPipeError:  # e.g. `pmckit ... | head`
                sys.exit(0)


# -- option types: values are checked while the command line is read ---------------
class _Finite(click.FloatRange):
    """A finite float (not nan or inf), optionally within a range."""

    name = "number"

    def convert(self, value, param, ctx):
        v = click.FLOAT.convert(value, param, ctx)
        if not math.isfinite(v):
            self.fail(f"{value!r} is not a finite number", param, ctx)
        return super().convert(v, param, ctx)


class _Checked(click.ParamType):
    """A value checked by a pmc_kit function; its ValueError is reported for the option."""

    def __init__(self, name: str, check):
        self.name, self.check = name, check

    def convert(self, value, param, ctx):
        if not isinstance(value, str):
            return value
        try:
            return self.check(value)
        except ValueError as e:
            self.fail(str(e), param, ctx)


def _output(folder: bool = False) -> _Checked:
    """An output file (or folder), checked for writability before the command runs;
    the files themselves are written atomically at the end."""
    check = check_output_dir if folder else check_output_file

    def checked(value: str) -> str:
        check(value)
        return value
    return _Checked("folder" if folder else "file", checked)


_SEEDS = _Checked("INT,...", lambda v: comma_list(v, low=0))


_POSITIVE = _Finite(min=0.0, min_open=True)


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, "-V", "--version", prog_name="pmckit",
                      message="%(prog)s %(version)s")
def main() -> None:
    """pmc_kit: LTL planning, model checking and imitative learning for robots."""
    from ._memory import keep_freed_memory
    keep_freed_memory()


@main.command("ltl")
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
    from .ltl import nnf as to_nnf, simplify, to_string

    parsed = [f for f, _text in _parse_all(formula, file)]
    for f in parsed:
        if nnf:
            f = to_nnf(f)
        if simp:
            f = simplify(f)
        click.echo(to_string(f, fmt))


def _parse_all(formula: str | None, file: str | None) -> list[tuple["Formula", str]]:
    """Parse the FORMULA argument, or every formula of ``-F FILE`` (one per line).

    All formulas are parsed before any is processed, so a bad line stops the run
    before anything is printed; its error names the file and the file's line.
    """
    from .errors import LtlSyntaxError
    from .ltl import parse_ltl

    if (formula is None) == (file is None):
        raise OptionError("give either a FORMULA or -F FILE")
    if formula is not None:
        return [(parse_ltl(formula), formula)]
    from ._io import read_text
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



# -- automata --------------------------------------------------------------------
class _Progress:
    """Throttled progress on stderr for long translations (shown after one second)."""

    def __init__(self, label: str):
        import time as _time
        self._time = _time
        self.label = label
        self.start = _time.monotonic()
        self.last = self.start
        self.shown = False
        self.enabled = _interactive()

    def __call__(self, n: int) -> None:
        now = self._time.monotonic()
        if not self.enabled or now - self.start < 1.0 or now - self.last < 0.5:
            return
        self.last = now
        self.shown = True
        click.echo(f"\r{self.label}: {n} states explored, {now - self.start:.1f} s", err=True,
                   nl=False)

    def done(self) -> None:
        if self.shown:
            click.echo("", err=True)


@main.command("translate")
@click.argument("formula", required=False)
@click.option("-F", "--file", "file", type=click.Path(exists=True, dir_okay=False),
              help="Translate every formula of FILE (one per line).")
@click.option("--nba", is_flag=True, help="Output the (generalised) Büchi automaton instead.")
@click.option("--dot", is_flag=True, help="Output GraphViz DOT instead of HOA.")
@click.option("--stats", is_flag=True,
              help="Only a line of statistics per formula (states, pairs, edges, seconds).")
@click.option("--json", "as_json", is_flag=True, help="With --stats: one JSON object per line.")
@click.option("-o", "--output", type=_output(),
              help="Write the output to FILE (atomically) instead of stdout.")
@click.option("--max-states", type=click.IntRange(min=1), default=None,
              help="Stop with an error when an automaton grows beyond this many states.")
@click.option("--time-limit", type=_POSITIVE, default=None, metavar="SECONDS",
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

    from .automata import to_dot, to_hoa, translate, translate_nba
    from .errors import LimitExceeded

    if as_json and not stats:
        raise OptionError("--json goes with --stats")
    items = _parse_all(formula, file)
    chunks = []
    for f, text in items:
        prog = _Progress(f"translating {text.strip()[:40]}")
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
        from ._io import atomic_write
        atomic_write(output, text_out)
    else:
        click.echo(text_out, nl=False)


# -- models ----------------------------------------------------------------------
def _read_program(path: str):
    """Parse a PRISM model file."""
    from ._io import read_text
    from .errors import ModelError
    from .prism import parse_prism

    if not path.endswith((".prism", ".pm", ".nm", ".sm")):
        raise ModelError(f"{path}: unknown model format (expected a PRISM file: .prism, .pm, .nm)")
    return parse_prism(read_text(path), source=path)


def _load_model(path: str, const: str | None, fix_deadlocks: bool = True):
    """Load a model file; returns (model, build seconds)."""
    import time as _time

    from .prism import build_model

    t0 = _time.perf_counter()
    model = build_model(_read_program(path), const, fix_deadlocks=fix_deadlocks)
    return model, _time.perf_counter() - t0


def _has_range(const: str | None) -> bool:
    from .prism.constants import has_range
    return has_range(const)


def _one_value(const: str | None, what: str) -> str | None:
    """Refuse a range of constant values where one run is meant (``what``)."""
    from .prism.constants import refuse_ranges
    return refuse_ranges(const, what)


def _print_sweep(model: str, what: str, rows: list, names, as_json: bool, **extra) -> None:
    """The rows of a run over ranges of constants: a table, or one JSON object."""
    from .checker.sweep import sweep_table
    if as_json:
        _json_out({"model": model, **extra, "constants": list(names), "rows": rows})
        return
    click.echo(f"model:       {model}")
    if what:
        click.echo(what)
    click.echo(sweep_table(rows, names), nl=False)


def _json_out(obj) -> None:
    import json
    click.echo(json.dumps(obj, indent=None, sort_keys=False))


_CONST = click.option("--const", "const", metavar="N=V,...",
                      help="Values of undefined PRISM constants, e.g. --const N=10,p=0.3.")
_MODEL = click.argument("model", type=click.Path(exists=True, dir_okay=False))


@main.command("info")
@_MODEL
@_CONST
@click.option("--json", "as_json", is_flag=True, help="One JSON object.")
@click.option("--no-fix-deadlocks", is_flag=True,
              help="Fail on deadlock states instead of adding self-loops.")
def info_cmd(model: str, const: str | None, as_json: bool, no_fix_deadlocks: bool) -> None:
    """Build MODEL and print its type, size, initial states and labels.

    With a range of constant values (--const N=2:6), one line per combination."""
    from .prism import info_dict

    if _has_range(const):
        from .checker.sweep import info_sweep, info_table
        from .prism import constant_sweep
        prog = _read_program(model)
        sweep = constant_sweep(const, prog)
        rows = info_sweep(prog, sweep, fix_deadlocks=not no_fix_deadlocks)
        if as_json:
            _json_out({"model": model, "constants": list(sweep.names), "rows": rows})
        else:
            click.echo(f"model:       {model} ({prog.model_type})")
            click.echo(info_table(rows, sweep.names), nl=False)
        return
    m, secs = _load_model(model, const, not no_fix_deadlocks)
    d = info_dict(m, secs)
    if as_json:
        _json_out(d)
        return
    click.echo(f"model:       {model}")
    click.echo(f"type:        {d['type']}")
    click.echo(f"states:      {d['states']}")
    click.echo(f"choices:     {d['choices']}")
    click.echo(f"transitions: {d['transitions']}")
    init = d["initial"]
    shown = ", ".join(m.state_name(s) for s in init[:5]) + (", ..." if len(init) > 5 else "")
    click.echo(f"initial:     {len(init)} ({shown})")
    click.echo("labels:      " + (", ".join(f"{k} ({v})" for k, v in d["labels"].items()) or "none"))
    click.echo(f"build time:  {secs:.3f} s")


def _ap_labels(model, specs: tuple[str, ...]):
    """``--ap NAME=EXPR`` definitions as label masks over the model's states."""
    from .errors import ModelError
    if not specs:
        return None
    from .prism import label_mask
    out = {}
    for spec in specs:
        if "=" not in spec:
            raise ModelError(f"--ap {spec!r}: expected NAME=EXPRESSION, e.g. --ap 'near=x<=2'")
        name, expr = spec.split("=", 1)
        name = name.strip()
        if not name:
            raise ModelError(f"--ap {spec!r}: the proposition needs a name")
        out[name] = label_mask(model, expr)
    return out


@main.command("check")
@_MODEL
@click.argument("formula", required=False)
@_CONST
@click.option("--props", "props_file", type=click.Path(exists=True, dir_okay=False),
              help="Check every property of a PRISM properties file (the model is built once).")
@click.option("--max", "direction", flag_value="max", default=True, help="Pmax (default).")
@click.option("--min", "direction", flag_value="min", help="Pmin.")
@click.option("--ap", "aps", multiple=True, metavar="NAME=EXPR",
              help="Define a proposition by a PRISM expression, e.g. --ap 'near=x<=2'.")
@click.option("--precision", type=_POSITIVE, default=1e-10, show_default=True,
              help="Guaranteed absolute precision of the value (value iteration).")
@click.option("--method", type=click.Choice(METHODS),
              default=DEFAULT_METHOD, show_default=True,
              help="Topological, optimistic or interval iteration (all sound, with a "
                   "guaranteed bound), or policy iteration (exact linear solves).")
@click.option("--scheduler", "sched_file", type=_output(),
              help="Write an optimal scheduler to FILE (JSON, or CSV if FILE ends in .csv).")
@click.option("--storm", is_flag=True, help="Cross-check the value with Storm (stormpy).")
@click.option("--storm-timeout", type=_POSITIVE, default=300.0, show_default=True,
              metavar="SECONDS", help="Time limit of each Storm run.")
@click.option("--json", "as_json", is_flag=True, help="One JSON object.")
def check_cmd(model, formula, const, props_file, direction, aps, precision, method, sched_file,
              storm, storm_timeout, as_json):
    """The probability that MODEL satisfies FORMULA.

    FORMULA is LTL in Spot syntax over MODEL's labels, or a PRISM property whose atoms
    are labels or PRISM expressions (Pmax=?, Pmin=?, P=?, P>=0.9 [...]).  With ranges
    of constant values (--const N=2:6,p=0.1:0.1:0.5) it runs once per combination and
    prints a table.

    \b
    Examples:
      pmckit check models/grid10.prism "F(A & F T)"
      pmckit check models/grid10.prism "F near" --ap "near=x<=1 & y>=8"
      pmckit check models/grid10.prism 'Pmax=? [ !"C" U (x=2 & y=7) ]' --storm
      pmckit check models/grid10.prism --props models/grid10.props --json
    """
    import time as _time

    from .checker.ltl_check import check
    from .errors import ModelError
    from .ltl import parse_ltl, to_prism
    from .prism import is_property

    if props_file is not None or (formula is not None and is_property(formula)):
        if props_file is not None and formula is not None:
            raise ModelError("give either FORMULA or --props FILE, not both")
        _check_properties(model, formula, props_file, const, aps, precision, method,
                          sched_file, storm, storm_timeout, as_json)
        return
    if formula is None:
        raise ModelError("missing FORMULA (an LTL formula or a PRISM property), or --props FILE")
    t_start = _time.perf_counter()
    phi = parse_ltl(formula)
    maximize = direction != "min"
    if _has_range(const):
        from .checker.sweep import check_sweep
        from .prism import constant_sweep
        if sched_file:
            _one_value(const, "--scheduler")
        prog = _read_program(model)
        sweep = constant_sweep(const, prog)
        rows = check_sweep(prog, sweep, formula=phi, maximize=maximize, method=method,
                           precision=precision, extra_labels=lambda m: _ap_labels(m, aps),
                           prism_path=model if storm else None, storm_timeout=storm_timeout)
        _print_sweep(model, f"formula:     {phi}", rows, sweep.names, as_json, formula=str(phi))
        return
    m, t_build = _load_model(model, const)
    labels = _ap_labels(m, aps)
    res = check(m, phi, maximize=maximize, method=method, precision=precision,
                scheduler=sched_file is not None, labels=labels)
    if sched_file:
        from .checker.policy import write_scheduler
        write_scheduler(sched_file, res.product, res.scheduler, formula=str(phi),
                        query="P" if m.kind == "dtmc" else ("Pmax" if maximize else "Pmin"))
    total = _time.perf_counter() - t_start
    secs = {"build": t_build, **res.seconds}
    secs["total"] = total
    st = None
    if storm:
        from .checker.storm import cross_check
        kind = "P=?" if m.kind == "dtmc" else ("Pmax=?" if maximize else "Pmin=?")
        prop = None if labels else f"{kind} [ {to_prism(phi)} ]"
        st = cross_check(res, prism_path=model, constants=const, prop=prop,
                         timeout=storm_timeout)
    sizes = res.sizes()
    what = "P" if m.kind == "dtmc" else ("Pmax" if maximize else "Pmin")
    if as_json:
        d = {"value": res.value, "bound": res.bound, "model": sizes["model"],
             "automaton": sizes["automaton"], "product": sizes["product"],
             "accepting_components": sizes["accepting_components"],
             "seconds": {k: round(v, 6) for k, v in secs.items()}, "query": what,
             "method": res.method}
        if len(res.initial_values) > 1:
            d["value_max"] = res.value_max
        if st is not None:
            d["storm"] = st
        _json_out(d)
        return
    mo, au, pr = sizes["model"], sizes["automaton"], sizes["product"]
    click.echo(f"model:       {model} ({m.kind}): {mo['states']} states, {mo['choices']} choices, "
               f"{mo['transitions']} transitions   [{secs['build']:.3f} s]")
    click.echo(f"formula:     {phi}")
    click.echo(f"automaton:   {au['states']} states, {au['pairs']} Rabin pair"
               f"{'s' if au['pairs'] != 1 else ''}"
               f"{' (of the negation)' if what == 'Pmin' else ''}   [{secs['translate']:.3f} s]")
    click.echo(f"product:     {pr['states']} states, {pr['choices']} choices   "
               f"[{secs['product']:.3f} s]")
    k = sizes["accepting_components"]
    kind = ("bottom SCC" if m.kind == "dtmc" else "end component") + ("s" if k != 1 else "")
    click.echo(f"accepting:   {k} {kind}   [{secs['mec']:.3f} s]")
    bound = f" ({res.accuracy})"
    if len(res.initial_values) > 1:
        click.echo(f"{what} = {res.value:.10g} .. {res.value_max:.10g} over "
                   f"{len(res.initial_values)} initial states{bound}   [solve {secs['solve']:.3f} s, "
                   f"total {total:.3f} s]")
    else:
        click.echo(f"{what} = {res.value:.10g}{bound}   [solve {secs['solve']:.3f} s, "
                   f"total {total:.3f} s]")
    if sched_file:
        click.echo(f"scheduler:   written to {sched_file}   [{secs['scheduler']:.3f} s]")
    if st is not None:
        from .checker.storm import describe
        click.echo(f"storm:       {describe(st)}")


def _check_properties(model, formula, props_file, const, aps, precision, method, sched_file,
                      storm, storm_timeout, as_json):
    """``pmckit check MODEL 'Pmax=? [...]'`` and ``pmckit check MODEL --props FILE``:
    PRISM properties, all checked on one build of the model."""
    import time as _time

    from ._io import read_text
    from .checker.property import write_property_scheduler
    from .checker.sweep import check_sweep, property_row
    from .errors import ModelError
    from .prism import build_model, constant_sweep
    from .prism.ast import Constant
    from .prism.constants import format_constants
    from .prism.parse import parse_properties_raw
    from .prism.property_ast import RawProperty
    from .prism.props import specs_from_raw

    t_start = _time.perf_counter()
    prog = _read_program(model)
    if props_file is not None:
        text, source = read_text(props_file), props_file
    else:
        text, source = formula, None
    # parse before building, so that a bad property fails fast
    items = parse_properties_raw(text, source=source, program=prog)
    n_props = sum(isinstance(it, RawProperty) for it in items)
    if not n_props:
        raise ModelError(f"{props_file or 'FORMULA'}: no property to check")
    if sched_file and n_props != 1:
        raise ModelError("--scheduler needs a single property")
    sweep = constant_sweep(const, prog, [c for c in items if isinstance(c, Constant)], source)
    if sweep.is_range:
        if sched_file:
            _one_value(const, "--scheduler")
        rows = check_sweep(prog, sweep, items=items, text=text, source=source, method=method,
                           precision=precision, extra_labels=lambda m: _ap_labels(m, aps),
                           prism_path=model if storm else None, storm_timeout=storm_timeout)
        if props_file is None:  # one property: its result in the row itself
            rows = [{**{k: v for k, v in r.items() if k != "properties"}, **r["properties"][0]}
                    for r in rows]
        what = (f"property:    {text.strip()}" if props_file is None
                else f"properties:  {props_file}")
        _print_sweep(model, what, rows, sweep.names, as_json,
                     **({"properties": props_file} if props_file else {}))
        return
    (setting,) = sweep.settings()
    model_consts = {name: setting[name] for name, _ in sweep.model}
    specs = specs_from_raw(items, text, source=source, program=prog, constants=setting)
    t0 = _time.perf_counter()
    m = build_model(prog, model_consts)
    t_build = _time.perf_counter() - t0
    extra = _ap_labels(m, aps)
    storm_args = ({"prism_path": model, "constants": format_constants(model_consts),
                   "timeout": storm_timeout} if storm else None)
    rows, notes = [], []
    for spec in specs:
        row, res = property_row(m, spec, prog, model_consts, method=method, precision=precision,
                                extra_labels=extra, scheduler=sched_file is not None,
                                storm=storm_args)
        if sched_file:
            write_property_scheduler(sched_file, res, spec)
        reach = getattr(res, "reach", None)
        notes.append(f" ({res.accuracy})" if reach is not None and reach.fallback else "")
        rows.append(row)
    total = _time.perf_counter() - t_start
    if as_json:
        mo = {"states": m.num_states, "choices": m.num_choices, "transitions": m.num_transitions}
        if props_file is None:
            d = dict(rows[0])
            d.update({"model": mo, "seconds": {"build": round(t_build, 6),
                                               "total": round(total, 6)}})
        else:
            d = {"model": mo, "properties": rows,
                 "seconds": {"build": round(t_build, 6), "total": round(total, 6)}}
        _json_out(d)
        return
    click.echo(f"model:       {model} ({m.kind}): {m.num_states} states, {m.num_choices} "
               f"choices, {m.num_transitions} transitions   [{t_build:.3f} s]")
    for spec, row, note in zip(specs, rows, notes):
        head = f'"{spec.name}": ' if spec.name else ""
        rng = (f" .. {row['value_max']:.10g} over {len(m.initial)} initial states"
               if "value_max" in row else "")
        bound = note or (f" (± {row['bound']:.1e})" if row["bound"] else "")
        value = f"{row['query']} = {row['value']:.10g}{rng}{bound}"
        if spec.is_query:
            click.echo(f"{head}{spec.text}\n  {value}   [{row['seconds']:.3f} s]")
        else:
            answer = "true" if row["result"] else "false"
            click.echo(f"{head}{spec.text}\n  {answer}  ({value})   [{row['seconds']:.3f} s]")
        st = row.get("storm")
        if st is not None:
            from .checker.storm import describe
            click.echo(f"  storm: {describe(st)}")
    if sched_file:
        click.echo(f"scheduler:   written to {sched_file}")
    click.echo(f"total:       {total:.3f} s")


@main.command("verify")
@_MODEL
@click.argument("formula")
@click.argument("policy", type=click.Path(exists=True, dir_okay=False))
@_CONST
@click.option("--max", "direction", flag_value="max", default=None,
              help="Compare with Pmax (default: the optimum the policy was made for).")
@click.option("--min", "direction", flag_value="min", help="Compare with Pmin.")
@click.option("--ap", "aps", multiple=True, metavar="NAME=EXPR",
              help="Define a proposition by a PRISM expression, e.g. --ap 'near=x<=2'.")
@click.option("--horizon", type=click.IntRange(min=0), default=None,
              help="Also the probability of reaching an accepting automaton state within H steps.")
@click.option("--reward", "reward_name", default=None, metavar="NAME",
              help="Also the expected reward (PRISM reward structure NAME; \"\" for the "
                   "unnamed one) accumulated until an accepting automaton state is reached.")
@click.option("--json", "as_json", is_flag=True, help="One JSON object.")
def verify_cmd(model, formula, policy, const, direction, aps, horizon, reward_name, as_json):
    """The exact probability of FORMULA under a saved POLICY on MODEL, beside the optimum.

    POLICY is a file of `check --scheduler` or `learn -o`; its memory is composed with
    FORMULA's automaton, so a scheduler made for one formula can be verified against
    another.  FORMULA is LTL or a PRISM property (whose direction is the optimum's).
    The optimum is Pmin for a scheduler made for Pmin, else Pmax (--min/--max choose).
    A step-dependent scheduler (of a step-bounded property) is verified against a
    step-bounded property, or an unbounded F, G or U on state formulas (after its last
    switch it keeps its decisions).
    """
    from .checker.policy import memory_labels, read_policy, verify_policy
    from .errors import ModelError
    from .ltl import parse_ltl
    from .prism import is_property

    maximize = None if direction is None else direction == "max"
    const = _one_value(const, "pmckit verify")
    if is_property(formula):
        from .prism import build_model, constant_sweep, property_labels
        from .prism.ast import Constant
        from .prism.parse import parse_properties_raw
        from .prism.property_ast import RawProperty
        from .prism.props import specs_from_raw

        prog = _read_program(model)
        items = parse_properties_raw(formula, program=prog)
        if sum(isinstance(it, RawProperty) for it in items) != 1:
            raise ModelError("FORMULA: verify takes a single property")
        sweep = constant_sweep(const, prog, [c for c in items if isinstance(c, Constant)], None)
        (setting,) = sweep.settings()
        model_consts = {name: setting[name] for name, _ in sweep.model}
        (spec,) = specs_from_raw(items, formula, program=prog, constants=setting)
        m = build_model(prog, model_consts)
        extra = _ap_labels(m, aps)
        labels = dict(extra or {})
        labels.update(property_labels(spec, m, prog, model_consts, extra_labels=extra))
        phi = spec.path
        if maximize is None:
            maximize = spec.maximize_for(m)
    else:
        phi, spec = parse_ltl(formula), None
        m, _ = _load_model(model, const)
        labels = _ap_labels(m, aps)
    from .checker.step_scheduler import is_step_scheduler_file
    if is_step_scheduler_file(policy):
        _verify_steps(m, spec if spec is not None else phi, formula, policy, labels, maximize,
                      horizon, reward_name, as_json)
        return
    rew = _reward_structure(model, m, const, reward_name) if reward_name is not None else None
    pol = read_policy(policy, m)
    r = verify_policy(m, phi, pol, maximize=maximize, horizon=horizon, reward=rew,
                      labels=memory_labels(m, pol, labels))
    if as_json:
        d = {"value": r.value, "optimum": r.optimum, "query": r.query, "ratio": r.ratio,
             "memory": r.how, "product": {"states": r.product.num_states}}
        if horizon is not None:
            d["bounded"] = r.bounded
            d["horizon"] = horizon
        if rew is not None:
            d["expected_reward"] = r.expected_reward
        _json_out(d)
        return
    click.echo(r.summary())
    if rew is not None:
        click.echo(f"expected reward {reward_name!r} until acceptance: {r.expected_reward:.6g}")


def _verify_steps(m, prop, formula, policy, labels, maximize, horizon, reward_name, as_json):
    """``pmckit verify`` of a step-dependent scheduler (see :mod:`.checker.step_verify`)."""
    from .checker.step_verify import verify_step_policy
    from .errors import OptionError
    for opt, given in (("--horizon", horizon is not None), ("--reward", reward_name is not None)):
        if given:
            raise OptionError(f"{opt} does not apply to a step-dependent scheduler ({policy})")
    r = verify_step_policy(m, prop, policy, formula=formula, labels=labels, maximize=maximize)
    if as_json:
        _json_out(r.as_dict())
        return
    click.echo(r.summary())
    if r.note:
        click.echo(f"note: {r.note}")


def _reward_structure(path: str, model, const: str | None, name: str):
    """The reward structure ``name`` of the PRISM file ``path`` evaluated on ``model``."""
    from .errors import ModelError
    from .prism import build_rewards
    rewards = build_rewards(_read_program(path), model, const)
    if name not in rewards:
        known = ", ".join(repr(k) for k in rewards) or "none"
        raise ModelError(f"{path} has no reward structure {name!r} (it has: {known})")
    return rewards[name]


@main.command("plan")
@_MODEL
@click.argument("formula")
@_CONST
@click.option("--beta", type=_Finite(min=0.0), default=1.0, show_default=True,
              help="Weight of the cycle's cost: minimise cost(prefix) + beta * cost(cycle).")
@click.option("--support", type=click.Choice(["intended", "all"]), default="intended",
              show_default=True,
              help="Plan on each action's most likely successor, or on all its successors.")
@click.option("--json", "as_json", is_flag=True, help="One JSON object.")
@click.option("--dot", "dot_file", type=_output(),
              help="Also write the plan on the transition system as a DOT graph.")
def plan_cmd(model, formula, const, beta, support, as_json, dot_file):
    """An optimal accepting run (prefix and cycle) for FORMULA, ignoring motion noise.

    This is the paper's product-based model checker (PMC): it plans on the
    transition system of MODEL (see --support) with the model's labels.
    """
    from .automata import translate
    from .checker.pmc import build_rpa, synthesize
    from .explicit.ts import TransitionSystem
    from .ltl import parse_ltl

    phi = parse_ltl(formula)
    m, _ = _load_model(model, _one_value(const, "pmckit plan"))
    from .checker.product import state_letters
    state_letters(m, phi.aps())  # unknown labels: one clear error before translating
    ts = TransitionSystem.from_mdp(m, support=support)
    dra = translate(phi)
    rpa = build_rpa(ts, dra)
    run = synthesize(rpa, beta=beta)
    pre, cyc = run.steps()
    if dot_file:
        from ._io import atomic_write
        atomic_write(dot_file, _plan_dot(run))
    if as_json:
        _json_out({"prefix": pre, "cycle": cyc, "cost": run.cost,
                   "prefix_cost": run.prefix_cost, "cycle_cost": run.cycle_cost})
        return

    def show(rows):
        for r in rows:
            st = "(" + ", ".join(f"{k}={v}" for k, v in r["state"].items()) + ")"
            click.echo(f"  {st:<20} q={r['dra']:<3} {r['action']}")

    click.echo(f"formula: {phi}   (automaton: {dra.num_states} states, {dra.num_pairs} pairs; "
               f"product: {rpa.num_states} states)")
    click.echo(f"prefix ({len(pre)} steps, cost {run.prefix_cost:g}):")
    show(pre)
    click.echo(f"cycle ({len(cyc)} steps, cost {run.cycle_cost:g}), repeated forever:")
    show(cyc)
    click.echo(f"cost: {run.cost:g} = {run.prefix_cost:g} + {beta:g} * {run.cycle_cost:g}")


def _plan_dot(run) -> str:
    """The plan as a DOT digraph over the regions it visits."""
    ts = run.rpa.ts
    pre, cyc = run.regions()
    lines = ["digraph plan {", "  rankdir=LR;", '  node [shape=circle, fontsize=10];']
    names = {}
    for r in dict.fromkeys(pre + cyc):
        lab = ",".join(n for n in sorted(ts.labels) if ts.labels[n][r] and n not in ("init", "deadlock"))
        names[r] = f"r{r}"
        shape = ', shape=doublecircle' if r == (cyc[0] if cyc else -1) else ""
        text = ts.region_name(r) + (f"\\n{lab}" if lab else "")
        lines.append(f'  r{r} [label="{text}"{shape}];')
    seq = pre + cyc + cyc[:1]
    acts = run.prefix_actions + run.cycle_actions
    for k, (a, b) in enumerate(zip(seq, seq[1:])):
        style = "" if k < len(pre) else ", color=blue"
        lines.append(f'  {names[a]} -> {names[b]} [label="{k}:{ts.input_names[acts[k]]}"{style}];')
    lines.append("}")
    return "\n".join(lines) + "\n"


# -- learning ----------------------------------------------------------------------
_LEARN_METHODS = ("diql", "dqn", "qlearning", "model-based")


@main.command("learn")
@_MODEL
@click.argument("formula")
@_CONST
@click.option("--method", type=click.Choice(_LEARN_METHODS), default="diql", show_default=True)
@click.option("--steps", type=click.IntRange(min=1), default=100_000, show_default=True,
              help="Environment steps of training.")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True)
@click.option("--p1", type=_Finite(min=0.5, max=1.0, min_open=True), default=0.8,
              show_default=True,
              help="Probability that the sensor reports a labelled region's true label "
                   "(in (1/2, 1]).")
@click.option("--eval-every", type=click.IntRange(min=0), default=None,
              help="Verify the greedy policy every N steps (default: steps/20; 0: only at the end).")
@click.option("--horizon", type=click.IntRange(min=1), default=1000, show_default=True,
              help="Steps per episode (and the horizon of the verified episode success).")
@click.option("-o", "--output", type=_output(),
              help="Save the learned policy (JSON, readable by `pmckit verify`).")
@click.option("--quiet", is_flag=True, help="No progress lines.")
def learn_cmd(model, formula, const, method, steps, seed, p1, eval_every, horizon, output, quiet):
    """Learn a policy for FORMULA on MODEL (unknown dynamics, noisy labels) and verify it.

    The greedy policy is verified exactly on the true model at every evaluation point:
    probability of satisfying FORMULA, of reaching an accepting automaton state within
    the horizon, and the expected return, each beside the optimum.
    """
    from .ltl import parse_ltl
    from .rl.experiment import learn

    phi = parse_ltl(formula)
    m, _ = _load_model(model, _one_value(const, "pmckit learn"))
    from .checker.product import state_letters
    state_letters(m, phi.aps())

    def progress(step, row):
        if not quiet and _interactive():
            click.echo(f"step {step:>8}: " + ", ".join(
                f"{k} {v:.4f}" if isinstance(v, float) else f"{k} {v}" for k, v in row.items()
                if k != "step"), err=True)

    res = learn(m, phi, method=method, steps=steps, seed=seed, p1=p1, out=output,
                eval_every=eval_every, horizon=horizon, progress=progress)
    click.echo(res.summary())
    if output:
        click.echo(f"policy written to {output}")


@main.command("experiment")
@click.argument("config", type=click.Path(exists=True, dir_okay=False))
@click.option("--backend", type=click.Choice(["process", "serial", "ray"]), default="process",
              show_default=True, help="Run methods x seeds in parallel processes, serially, or on Ray.")
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="Parallel workers (default: CPU count).")
@click.option("-o", "--out", "out_dir", type=_output(folder=True), default="results",
              show_default=True, help="Folder for CSV/JSON results and PNG plots.")
@click.option("--methods", type=_Checked("NAME,...", lambda v: comma_list(v, choices=_LEARN_METHODS)),
              default=None, help="Comma-separated methods (overrides the config's).")
@click.option("--seeds", type=_SEEDS, default=None,
              help="Comma-separated seeds (overrides the config).")
@click.option("--steps", type=click.IntRange(min=1), default=None,
              help="Training steps (overrides the config).")
def experiment_cmd(config, backend, workers, out_dir, methods, seeds, steps):
    """Run the methods x seeds of a TOML CONFIG; write results and learning-curve plots."""
    from .rl.experiment import run_experiment

    summary = run_experiment(config, backend=backend, workers=workers, out_dir=out_dir,
                             progress=_interactive(), methods=methods, seeds=seeds, steps=steps)
    click.echo(f"results in {summary.get('out', out_dir)}")


if __name__ == "__main__":  # pragma: no cover
    main()
