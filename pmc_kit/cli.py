"""The ``pmckit`` command line.

This is the only module that prints or exits.  Every user mistake arrives here as
a :class:`~pmc_kit.errors.PmcKitError` and is printed as ``error: <message>``
with exit code 2, without a traceback.
"""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING

import click

from . import __version__
from .errors import PmcKitError

if TYPE_CHECKING:  # pragma: no cover
    from .ltl import Formula

__all__ = ["main"]


class _Group(click.Group):
    """A click group that turns pmc_kit errors into ``error: ...`` and exit code 2."""

    def invoke(self, ctx: click.Context):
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
        raise click.UsageError("give either a FORMULA or -F FILE")
    if formula is not None:
        return [(parse_ltl(formula), formula)]
    with open(file, encoding="utf-8") as fh:  # type: ignore[arg-type]
        content = fh.read()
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
        raise click.UsageError(f"{file} contains no formula")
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

    def __call__(self, n: int) -> None:
        now = self._time.monotonic()
        if now - self.start < 1.0 or now - self.last < 0.5:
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
@click.option("-o", "--output", type=click.Path(dir_okay=False, writable=True),
              help="Write the output to FILE (atomically) instead of stdout.")
@click.option("--max-states", type=int, default=None,
              help="Stop with an error when an automaton grows beyond this many states.")
