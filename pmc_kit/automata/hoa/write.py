"""HOA v1 (Hanoi Omega-Automata format) writer.

:func:`to_hoa` writes a :class:`~pmc_kit.automata.dra.DRA` as ``acc-name: Rabin k``
with ``Acceptance: 2k (Fin(0)&Inf(1))|(Fin(2)&Inf(3))|...`` and state-based
acceptance (the marks of :func:`~pmc_kit.automata.acceptance.rabin_marks`), and an
:class:`~pmc_kit.automata.nba.NBA` as a transition-based generalised Büchi automaton.
"""

from __future__ import annotations

from ..acceptance import rabin_marks
from ..alphabet import guard_to_text
from ..dra import DRA
from ..nba import NBA

__all__ = ["to_hoa"]


def _quote(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _label(g: int, k: int) -> str:
    return guard_to_text(g, k, None, and_="&", or_=" | ", not_="!", true="t", false="f")


def to_hoa(aut, *, name: str | None = None, tool: str = "pmc_kit") -> str:
    """Print an automaton in HOA v1 (read back by Spot, Owl and :func:`parse_hoa`).

    A :class:`DRA` is written with state-based acceptance ``Rabin n`` (pair ``i`` is
    ``Fin(2i) & Inf(2i+1)``), an :class:`NBA` with transition-based generalised
    Büchi acceptance.

    Parameters
    ----------
    aut : DRA or NBA
    name : str, optional
        The ``name:`` header (default: the automaton's name).
    tool : str, default ``"pmc_kit"``
        The ``tool:`` header.

    Returns
    -------
    str
        The HOA text, ending with ``--END--`` and a newline.

    Examples
    --------
    >>> from pmc_kit.automata import parse_hoa, to_hoa, translate
    >>> text = to_hoa(translate("G F a"))
    >>> print(text.splitlines()[5:8])
    ['AP: 1 "a"', 'acc-name: Rabin 1', 'Acceptance: 2 (Fin(0)&Inf(1))']
    >>> parse_hoa(text).accepts([], [{"a"}, set()])
    True
    """
    if isinstance(aut, DRA):
        return _dra_to_hoa(aut, name, tool)
    if isinstance(aut, NBA):
        return _nba_to_hoa(aut, name, tool)
    raise TypeError(f"cannot write {type(aut).__name__} as HOA")


def _header(n, starts, aps, tool, name):
    out = ["HOA: v1", f"tool: {_quote(tool)}"]
    if name:
        out.append(f"name: {_quote(name)}")
    out.append(f"States: {n}")
    for s in starts:
        out.append(f"Start: {s}")
    out.append(f"AP: {len(aps)}" + "".join(" " + _quote(a) for a in aps))
    return out


def _dra_to_hoa(d: DRA, name, tool) -> str:
    p = d.num_pairs
    k = len(d.aps)
    out = _header(d.num_states, [d.init], d.aps, tool, name or d.name)
    out.append(f"acc-name: Rabin {p}")
    if p == 0:
        out.append("Acceptance: 0 f")
    else:
        cond = "|".join(f"(Fin({2 * i})&Inf({2 * i + 1}))" for i in range(p))
        out.append(f"Acceptance: {2 * p} {cond}")
    out.append("properties: trans-labels explicit-labels state-acc complete deterministic")
    out.append("--BODY--")
    L = d.num_letters
    marks = rabin_marks(d)
    for q in range(d.num_states):
        sets = sorted(marks[q])
        acc = (" {" + " ".join(map(str, sets)) + "}") if sets else ""
        out.append(f"State: {q}{acc}")
        row = d.delta[q].tolist()
        guards: dict[int, int] = {}
        for l in range(L):
            guards[row[l]] = guards.get(row[l], 0) | (1 << l)
        for dst in sorted(guards):
            out.append(f"[{_label(guards[dst], k)}] {dst}")
    out.append("--END--")
    return "\n".join(out) + "\n"


def _nba_to_hoa(a: NBA, name, tool) -> str:
    k = len(a.aps)
    m = a.num_acc
    out = _header(a.num_states, list(a.init), a.aps, tool, name or a.name)
    if m == 0:
        out.append("acc-name: all")
        out.append("Acceptance: 0 t")
    elif m == 1:
        out.append("acc-name: Buchi")
        out.append("Acceptance: 1 Inf(0)")
    else:
        out.append(f"acc-name: generalized-Buchi {m}")
        out.append(f"Acceptance: {m} " + "&".join(f"Inf({i})" for i in range(m)))
    props = ["trans-labels", "explicit-labels", "trans-acc"]
    if a.is_deterministic():
        props.append("deterministic")
    out.append("properties: " + " ".join(props))
    out.append("--BODY--")
    for q in range(a.num_states):
        out.append(f"State: {q}")
        for g, dst, acc in a.edges[q]:
            sets = [str(i) for i in range(m) if (acc >> i) & 1]
            accs = (" {" + " ".join(sets) + "}") if sets else ""
            out.append(f"[{_label(g, k)}] {dst}{accs}")
    out.append("--END--")
    return "\n".join(out) + "\n"
