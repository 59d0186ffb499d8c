"""HOA v1 (Hanoi Omega-Automata format) writer and reader.

Writer: :func:`to_hoa` writes a :class:`~pmc_kit.automata.dra.DRA` as
``acc-name: Rabin k`` with ``Acceptance: 2k (Fin(0)&Inf(1))|(Fin(2)&Inf(3))|...``
and state-based acceptance, and an :class:`~pmc_kit.automata.nba.NBA` as a
transition-based generalised Büchi automaton.

Reader: :func:`parse_hoa` is a hand-written tokenizer and recursive-descent
parser for the HOA v1 syntax (headers, aliases, explicit and implicit
labels, state and transition labels, state- and transition-based
acceptance, any Fin/Inf acceptance condition, nested comments).  A
deterministic automaton whose condition is a positive Boolean combination of
``Fin``/``Inf`` becomes a :class:`DRA` (the condition is put in disjunctive
normal form; a disjunct with several ``Inf`` is degeneralised with a
round-robin counter; transition marks are moved into the target states).  A
nondeterministic automaton with a generalised Büchi condition (a conjunction
of ``Inf``, ``t``) becomes an :class:`NBA`.  Alternating automata and other
conditions on nondeterministic automata raise
:class:`~pmc_kit.errors.UnsupportedError`; malformed input raises
:class:`~pmc_kit.errors.HoaSyntaxError` with the line and column.
"""

from __future__ import annotations

import itertools
import re
from typing import Sequence

import numpy as np

from ..errors import HoaSyntaxError, UnsupportedError
from .alphabet import MAX_APS, ap_guard, full_guard, guard_to_text
from .boolean import advance_counters, dnf as _dnf
from .dra import DRA
from .nba import NBA

__all__ = ["to_hoa", "parse_hoa", "HoaAutomaton", "read_hoa"]