@click.option("--time-limit", type=float, default=None, metavar="SECONDS",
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
        raise click.UsageError("--json goes with --stats")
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
def _load_model(path: str, const: str | None, fix_deadlocks: bool = True):
    """Load a model file; returns (model, build seconds)."""
    import time as _time

    from .errors import ModelError

    t0 = _time.perf_counter()
    if path.endswith((".prism", ".pm", ".nm", ".sm")):
        from .prism import load_prism
        model = load_prism(path, const, fix_deadlocks=fix_deadlocks)
    else:
        raise ModelError(f"{path}: unknown model format (expected a PRISM file: .prism, .pm, .nm)")
    return model, _time.perf_counter() - t0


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
    """Build MODEL and print its type, size, initial states and labels."""
    from .prism import info_dict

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
@click.option("--precision", type=float, default=1e-10, show_default=True,
              help="Guaranteed absolute precision of the value (value iteration).")
@click.option("--method", type=click.Choice(["topological", "optimistic", "interval", "policy"]),
              default="topological", show_default=True,
              help="Topological, optimistic or interval iteration (all sound, with a "
                   "guaranteed bound), or policy iteration (exact linear solves).")
@click.option("--scheduler", "sched_file", type=click.Path(dir_okay=False, writable=True),
              help="Write an optimal scheduler to FILE (JSON, or CSV if FILE ends in .csv).")
@click.option("--storm", is_flag=True, help="Cross-check the value with Storm (stormpy).")
@click.option("--storm-timeout", type=float, default=300.0, show_default=True)
@click.option("--json", "as_json", is_flag=True, help="One JSON object.")
def check_cmd(model, formula, const, props_file, direction, aps, precision, method, sched_file,
              storm, storm_timeout, as_json):
    """The probability that MODEL satisfies FORMULA.

    FORMULA is LTL in Spot syntax over MODEL's labels, or a PRISM property whose atoms
    are labels or PRISM expressions (Pmax=?, Pmin=?, P=?, P>=0.9 [...]).

    \b
    Examples:
      pmckit check models/grid10.prism "F(A & F T)"
      pmckit check models/grid10.prism "F near" --ap "near=x<=1 & y>=8"
      pmckit check models/grid10.prism 'Pmax=? [ !"C" U (x=2 & y=7) ]' --storm
      pmckit check models/grid10.prism --props models/grid10.props --json
    """
    import time as _time

    from .checker.ltl import check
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
    m, t_build = _load_model(model, const)
    labels = _ap_labels(m, aps)
    maximize = direction != "min"
    res = check(m, phi, maximize=maximize, method=method, precision=precision,
                scheduler=sched_file is not None, labels=labels)
    if sched_file:
        from .checker.policy import write_scheduler
        write_scheduler(sched_file, res.product, res.scheduler, formula=str(phi))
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
        if st["error"] and st["value"] is None:
            click.echo(f"storm:       not available: {st['error']}")
        else:
            click.echo(f"storm:       {st['value']:.10g} (difference {st['difference']:.1e}, "
                       f"{st['method']}, Storm's build+check {st['seconds']:.3f} s)")


def _check_properties(model, formula, props_file, const, aps, precision, method, sched_file,
                      storm, storm_timeout, as_json):
    """``pmckit check MODEL 'Pmax=? [...]'`` and ``pmckit check MODEL --props FILE``:
    PRISM properties, all checked on one build of the model."""
    import time as _time
    from pathlib import Path

    from .checker.ltl import check
    from .errors import ModelError
    from .prism import build_model, parse_prism, parse_properties, property_labels
    from .prism.props import split_constants

    t_start = _time.perf_counter()
    if not model.endswith((".prism", ".pm", ".nm", ".sm")):
        raise ModelError(f"{model}: PRISM properties need a PRISM model (.prism, .pm, .nm)")
    prog = parse_prism(Path(model).read_text(encoding="utf-8"), source=model)
    model_consts, prop_consts = split_constants(prog, const)
    if props_file is not None:
        text, source = Path(props_file).read_text(encoding="utf-8"), props_file
    else:
        text, source = formula, None
    # parse before building, so that a bad property fails fast
    specs = parse_properties(text, source=source, program=prog, constants=prop_consts)
    if not specs:
        raise ModelError(f"{props_file or 'FORMULA'}: no property to check")
    if sched_file and len(specs) != 1:
        raise ModelError("--scheduler needs a single property")
    t0 = _time.perf_counter()
    m = build_model(prog, model_consts)
    t_build = _time.perf_counter() - t0
    extra = _ap_labels(m, aps)
    const_text = ",".join(f"{k}={v}" for k, v in model_consts.items()) or None
    rows, notes = [], []
    for spec in specs:
        t0 = _time.perf_counter()
        labels = property_labels(spec, m, prog, model_consts, extra_labels=extra)
        res = check(m, spec.path, maximize=spec.maximize_for(m), method=method,
                    precision=precision, scheduler=sched_file is not None, labels=labels)
        if sched_file:
            from .checker.policy import write_scheduler
            write_scheduler(sched_file, res.product, res.scheduler, formula=spec.text)
        what = "P" if m.kind == "dtmc" else spec.query
        row = {"name": spec.name, "property": spec.text, "query": what, "value": res.value,
               "bound": res.bound, "method": res.method,
               "result": res.value if spec.is_query else spec.holds(res.initial_values),
               "seconds": round(_time.perf_counter() - t0, 6)}
        if spec.bound is not None:
            row["threshold"] = list(spec.bound)
        notes.append(f" ({res.accuracy})" if res.reach.fallback else "")
        if len(res.initial_values) > 1:
            row["value_max"] = res.value_max
        if storm:
            from .checker.storm import cross_check
            prop = None if extra else spec.storm_query(m.kind)
            row["storm"] = cross_check(res, prism_path=model, constants=const_text, prop=prop,
                                       timeout=storm_timeout)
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
            if st["error"] and st["value"] is None:
                click.echo(f"  storm: not available: {st['error']}")
            else:
                click.echo(f"  storm: {st['value']:.10g} (difference {st['difference']:.1e}, "
                           f"{st['method']})")
    if sched_file:
        click.echo(f"scheduler:   written to {sched_file}")
    click.echo(f"total:       {total:.3f} s")


@main.command("verify")
@_MODEL
@click.argument("formula")
@click.argument("policy", type=click.Path(exists=True, dir_okay=False))
@_CONST
@click.option("--horizon", type=int, default=None,
              help="Also the probability of reaching an accepting automaton state within H steps.")
@click.option("--reward", "reward_name", default=None, metavar="NAME",
              help="Also the expected reward (PRISM reward structure NAME; \"\" for the "
                   "unnamed one) accumulated until an accepting automaton state is reached.")
@click.option("--json", "as_json", is_flag=True, help="One JSON object.")
def verify_cmd(model, formula, policy, const, horizon, reward_name, as_json):
    """Verify a saved POLICY (from `check --scheduler` or `learn -o`) exactly on MODEL."""
    from .checker.policy import read_policy, verify_policy
    from .ltl import parse_ltl

    phi = parse_ltl(formula)
    m, _ = _load_model(model, const)
    rew = _reward_structure(model, m, const, reward_name) if reward_name is not None else None
    pol = read_policy(policy, m)
    r = verify_policy(m, phi, pol, horizon=horizon, reward=rew)
    if as_json:
        d = {"value": r.value, "optimum": r.optimum, "ratio": r.ratio}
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


def _reward_structure(path: str, model, const: str | None, name: str):
    """The reward structure ``name`` of the PRISM file ``path`` evaluated on ``model``."""
    from .errors import ModelError
    from .prism import build_rewards, parse_constants, parse_prism
    with open(path, encoding="utf-8") as fh:
        prog = parse_prism(fh.read(), source=path)
    rewards = build_rewards(prog, model, parse_constants(const))
    if name not in rewards:
        known = ", ".join(repr(k) for k in rewards) or "none"
        raise ModelError(f"{path} has no reward structure {name!r} (it has: {known})")
    return rewards[name]


@main.command("plan")
@_MODEL
@click.argument("formula")
@_CONST
@click.option("--beta", type=float, default=1.0, show_default=True,
              help="Weight of the cycle's cost: minimise cost(prefix) + beta * cost(cycle).")
@click.option("--support", type=click.Choice(["intended", "all"]), default="intended",
              show_default=True,
              help="Plan on each action's most likely successor, or on all its successors.")
@click.option("--json", "as_json", is_flag=True, help="One JSON object.")
@click.option("--dot", "dot_file", type=click.Path(dir_okay=False, writable=True),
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
    m, _ = _load_model(model, const)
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
@click.option("--steps", type=int, default=100_000, show_default=True,
              help="Environment steps of training.")
@click.option("--seed", type=int, default=0, show_default=True)
@click.option("--p1", type=float, default=0.8, show_default=True,
              help="Probability that the sensor reports a labelled region's true label.")
@click.option("--eval-every", type=int, default=None,
              help="Verify the greedy policy every N steps (default: steps/20; 0: only at the end).")
@click.option("--horizon", type=int, default=1000, show_default=True,
              help="Steps per episode (and the horizon of the verified episode success).")
@click.option("-o", "--output", type=click.Path(dir_okay=False, writable=True),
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
    m, _ = _load_model(model, const)
    from .checker.product import state_letters
    state_letters(m, phi.aps())

    def progress(step, row):
        if not quiet:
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
@click.option("--workers", type=int, default=None, help="Parallel workers (default: CPU count).")
@click.option("-o", "--out", "out_dir", type=click.Path(file_okay=False), default="results",
              show_default=True, help="Folder for CSV/JSON results and PNG plots.")
@click.option("--methods", default=None, help="Comma-separated subset of the config's methods.")
@click.option("--seeds", default=None, help="Comma-separated seeds (overrides the config).")
@click.option("--steps", type=int, default=None, help="Training steps (overrides the config).")
def experiment_cmd(config, backend, workers, out_dir, methods, seeds, steps):
    """Run the methods x seeds of a TOML CONFIG; write results and learning-curve plots."""
    from .rl.experiment import run_experiment

    ms = [x.strip() for x in methods.split(",") if x.strip()] if methods else None
    ss = [int(x) for x in seeds.split(",") if x.strip()] if seeds else None
    summary = run_experiment(config, backend=backend, workers=workers, out_dir=out_dir,
                             progress=True, methods=ms, seeds=ss, steps=steps)
    click.echo(f"results in {summary.get('out', out_dir)}")


if __name__ == "__main__":  # pragma: no cover
    main()
