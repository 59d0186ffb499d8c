"""GraphViz DOT output for automata."""

from __future__ import annotations

from .alphabet import guard_to_text
from .dra import DRA
from .nba import NBA

__all__ = ["to_dot"]


def _esc(s: str) -> str:
    return s.replace("\\", "\\\\").replace('"', '\\"')


def to_dot(aut, *, name: str | None = None) -> str:
    """Draw an automaton as GraphViz DOT text.

    A :class:`DRA` shows its Rabin marks per state (``-i`` for ``Fin_i``, ``+i``
    for ``Inf_i``), an :class:`NBA` its acceptance sets on the edges; edges are
    labelled with Boolean guards over the propositions.

    Parameters
    ----------
    aut : DRA or NBA
    name : str, optional
        The graph's name (default: the automaton's name).

    Returns
    -------
    str

    Examples
    --------
    >>> from pmc_kit.automata import to_dot, translate
    >>> dot = to_dot(translate("F a"))
    >>> dot.splitlines()[0], "0 -> 1" in dot
    ('digraph "F a" {', True)
    """
    lines = [f'digraph "{_esc(name or getattr(aut, "name", None) or "automaton")}" {{',
             "  rankdir=LR;", '  node [shape=circle, fontname="Helvetica"];',
             '  edge [fontname="Helvetica"];', '  I [label="", shape=none, width=0];']
    k = len(aut.aps)
    names = list(aut.aps)

    def lab(g):
        return guard_to_text(g, k, names, and_=" & ", or_=" | ", not_="!", true="true",
                             false="false")
    if isinstance(aut, DRA):
        lines.insert(1, f'  label="Rabin pairs: {aut.num_pairs}  (Fin i = -i, Inf i = +i)";')
        for q in range(aut.num_states):
            marks = []
            for i in range(aut.num_pairs):
                if aut.fin[i, q]:
                    marks.append(f"-{i}")
                if aut.inf[i, q]:
                    marks.append(f"+{i}")
            lbl = str(q) + (("\\n" + " ".join(marks)) if marks else "")
            lines.append(f'  {q} [label="{lbl}"];')
        lines.append(f"  I -> {aut.init};")
        for q in range(aut.num_states):
            guards: dict[int, int] = {}
            for l, d in enumerate(aut.delta[q].tolist()):
                guards[d] = guards.get(d, 0) | (1 << l)
            for d in sorted(guards):
                lines.append(f'  {q} -> {d} [label="{_esc(lab(guards[d]))}"];')
    elif isinstance(aut, NBA):
        lines.insert(1, f'  label="generalised Büchi, {aut.num_acc} sets";')
        for q in range(aut.num_states):
            lines.append(f'  {q} [label="{q}"];')
        for i in aut.init:
            lines.append(f"  I -> {i};")
        for q in range(aut.num_states):
            for g, d, a in aut.edges[q]:
                sets = [str(j) for j in range(aut.num_acc) if (a >> j) & 1]
                extra = (" {" + ",".join(sets) + "}") if sets else ""
                lines.append(f'  {q} -> {d} [label="{_esc(lab(g))}{extra}"];')
    else:
        raise TypeError(f"cannot draw {type(aut).__name__}")
    lines.append("}")
    return "\n".join(lines) + "\n"