# ===================================================================== writer
def _quote(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _label(g: int, k: int) -> str:
    return guard_to_text(g, k, None, and_="&", or_=" | ", not_="!", true="t", false="f")


def to_hoa(aut, *, name: str | None = None, tool: str = "pmc_kit") -> str:
    """The HOA v1 text of a :class:`DRA` or an :class:`NBA`."""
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
    for q in range(d.num_states):
        sets = []
        for i in range(p):
            if d.fin[i, q]:
                sets.append(2 * i)
            if d.inf[i, q]:
                sets.append(2 * i + 1)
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
    if a.num_states == 0:
        # HOA needs at least a consistent header; an empty automaton has no Start
        pass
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


# ===================================================================== reader
_TOKEN_RE = re.compile(r"""
    (?P<ws>[ \t\r\n]+)
  | (?P<comment>/\*)
  | (?P<body>--BODY--)
  | (?P<end>--END--)
  | (?P<abort>--ABORT--)
  | (?P<header>[A-Za-z_][A-Za-z0-9_-]*:)
  | (?P<string>")
  | (?P<int>[0-9]+)
  | (?P<alias>@[A-Za-z0-9_-]+)
  | (?P<ident>[A-Za-z_][A-Za-z0-9_-]*)
  | (?P<punct>[\[\]{}()!&|])
""", re.VERBOSE)


class _Tok:
    __slots__ = ("kind", "value", "line", "col")

    def __init__(self, kind, value, line, col):
        self.kind, self.value, self.line, self.col = kind, value, line, col

    def __repr__(self):
        return f"{self.kind}:{self.value!r}@{self.line}:{self.col}"


def _tokenize(text: str) -> list[_Tok]:
    toks = []
    pos, line, col = 0, 1, 1
    n = len(text)

    def advance(s: str):
        nonlocal line, col
        nl = s.count("\n")
        if nl:
            line += nl
            col = len(s) - s.rfind("\n")
        else:
            col += len(s)

    def err(msg, l=None, c=None):
        raise HoaSyntaxError(msg, text=text, line=l or line, column=c or col)

    while pos < n:
        m = _TOKEN_RE.match(text, pos)
        if not m:
            err(f"unexpected character {text[pos]!r}")
        kind = m.lastgroup
        if kind == "ws":
            advance(m.group())
            pos = m.end()
            continue
        if kind == "comment":
            # nested comments
            depth = 0
            i = pos
            sl, sc = line, col
            while True:
                if text.startswith("/*", i):
                    depth += 1
                    i += 2
                elif text.startswith("*/", i):
                    depth -= 1
                    i += 2
                    if depth == 0:
                        break
                elif i >= n:
                    err("unterminated comment", sl, sc)
                else:
                    i += 1
            advance(text[pos:i])
            pos = i
            continue
        if kind == "string":
            i = pos + 1
            buf = []
            sl, sc = line, col
            while True:
                if i >= n:
                    err("unterminated string", sl, sc)
                ch = text[i]
                if ch == "\\" and i + 1 < n:
                    buf.append(text[i + 1])
                    i += 2
                    continue
                if ch == '"':
                    i += 1
                    break
                buf.append(ch)
                i += 1
            toks.append(_Tok("string", "".join(buf), sl, sc))
            advance(text[pos:i])
            pos = i
            continue
        val = m.group()
        if kind == "header":
            val = val[:-1]
        elif kind == "int":
            val = int(val)
        toks.append(_Tok(kind, val, line, col))
        advance(m.group())
        pos = m.end()
    toks.append(_Tok("eof", None, line, col))
    return toks


class HoaAutomaton:
    """The raw content of a HOA automaton (before conversion).

    ``edges[q]`` lists ``(guard, dst, accsets)``; ``acceptance`` is a tree of
    tuples ``("t",)``, ``("f",)``, ``("Fin", set, negated)``,
    ``("Inf", set, negated)``, ``("&", a, b)``, ``("|", a, b)``.
    """

    def __init__(self):
        self.name = None
        self.num_states = None
        self.starts: list[int] = []
        self.aps: list[str] = []
        self.num_sets = 0
        self.acceptance = ("t",)
        self.acc_name = None
        self.properties: set[str] = set()
        self.edges: list[list[tuple[int, int, frozenset]]] = []

    def is_deterministic(self) -> bool:
        if len(self.starts) != 1:
            return False
        for es in self.edges:
            seen = 0
            for g, _, _ in es:
                if seen & g:
                    return False
                seen |= g
        return True


class _Parser:
    def __init__(self, text: str):
        self.text = text
        self.toks = _tokenize(text)
        self.i = 0

    def peek(self) -> _Tok:
        return self.toks[self.i]

    def next(self) -> _Tok:
        t = self.toks[self.i]
        self.i += 1
        return t

    def error(self, msg, tok: _Tok | None = None):
        tok = tok or self.peek()
        raise HoaSyntaxError(msg, text=self.text, line=tok.line, column=tok.col)

    def expect(self, kind, value=None, what=None) -> _Tok:
        t = self.peek()
        if t.kind != kind or (value is not None and t.value != value):
            self.error(f"expected {what or value or kind}, found {self._desc(t)}")
        return self.next()

    @staticmethod
    def _desc(t: _Tok) -> str:
        if t.kind == "eof":
            return "end of input"
        if t.kind == "header":
            return f"header {t.value + ':'!r}"
        return f"{t.value!r}"

    # -------------------------------------------------------------- header
    def parse(self) -> HoaAutomaton:
        a = HoaAutomaton()
        self.aliases: dict[str, tuple] = {}
        t = self.peek()
        if not (t.kind == "header" and t.value == "HOA"):
            self.error("a HOA automaton starts with 'HOA: v1'")
        self.next()
        v = self.expect("ident", what="a version such as v1")
        if not str(v.value).startswith("v1"):
            self.error(f"unsupported HOA version {v.value!r}", v)
        seen_acc = False
        while True:
            t = self.peek()
            if t.kind == "body":
                self.next()
                break
            if t.kind != "header":
                self.error(f"expected a header or --BODY--, found {self._desc(t)}")
            self.next()
            h = t.value
            if h == "States":
                a.num_states = self.expect("int", what="a number of states").value
            elif h == "Start":
                s = self.expect("int", what="a state number").value
                if self.peek().kind == "punct" and self.peek().value == "&":
                    raise UnsupportedError("alternating automata (Start: with '&') are not supported")
                a.starts.append(s)
            elif h == "AP":
                cnt = self.expect("int", what="the number of atomic propositions").value
                for _ in range(cnt):
                    a.aps.append(self.expect("string", what="a quoted proposition name").value)
                if len(set(a.aps)) != len(a.aps):
                    self.error("duplicate atomic proposition", t)
                if cnt > MAX_APS:
                    raise UnsupportedError(f"{cnt} atomic propositions: at most {MAX_APS} supported")
            elif h == "Alias":
                al = self.expect("alias", what="an alias name such as @a")
                self.aliases[al.value] = self.label_expr()
            elif h == "Acceptance":
                a.num_sets = self.expect("int", what="the number of acceptance sets").value
                a.acceptance = self.acc_expr(a.num_sets)
                seen_acc = True
            elif h == "acc-name":
                self.expect("ident", what="an acceptance name")
                a.acc_name = self.toks[self.i - 1].value
                self.skip_values()
            elif h == "name":
                a.name = self.expect("string", what="a quoted name").value
            elif h == "properties":
                while self.peek().kind == "ident":
                    a.properties.add(self.next().value)
            else:
                self.skip_values()
        if not seen_acc:
            self.error("missing 'Acceptance:' header", t)
        self.parse_body(a)
        return a

    def skip_values(self):
        while self.peek().kind in ("ident", "int", "string", "alias", "punct"):
            self.next()

    # ---------------------------------------------------- label expressions
    def label_expr(self):
        left = self.label_and()
        while self.peek().kind == "punct" and self.peek().value == "|":
            self.next()
            left = ("|", left, self.label_and())
        return left

    def label_and(self):
        left = self.label_not()
        while self.peek().kind == "punct" and self.peek().value == "&":
            self.next()
            left = ("&", left, self.label_not())
        return left

    def label_not(self):
        t = self.peek()
        if t.kind == "punct" and t.value == "!":
            self.next()
            return ("!", self.label_not())
        if t.kind == "punct" and t.value == "(":
            self.next()
            e = self.label_expr()
            self.expect("punct", ")", "')'")
            return e
        if t.kind == "int":
            self.next()
            return ("ap", t.value, t)
        if t.kind == "ident" and t.value in ("t", "f"):
            self.next()
            return (t.value,)
        if t.kind == "alias":
            self.next()
            if t.value not in self.aliases:
                self.error(f"undefined alias {t.value}", t)
            return self.aliases[t.value]
        self.error(f"expected a label expression, found {self._desc(t)}")

    def eval_label(self, e, k: int) -> int:
        op = e[0]
        if op == "t":
            return full_guard(k)
        if op == "f":
            return 0
        if op == "ap":
            if e[1] >= k:
                self.error(f"atomic proposition {e[1]} out of range (AP: {k})", e[2])
            return ap_guard(k, e[1])
        if op == "!":
            return full_guard(k) & ~self.eval_label(e[1], k)
        if op == "&":
            return self.eval_label(e[1], k) & self.eval_label(e[2], k)
        return self.eval_label(e[1], k) | self.eval_label(e[2], k)

    # ------------------------------------------------ acceptance condition
    def acc_expr(self, nsets):
        left = self.acc_and(nsets)
        while self.peek().kind == "punct" and self.peek().value == "|":
            self.next()
            left = ("|", left, self.acc_and(nsets))
        return left

    def acc_and(self, nsets):
        left = self.acc_atom(nsets)
        while self.peek().kind == "punct" and self.peek().value == "&":
            self.next()
            left = ("&", left, self.acc_atom(nsets))
        return left

    def acc_atom(self, nsets):
        t = self.peek()
        if t.kind == "punct" and t.value == "(":
            self.next()
            e = self.acc_expr(nsets)
            self.expect("punct", ")", "')'")
            return e
        if t.kind == "ident" and t.value in ("t", "f"):
            self.next()
            return (t.value,)
        if t.kind == "ident" and t.value in ("Fin", "Inf"):
            self.next()
            self.expect("punct", "(", "'('")
            neg = False
            if self.peek().kind == "punct" and self.peek().value == "!":
                self.next()
                neg = True
            s = self.expect("int", what="an acceptance set number")
            if s.value >= nsets:
                self.error(f"acceptance set {s.value} out of range (Acceptance: {nsets})", s)
            self.expect("punct", ")", "')'")
            return (t.value, s.value, neg)
        self.error(f"expected Fin(..), Inf(..), t or f, found {self._desc(t)}")

    # ----------------------------------------------------------------- body
    def acc_sig(self) -> frozenset:
        if self.peek().kind == "punct" and self.peek().value == "{":
            self.next()
            out = set()
            while self.peek().kind == "int":
                out.add(self.next().value)
            self.expect("punct", "}", "'}' or a set number")
            return frozenset(out)
        return frozenset()

    def parse_body(self, a: HoaAutomaton):
        k = len(a.aps)
        declared = a.num_states
        edges: dict[int, list] = {}
        labels: dict[int, int | None] = {}
        while True:
            t = self.peek()
            if t.kind == "end":
                self.next()
                break
            if t.kind == "abort":
                self.error("the automaton was aborted (--ABORT--)", t)
            if not (t.kind == "header" and t.value == "State"):
                self.error(f"expected 'State:' or --END--, found {self._desc(t)}")
            self.next()
            slabel = None
            if self.peek().kind == "punct" and self.peek().value == "[":
                self.next()
                slabel = self.eval_label(self.label_expr(), k)
                self.expect("punct", "]", "']'")
            st = self.expect("int", what="a state number")
            q = st.value
            if declared is not None and q >= declared:
                self.error(f"state {q} out of range (States: {declared})", st)
            if q in edges:
                self.error(f"state {q} defined twice", st)
            if self.peek().kind == "string":
                self.next()
            sacc = self.acc_sig()
            lst = []
            implicit = 0
            while True:
                t = self.peek()
                if t.kind in ("end", "abort", "eof") or (t.kind == "header" and t.value == "State"):
                    break
                if t.kind == "punct" and t.value == "[":
                    self.next()
                    g = self.eval_label(self.label_expr(), k)
                    self.expect("punct", "]", "']'")
                elif slabel is not None:
                    g = slabel
                else:
                    if implicit >= (1 << k):
                        self.error("too many implicitly labelled edges", t)
                    g = 1 << implicit
                    implicit += 1
                dst = self.expect("int", what="a target state")
                if self.peek().kind == "punct" and self.peek().value == "&":
                    raise UnsupportedError("alternating automata (universal edges) are not supported")
                if declared is not None and dst.value >= declared:
                    self.error(f"state {dst.value} out of range (States: {declared})", dst)
                acc = self.acc_sig() | sacc
                for s in acc:
                    if s >= a.num_sets:
                        self.error(f"acceptance set {s} out of range", dst)
                lst.append((g, dst.value, frozenset(acc)))
            edges[q] = lst
        if self.peek().kind != "eof":
            # several automata in one text: only the first is read
            pass
        n = declared if declared is not None else (max(
            [q for q in edges] + [d for es in edges.values() for _, d, _ in es] + a.starts + [-1]) + 1)
        for s in a.starts:
            if s >= n:
                self.error(f"start state {s} out of range")
        a.num_states = n
        a.edges = [edges.get(q, []) for q in range(n)]


def read_hoa(text: str) -> HoaAutomaton:
    """Parse a HOA text into a :class:`HoaAutomaton` without conversion."""
    return _Parser(text).parse()


# ================================================================= convert


def _is_gen_buchi(e) -> bool:
    op = e[0]
    if op == "t":
        return True
    if op == "Inf":
        return not e[2]
    if op == "&":
        return _is_gen_buchi(e[1]) and _is_gen_buchi(e[2])
    return False


def _gb_sets(e, out):
    if e[0] == "Inf":
        out.append(e[1])
    elif e[0] == "&":
        _gb_sets(e[1], out)
        _gb_sets(e[2], out)
    return out


def hoa_to_nba(a: HoaAutomaton) -> NBA:
    if not _is_gen_buchi(a.acceptance):
        raise UnsupportedError(
            "nondeterministic HOA automata must have a generalised Büchi acceptance "
            "(a conjunction of Inf)")
    sets = sorted(set(_gb_sets(a.acceptance, [])))
    pos = {s: i for i, s in enumerate(sets)}
    edges = []
    for es in a.edges:
        lst = []
        for g, d, acc in es:
            m = 0
            for s in acc:
                if s in pos:
                    m |= 1 << pos[s]
            lst.append((g, d, m))
        edges.append(lst)
    return NBA(tuple(a.aps), a.num_states, a.starts, edges, len(sets), name=a.name)


def hoa_to_dra(a: HoaAutomaton, *, keep_states: bool = False) -> DRA:
    if not a.is_deterministic():
        raise UnsupportedError("only deterministic HOA automata convert to a DRA")
    k = len(a.aps)
    L = 1 << k
    dnf = _dnf(a.acceptance)
    # state-based marks in the product: state = (q, marks of the incoming edge, counters)
    multi = [i for i, (_, infs) in enumerate(dnf) if len(infs) > 1]
    n = a.num_states
    # delta over letters (sink = -1)
    tbl = np.full((n, L), -1, dtype=np.int64)
    accs: list[list[frozenset]] = [[frozenset()] * L for _ in range(n)]
    for q, es in enumerate(a.edges):
        for g, d, acc in es:
            l = 0
            while g:
                if g & 1:
                    tbl[q, l] = d
                    accs[q][l] = acc
                g >>= 1
                l += 1

    # state-based acceptance: every edge leaving q carries the same marks
    smarks: list[frozenset | None] = []
    for es in a.edges:
        ms = {acc for _, _, acc in es}
        smarks.append(next(iter(ms)) if len(ms) == 1 else (frozenset() if not ms else None))
    state_based = all(m is not None for m in smarks)

    def holds_atom(atom, marks: frozenset) -> bool:
        s, neg = atom
        return (s in marks) != neg

    if keep_states:
        return _dra_in_file_numbering(a, tbl, smarks, dnf, multi, state_based, holds_atom)
    s0 = a.starts[0]
    start = (s0, smarks[s0] if state_based else frozenset(), tuple(0 for _ in multi),
             frozenset())
    index = {start: 0}
    order = [start]
    rows = []
    i = 0
    while i < len(order):
        q, _, ctr, _ = order[i]
        i += 1
        row = np.zeros(L, dtype=np.int64)
        for l in range(L):
            if q < 0:
                key = (-1, frozenset(), tuple(0 for _ in multi), frozenset())
            else:
                d = int(tbl[q, l])
                marks = accs[q][l]
                if state_based and d >= 0:
                    marks = smarks[d]
                if d < 0:
                    key = (-1, frozenset(), tuple(0 for _ in multi), frozenset())
                else:
                    nctr, wrapped = advance_counters(multi, dnf, ctr,
                                                     lambda a: holds_atom(a, marks))
                    key = (d, marks, nctr, wrapped)
            j2 = index.get(key)
            if j2 is None:
                j2 = index[key] = len(order)
                order.append(key)
            row[l] = j2
        rows.append(row)
    N = len(order)
    fin = np.zeros((len(dnf), N), dtype=bool)
    inf = np.zeros((len(dnf), N), dtype=bool)
    for s, (q, marks, ctr, wrapped) in enumerate(order):
        if q < 0:
            for di in range(len(dnf)):
                fin[di, s] = True
            continue
        for di, (fins, infs) in enumerate(dnf):
            if any(holds_atom(f, marks) for f in fins):
                fin[di, s] = True
            if len(infs) == 0:
                inf[di, s] = True
            elif len(infs) == 1:
                inf[di, s] = holds_atom(infs[0], marks)
            else:
                inf[di, s] = di in wrapped
    # state 0 is the initial state with no incoming edge: its marks are empty,
    # which is harmless since it is visited once before any edge is taken
    return DRA(tuple(a.aps), np.vstack(rows) if rows else np.zeros((1, L)), 0, fin, inf,
               name=a.name).minimize()


def _dra_in_file_numbering(a: HoaAutomaton, tbl, smarks, dnf, multi, state_based,
                           holds_atom) -> DRA:
    """The DRA of a deterministic automaton with state-based Rabin-like acceptance, with
    the file's state numbers (no reduction); missing edges go to an added rejecting sink."""
    if not state_based or multi:
        raise UnsupportedError(
            "the automaton keeps its state numbers only with state-based acceptance and "
            "at most one Inf per disjunct of its condition (a Rabin condition)")
    n = a.num_states
    sink = bool((tbl < 0).any())
    N = n + sink
    delta = np.where(tbl < 0, n, tbl)
    if sink:
        delta = np.vstack([delta, np.full((1, tbl.shape[1]), n, np.int64)])
    fin = np.zeros((len(dnf), N), dtype=bool)
    inf = np.zeros((len(dnf), N), dtype=bool)
    for q in range(n):
        for di, (fins, infs) in enumerate(dnf):
            fin[di, q] = any(holds_atom(f, smarks[q]) for f in fins)
            inf[di, q] = not infs or holds_atom(infs[0], smarks[q])
    if sink:
        fin[:, n] = True
        inf[:, n] = False
    return DRA(tuple(a.aps), delta, a.starts[0], fin, inf, name=a.name)


def parse_hoa(text: str, *, kind: str = "auto", keep_states: bool = False):
    """Read a HOA v1 automaton.

    ``kind="auto"``: a deterministic automaton becomes a :class:`DRA`
    (whatever its Fin/Inf condition), a nondeterministic one an
    :class:`NBA` (generalised Büchi).  ``kind="dra"`` / ``"nba"`` force one.
    ``keep_states=True`` (with ``kind="dra"``) keeps the file's state numbers and
    does not reduce the automaton, so that other data can refer to its states; this
    needs state-based acceptance with a Rabin-like condition (as :func:`to_hoa` writes).
    """
    a = read_hoa(text)
    if keep_states:
        if not a.starts:
            raise UnsupportedError("an automaton without initial state cannot be a DRA")
        return hoa_to_dra(a, keep_states=True)
    if not a.starts:
        if kind == "dra":
            raise UnsupportedError("an automaton without initial state cannot be a DRA")
        return NBA(tuple(a.aps), a.num_states, [], [[] for _ in range(a.num_states)], 0,
                   name=a.name)
    if kind == "nba":
        return hoa_to_nba(a)
    if kind == "dra" or a.is_deterministic():
        return hoa_to_dra(a)
    return hoa_to_nba(a)
