"""Explicit-state construction of a PRISM program into a :class:`SparseMDP`.

The reachable state space is explored breadth first, one *frontier* (all
states first found in the previous round) at a time; guards, probabilities
and updates are evaluated for the whole frontier at once with numpy.  A state
is encoded as one ``int64`` (mixed radix over the variable ranges, the first
declared variable most significant); codes are deduplicated with a direct
table (small state spaces) or a vectorised open-addressing hash table.

State order: breadth first.  The initial states come first (sorted by
code); then states are numbered in the order in which the transition entries
of the states already numbered first reach them.  Choices of a state: first
the unlabelled commands (in module and command order), then the actions in
order of first appearance, and for each action the combinations of the
modules' commands in lexicographic order.  The transitions of a choice are
sorted by successor index (as in Storm's matrices).

For deep models (many breadth-first layers, each with few states) the
per-layer overhead of numpy dominates; when the whole code space is small
compared with what has been found, the builder instead evaluates every
valuation of the code space at once and searches the integer graph; this
gives exactly the same model (see ``STRATEGY``).
"""

from __future__ import annotations

import logging
import time
import warnings
from dataclasses import dataclass, field
from typing import Mapping

import numpy as np
# numpy >= 2.3 imports numpy.ma on the first call of np.unique (used all the time
# here); import it with the module rather than in the middle of the first build
import numpy.ma  # noqa: F401

from .._arrays import concat_ranges, lexsort, unique
from .._hashing import DirectTable, HashTable
from ..errors import LimitExceeded, ModelError, ModelWarning, PrismSyntaxError, UnsupportedError
from ..explicit.mdp import SparseMDP
from . import ast as A
from .constants import resolve_constants
from .expressions import Compiled, Scope, compile_expr, evaluate

__all__ = ["build_model", "build", "BuildResult", "Variable", "Rewards", "build_rewards"]

log = logging.getLogger(__name__)

#: tolerance on the sum of a command's update probabilities (PRISM uses 1e-5)
SUM_TOL = 1e-6
#: largest code space for which a direct code -> index table is used
DIRECT_TABLE_MAX = 1 << 24
#: "auto" (default), "layered" or "full": how the state space is explored
STRATEGY = "auto"
#: code spaces up to this size are evaluated at once from the start ...
FULL_SPACE_SMALL = 1 << 12
#: ... and up to this size when the breadth-first search turns out deep
FULL_SPACE_MAX = 1 << 21
#: every SWITCH_EVERY layers the breadth-first search switches to the whole code
#: space if the layers are narrow (on average fewer than SWITCH_WIDTH states) and
#: the code space is at most SWITCH_FACTOR * (states found) + LAYER_WEIGHT * (layers):
#: a layer costs about as much as evaluating a few hundred states at once
SWITCH_EVERY = 32
SWITCH_WIDTH = 64
SWITCH_FACTOR = 2
LAYER_WEIGHT = 1000
#: states per chunk when evaluating the whole code space
FULL_CHUNK = 1 << 15


# ============================================================ modules

def _rename_expr(e: A.Expr, ren: Mapping[str, str], formulas, _stack=()) -> A.Expr:
    def m(name):
        if name in ren:
            return A.Ident(ren[name])
        if name in formulas and name not in _stack:
            return _rename_expr(formulas[name], ren, formulas, _stack + (name,))
        return None
    return A.substitute(e, m)


def _expand_modules(program: A.Program, formulas) -> list[A.Module]:
    base = {m.name: m for m in program.modules if isinstance(m, A.Module)}
    out = []
    names = set()
    scope = Scope({}, {}, {}, program.text, program.source)
    for m in program.modules:
        if m.name in names:
            raise scope.error(f"module {m.name!r} is declared twice", m)
        names.add(m.name)
        if isinstance(m, A.Module):
            out.append(m)
            continue
        b = base.get(m.base)
        if b is None:
            raise scope.error(f"renamed module {m.name!r}: unknown module {m.base!r}", m)
        ren: dict[str, str] = {}
        for old, new in m.renames:
            if old in ren:
                raise scope.error(f"module {m.name!r}: {old!r} is renamed twice", m)
            ren[old] = new
        R = lambda e: None if e is None else _rename_expr(e, ren, formulas)  # noqa: E731
        vars_ = tuple(A.VarDecl(ren.get(v.name, v.name), v.type, R(v.low), R(v.high), R(v.init),
                                v.line, v.column) for v in b.variables)
        cmds = tuple(
            A.Command(ren.get(c.action, c.action) if c.action else "", R(c.guard),
                      tuple(A.Update(R(u.prob), tuple(A.Assignment(ren.get(a.var, a.var), R(a.expr),
                                                                   a.line, a.column)
                                                      for a in u.assignments), u.line, u.column)
                            for u in c.updates), c.line, c.column)
            for c in b.commands)
        out.append(A.Module(m.name, vars_, cmds, m.line, m.column))
    return out


@dataclass(frozen=True)
class Variable:
    name: str
    low: int
    high: int
    init: int
    is_bool: bool
    module: int  # -1 for a global variable


@dataclass
class _Update:
    prob: Compiled | None
    assign: list[tuple[int, Compiled]]


@dataclass
class _Command:
    action: str
    guard: Compiled
    updates: list[_Update]
    module: int
    line: int
    column: int
    index: int = 0
    written: int = 0  # bitmask of the variables (index < 62) some update assigns
    const_probs: bool = False  # all probabilities constant, non-negative, summing to 1

    def describe(self, modules) -> str:
        return f"command [{self.action}] of module {modules[self.module]} at line {self.line}"


@dataclass
class BuildResult:
    """The model plus what happened while building it."""

    model: SparseMDP
    deadlocks: int = 0
    seconds: float = 0.0
    constants: dict = field(default_factory=dict)


# ============================================================ the builder

class _Builder:
    def __init__(self, program: A.Program, constants, fix_deadlocks: bool, max_states):
        if program.model_type not in ("dtmc", "mdp"):
            raise UnsupportedError(f"model type {program.model_type!r} is not supported "
                                   "(only dtmc and mdp)")
        self.p = program
        self.kind = program.model_type
        self.fix_deadlocks = fix_deadlocks
        self.max_states = max_states
        self.consts = resolve_constants(program, constants)
        declared = self._declared = {c.name for c in program.constants}
        self.formulas = {}
        sc = Scope({}, {}, {}, program.text, program.source)
        for f in program.formulas:
            if f.name in self.formulas or f.name in declared:
                raise sc.error(f"{f.name!r} is already defined", f)
            self.formulas[f.name] = f.expr
        self.modules = _expand_modules(program, self.formulas)
        if program.system is not None:
            names = [m.name for m in self.modules]
            if sorted(program.system) != sorted(names):
                raise UnsupportedError("only 'system M1 || M2 || ... endsystem' over all modules "
                                       "is supported")
        self._variables()
        self._commands()
        self._labels()
        self.mod_names = [m.name for m in self.modules]

    def _labels(self):
        """Compile the labels before exploring, so that their errors come early."""
        scope = self.scope()
        self.labels: list[tuple[str, Compiled]] = []
        seen = set()
        for lab in self.p.labels:
            if lab.name in seen:
                raise self.error(f"label {lab.name!r} is defined twice", lab)
            if lab.name in ("init", "deadlock"):
                raise self.error(f"label name {lab.name!r} is reserved", lab)
            seen.add(lab.name)
            c = compile_expr(lab.expr, scope)
            if c.type != "bool":
                raise self.error(f"label {lab.name!r} must be Boolean, not {c.type}", lab.expr)
            self.labels.append((lab.name, c))

    def scope(self, what="expression") -> Scope:
        return Scope(self.consts, self.var_scope, self.formulas, self.p.text, self.p.source, what)

    def error(self, reason, node) -> PrismSyntaxError:
        return Scope({}, {}, {}, self.p.text, self.p.source).error(reason, node)

    def _const_int(self, e: A.Expr, what: str) -> int:
        c = compile_expr(e, Scope(self.consts, self._dummy_vars, self.formulas, self.p.text,
                                  self.p.source))
        if not c.is_const:
            raise self.error(f"{what} must be constant", e)
        if c.type != "int":
            raise self.error(f"{what} must be an integer, not {c.type}", e)
        return int(c.const)

    def _variables(self):
        decls = [(v, -1) for v in self.p.globals]
        for i, m in enumerate(self.modules):
            decls += [(v, i) for v in m.variables]
        self.vars: list[Variable] = []
        self._dummy_vars = {v.name: ("bool" if v.type == "bool" else "int", 0) for v, _ in decls}
        seen = {}
        for v, mi in decls:
            if v.name in seen:
                raise self.error(f"variable {v.name!r} is declared twice", v)
            if v.name in self._declared or v.name in self.formulas:
                raise self.error(f"variable {v.name!r} clashes with a constant or formula", v)
            seen[v.name] = v
            if v.type == "unbounded":
                raise UnsupportedError(f"variable {v.name!r}: unbounded int variables are not supported")
            if v.type == "bool":
                lo, hi = 0, 1
                init = 0
                if v.init is not None:
                    c = compile_expr(v.init, Scope(self.consts, self._dummy_vars, self.formulas, self.p.text,
                                                   self.p.source))
                    if not c.is_const:
                        raise self.error(f"the initial value of {v.name!r} must be constant", v.init)
                    if c.type != "bool":
                        raise self.error(f"variable {v.name!r} is bool but its initial value is {c.type}",
                                         v.init)
                    init = int(bool(c.const))
            else:
                lo = self._const_int(v.low, f"the lower bound of {v.name!r}")
                hi = self._const_int(v.high, f"the upper bound of {v.name!r}")
                if lo > hi:
                    raise self.error(f"variable {v.name!r} has an empty range [{lo}..{hi}]", v)
                init = lo if v.init is None else self._const_int(v.init, f"the initial value of {v.name!r}")
                if not lo <= init <= hi:
                    raise self.error(f"the initial value {init} of {v.name!r} is outside [{lo}..{hi}]",
                                     v.init or v)
            if self.p.init is not None and v.init is not None:
                raise self.error(f"variable {v.name!r} has an init value although the model has an "
                                 "init...endinit block", v.init)
            self.vars.append(Variable(v.name, lo, hi, init, v.type == "bool", mi))
        if not self.vars:
            raise ModelError("the model has no variables")
        self.var_scope = {v.name: ("bool" if v.is_bool else "int", i) for i, v in enumerate(self.vars)}
        self.var_index = {v.name: i for i, v in enumerate(self.vars)}
        self.low = np.array([v.low for v in self.vars], dtype=np.int64)
        self.radix = [v.high - v.low + 1 for v in self.vars]
        space = 1
        for r in self.radix:
            space *= r
        if space >= 1 << 62:
            raise UnsupportedError("the product of the variable ranges exceeds 2^62; "
                                   "the state encoding needs 64-bit codes")
        self.space = space
        strides = []
        s = 1
        for r in reversed(self.radix):
            strides.append(s)
            s *= r
        self.stride = np.array(strides[::-1], dtype=np.int64)

    def _commands(self):
        scope = self.scope()
        self.commands: list[_Command] = []
        mod_names = [m.name for m in self.modules]
        for mi, m in enumerate(self.modules):
            for c in m.commands:
                g = compile_expr(c.guard, scope)
                if g.type != "bool":
                    raise self.error(f"the guard of a command must be Boolean, not {g.type}", c.guard)
                ups = []
                for u in c.updates:
                    pr = None
                    if u.prob is not None:
                        pr = compile_expr(u.prob, scope)
                        if pr.type == "bool":
                            raise self.error("an update probability must be a number, not bool", u.prob)
                    assigns = []
                    done = set()
                    for a in u.assignments:
                        if a.var not in self.var_index:
                            raise self.error(f"update of unknown variable {a.var!r}", a)
                        j = self.var_index[a.var]
                        var = self.vars[j]
                        if var.module not in (-1, mi):
                            raise self.error(f"module {m.name} cannot update variable {a.var!r} of "
                                             f"module {mod_names[var.module]}", a)
                        if a.var in done:
                            raise self.error(f"variable {a.var!r} is updated twice in one update", a)
                        done.add(a.var)
                        ex = compile_expr(a.expr, scope)
                        if var.is_bool and ex.type != "bool":
                            raise self.error(f"cannot assign a value of type {ex.type} to bool "
                                             f"variable {a.var!r}", a.expr)
                        if not var.is_bool and ex.type != "int":
                            raise self.error(f"cannot assign a value of type {ex.type} to int "
                                             f"variable {a.var!r}", a.expr)
                        assigns.append((j, ex))
                    ups.append(_Update(pr, assigns))
                self.commands.append(_Command(c.action, g, ups, mi, c.line, c.column,
                                              len(self.commands)))
        # generators: unlabelled commands one by one, then each action's combinations
        actions: list[str] = []
        for c in self.commands:
            if c.action and c.action not in actions:
                actions.append(c.action)
        self.action_names = ("",) + tuple(actions)
        # choice groups: each unlabelled command alone, then per action the
        # modules that synchronise on it with their commands for it
        groups: list[tuple[int, list[list[_Command]]]] = []
        for c in self.commands:
            if not c.action:
                groups.append((0, [[c]]))
        for ai, a in enumerate(actions, start=1):
            per_module = []
            for mi in range(len(self.modules)):
                cs = [c for c in self.commands if c.module == mi and c.action == a]
                if cs:
                    per_module.append(cs)
            groups.append((ai, per_module))
        self.groups = groups
        for c in self.commands:
            probs = [1.0 if u.prob is None else (float(u.prob.const) if u.prob.is_const else None)
                     for u in c.updates]
            c.const_probs = (None not in probs and all(p >= 0 for p in probs)
                             and abs(sum(probs) - 1.0) <= SUM_TOL)
            w = 0
            for u in c.updates:
                for j, _ in u.assign:
                    if j < 62:
                        w |= 1 << j
            c.written = w

    # ------------------------------------------------------------ states
    def decode(self, codes: np.ndarray) -> np.ndarray:
        S = np.empty((len(self.vars), len(codes)), dtype=np.int64)
        for j, (st, r) in enumerate(zip(self.stride, self.radix)):
            S[j] = (codes // st) % r + self.low[j]
        return S

    def encode(self, S: np.ndarray) -> np.ndarray:
        return ((S - self.low[:, None]) * self.stride[:, None]).sum(axis=0)

    def state_name(self, S: np.ndarray, i: int) -> str:
        parts = []
        for j, v in enumerate(self.vars):
            x = int(S[j, i])
            parts.append(f"{v.name}={'true' if x else 'false'}" if v.is_bool else f"{v.name}={x}")
        return "(" + ", ".join(parts) + ")"

    def initial_codes(self) -> np.ndarray:
        if self.p.init is None:
            S = np.array([[v.init] for v in self.vars], dtype=np.int64)
            return self.encode(S)
        c = compile_expr(self.p.init, self.scope())
        if c.type != "bool":
            raise self.error(f"the init...endinit predicate must be Boolean, not {c.type}", self.p.init)
        if self.space > 1 << 30:
            raise UnsupportedError("init...endinit over a state space with more than 2^30 "
                                   "valuations is not supported")
        out = []
        chunk = 1 << 20
        for lo in range(0, self.space, chunk):
            codes = np.arange(lo, min(self.space, lo + chunk), dtype=np.int64)
            S = self.decode(codes)
            out.append(codes[evaluate(c, S)])
        codes = np.concatenate(out)
        if not codes.size:
            raise self.error("no state satisfies the init...endinit predicate", self.p.init)
        return codes

    # ------------------------------------------------------------ exploration
    def run(self) -> BuildResult:
        t0 = time.perf_counter()
        init_codes = unique(self.initial_codes())
        res = None
        if STRATEGY in ("auto", "full") and self.space <= FULL_SPACE_MAX and \
                (STRATEGY == "full" or self.space <= FULL_SPACE_SMALL):
            res = self._run_full(init_codes)
        if res is None:
            res = self._run_layered(init_codes, allow_switch=STRATEGY == "auto")
        if res is None:  # a deep model: the whole code space at once is cheaper
            res = self._run_full(init_codes)
        if res is None:  # something is wrong in a reachable state: find it, with its message
            res = self._run_layered(init_codes, allow_switch=False)
        return self._assemble(res, len(init_codes), t0)

    def _finish(self, S, codes, out, strict=True):
        """Order the choices of a batch of states and merge their entries.

        Returns (choices per state, action per choice, entries per choice,
        successor codes, probabilities, deadlock positions); the entries of a
        choice are sorted by successor code.
        """
        k = len(codes)
        ch_pos, ch_gen, ch_key, ch_act, ent_choice, ent_code, ent_prob = out
        has = np.zeros(k, dtype=bool)
        has[ch_pos] = True
        dead = np.flatnonzero(~has)
        if dead.size:
            if strict and not self.fix_deadlocks:
                raise ModelError(f"deadlock in state {self.state_name(S, int(dead[0]))}; "
                                 "use fix_deadlocks=True to add self-loops")
            nc = len(ch_pos)
            ch_pos = np.concatenate([ch_pos, dead])
            ch_gen = np.concatenate([ch_gen, np.full(dead.size, len(self.groups), np.int64)])
            ch_key = np.concatenate([ch_key, np.zeros(dead.size, np.int64)])
            ch_act = np.concatenate([ch_act, np.zeros(dead.size, np.int64)])
            ent_choice = np.concatenate([ent_choice, np.arange(nc, nc + dead.size)])
            ent_code = np.concatenate([ent_code, codes[dead]])
            ent_prob = np.concatenate([ent_prob, np.ones(dead.size)])
        # choice order: by state, group, command combination
        order = lexsort((ch_key, ch_gen, ch_pos))
        rank = np.empty_like(order)
        rank[order] = np.arange(len(order))
        ch_pos, ch_act = ch_pos[order], ch_act[order]
        ent_choice = rank[ent_choice]
        multi = None
        if self.kind == "dtmc":  # several enabled choices: uniform mixture
            nch = np.bincount(ch_pos, minlength=k)
            multi = nch > 1
            ent_prob = ent_prob / nch[ch_pos[ent_choice]]
            sel = (nch == 1)[ch_pos]
            act = np.zeros(k, dtype=np.int64)
            act[ch_pos[sel]] = ch_act[sel]
            ent_choice = ch_pos[ent_choice]
            ch_act = act
            cps = np.ones(k, dtype=np.int64)
        else:
            cps = np.bincount(ch_pos, minlength=k)
        # sort entries by (choice, successor code) and merge duplicates
        o = lexsort((ent_code, ent_choice))
        ec, et, ep = ent_choice[o], ent_code[o], ent_prob[o]
        if len(ec):
            start = np.ones(len(ec), dtype=bool)
            start[1:] = (ec[1:] != ec[:-1]) | (et[1:] != et[:-1])
            starts = np.flatnonzero(start)
            ep = np.add.reduceat(ep, starts)
            ec, et = ec[starts], et[starts]
        per_choice = np.bincount(ec, minlength=len(ch_act))
        if len(ep):  # normalise (sums are within SUM_TOL of 1 already)
            sums = np.add.reduceat(ep, np.concatenate([[0], np.cumsum(per_choice)[:-1]]))
            ep = ep / np.repeat(sums, per_choice)
        return cps, ch_act, per_choice, et, ep, dead, multi

    def _run_layered(self, init_codes, allow_switch: bool):
        """Breadth-first exploration, one frontier at a time. New states get
        indices in the order in which the sorted entries first reach them."""
        self._overlap, self._overlaps = None, 0
        table = DirectTable(self.space) if self.space <= DIRECT_TABLE_MAX else HashTable()
        table.get_or_add(init_codes)
        frontier = init_codes
        n_done = 0
        layers_S, rg_counts, rs_counts, cols, probs, acts, deadlock_idx = [], [], [], [], [], [], []
        layer = 0
        while frontier.size:
            layer += 1
            found = n_done + len(frontier)
            if (allow_switch and layer % SWITCH_EVERY == 0 and self.space <= FULL_SPACE_MAX
                    and found < SWITCH_WIDTH * layer
                    and self.space <= SWITCH_FACTOR * found + LAYER_WEIGHT * layer):
                return None
            S = self.decode(frontier)
            layers_S.append(S)
            out = self._expand(S, frontier)
            cps, ch_act, per_choice, ecode, ep, dead, multi = self._finish(S, frontier, out)
            if multi is not None and multi.any():
                self._note_overlap(frontier[multi], first=self._overlap is None)
            if dead.size:
                deadlock_idx.append(dead + n_done)
            ucodes, first, inv = unique(ecode, return_index=True, return_inverse=True)
            idx, new = table.get_or_add(ucodes, first)
            if self.max_states is not None and table.count > self.max_states:
                raise LimitExceeded(f"the model has more than {self.max_states} states")
            rg_counts.append(cps)
            rs_counts.append(per_choice)
            tgt = idx[inv.reshape(-1)]
            ech = np.repeat(np.arange(len(per_choice)), per_choice)
            o = lexsort((tgt, ech))  # successors of a choice by index, as in Storm
            cols.append(tgt[o].astype(np.int32))
            probs.append(ep[o])
            acts.append(ch_act)
            n_done += len(frontier)
            nf = ucodes[new]
            frontier = nf[np.argsort(first[new], kind="stable")]
        n = n_done
        rg = np.zeros(n + 1, dtype=np.int64)
        np.cumsum(np.concatenate(rg_counts), out=rg[1:])
        pc = np.concatenate(rs_counts)
        del rs_counts
        rs = np.zeros(len(pc) + 1, dtype=np.int64)
        np.cumsum(pc, out=rs[1:])
        del pc
        # concatenate one array at a time and drop its pieces at once (peak memory)
        col = np.concatenate(cols) if cols else np.zeros(0, np.int32)
        cols.clear()
        prob = np.concatenate(probs) if probs else np.zeros(0)
        probs.clear()
        ca = np.concatenate(acts).astype(np.int32)
        acts.clear()
        S_all = np.concatenate(layers_S, axis=1)
        layers_S.clear()
        dl = np.zeros(n, dtype=bool)
        if deadlock_idx:
            dl[np.concatenate(deadlock_idx)] = True
        return rg, rs, col, prob, ca, S_all, dl

    def _run_full(self, init_codes):
        """Evaluate every valuation of the code space at once (in chunks), then
        find the reachable part breadth first on the integer graph.  Gives the
        same model as :meth:`_run_layered`.  Returns None if a reachable state
        has an error (the layered run then reports it)."""
        space = self.space
        self._overlap, self._overlaps = None, 0
        rg_c, rs_c, col_c, prob_c, act_c, inval_c, dead_c = [], [], [], [], [], [], []
        multi_c = []
        for lo in range(0, space, FULL_CHUNK):
            codes = np.arange(lo, min(space, lo + FULL_CHUNK), dtype=np.int64)
            S = self.decode(codes)
            invalid = np.zeros(len(codes), dtype=bool)
            try:
                with np.errstate(all="ignore"):
                    out = self._expand(S, codes, invalid)
                    cps, ch_act, per_choice, ecode, ep, dead, multi = self._finish(
                        S, codes, out, strict=False)
            except (ValueError, ArithmeticError):
                # something unreachable may be ill-defined; let the layered search decide
                return None
            dm = np.zeros(len(codes), dtype=bool)
            dm[dead] = True
            rg_c.append(cps)
            rs_c.append(per_choice)
            col_c.append(ecode.astype(np.int32))
            prob_c.append(ep)
            act_c.append(ch_act.astype(np.int32))
            inval_c.append(invalid)
            dead_c.append(dm)
            if multi is not None:
                multi_c.append(multi)
        rg_s = np.zeros(space + 1, dtype=np.int64)
        np.cumsum(np.concatenate(rg_c), out=rg_s[1:])
        del rg_c
        pc = np.concatenate(rs_c)
        del rs_c
        rs_s = np.zeros(len(pc) + 1, dtype=np.int64)
        np.cumsum(pc, out=rs_s[1:])
        del pc
        col_s = np.concatenate(col_c)
        col_c.clear()
        prob_s = np.concatenate(prob_c)
        prob_c.clear()
        act_s = np.concatenate(act_c)
        invalid = np.concatenate(inval_c)
        dead_s = np.concatenate(dead_c)
        # breadth-first discovery order over the state graph
        indptr = rs_s[rg_s]
        vis = bytearray(space)  # shared by numpy (below) and plain Python (narrow layers)
        visited = np.frombuffer(vis, dtype=np.uint8)
        visited[init_codes] = 1
        order = [init_codes]
        frontier = init_codes
        found = len(init_codes)
        py = None  # Python lists of the graph, for narrow layers of small graphs
        narrow = 0  # states expanded in narrow layers so far
        while frontier.size:
            if frontier.size <= 16:  # narrow layers: plain Python is cheaper than numpy calls
                cur = frontier.tolist()
                run = []  # the states found in consecutive narrow layers, in order
                while cur and len(cur) <= 16:
                    narrow += len(cur)
                    # the lists cost a pass over the whole graph: only for many narrow layers
                    if py is None and narrow > 256 and len(col_s) <= 1 << 20:
                        py = (indptr.tolist(), col_s.tolist())
                    nxt = []
                    if py is not None:
                        ip, cl = py
                        for st in cur:
                            for t in cl[ip[st]:ip[st + 1]]:
                                if not vis[t]:
                                    vis[t] = 1
                                    nxt.append(t)
                    else:
                        for st in cur:
                            for t in col_s[indptr[st]:indptr[st + 1]].tolist():
                                if not vis[t]:
                                    vis[t] = 1
                                    nxt.append(t)
                    run.extend(nxt)
                    found += len(nxt)
                    if self.max_states is not None and found > self.max_states:
                        raise LimitExceeded(f"the model has more than {self.max_states} states")
                    cur = nxt
                if run:
                    order.append(np.array(run, dtype=np.int64))
                # empty, or a wide layer (already in ``order``) that the numpy branch expands
                frontier = np.array(cur, dtype=np.int64)
                continue
            else:
                nb = col_s[concat_ranges(indptr[frontier], indptr[frontier + 1])]
                nb = nb[visited[nb] == 0]
                if not nb.size:
                    break
                u, first = unique(nb, return_index=True)
                frontier = u[np.argsort(first, kind="stable")].astype(np.int64)
                visited[frontier] = 1
            order.append(frontier)
            found += len(frontier)
            if self.max_states is not None and found > self.max_states:
                raise LimitExceeded(f"the model has more than {self.max_states} states")
        order = np.concatenate(order)
        if invalid[order].any() or (not self.fix_deadlocks and dead_s[order].any()):
            return None
        if multi_c:
            multi_r = np.concatenate(multi_c)[order]
            if multi_r.any():
                self._note_overlap(order[multi_r], first=True)
        n = len(order)
        index_of = np.full(space, -1, dtype=np.int32)
        index_of[order] = np.arange(n, dtype=np.int32)
        # gather the reachable rows in the new order, in chunks (peak memory)
        cps = rg_s[order + 1] - rg_s[order]
        rg = np.zeros(n + 1, dtype=np.int64)
        np.cumsum(cps, out=rg[1:])
        ch = concat_ranges(rg_s[order], rg_s[order + 1])
        ca = act_s[ch]
        pcs = rs_s[ch + 1] - rs_s[ch]
        rs = np.zeros(len(ch) + 1, dtype=np.int64)
        np.cumsum(pcs, out=rs[1:])
        del pcs
        m = int(rs[-1])
        col = np.empty(m, dtype=np.int32)
        prob = np.empty(m, dtype=np.float64)
        step = 1 << 18
        for a in range(0, len(ch), step):
            part = ch[a:a + step]
            e = concat_ranges(rs_s[part], rs_s[part + 1])
            lo = int(rs[a])
            tgt = index_of[col_s[e]]
            ech = np.repeat(np.arange(len(part)), rs_s[part + 1] - rs_s[part])
            o = lexsort((tgt, ech))  # successors of a choice by index, as in Storm
            col[lo:lo + len(e)] = tgt[o]
            prob[lo:lo + len(e)] = prob_s[e][o]
        del col_s, prob_s
        S_all = self.decode(order)
        return rg, rs, col, prob, ca, S_all, dead_s[order]

    def _note_overlap(self, codes: np.ndarray, first: bool) -> None:
        """Count reachable DTMC states with several enabled choices; keep the first."""
        if first:
            self._overlap = int(codes[0])
        self._overlaps += len(codes)

    def _warn_overlap(self) -> None:
        """One :class:`ModelWarning` for a DTMC whose commands overlap (see
        :func:`~pmc_kit.prism.overlap.overlap_message`)."""
        from .overlap import overlap_message
        code = np.array([self._overlap], dtype=np.int64)
        S = self.decode(code)
        ch_pos, ch_gen, ch_key = self._expand(S, code)[:3]
        msg = overlap_message(self.groups, self.action_names, self.mod_names, ch_gen, ch_key,
                              self.state_name(S, 0), self._overlaps - 1, self.p.source)
        warnings.warn(ModelWarning(msg), stacklevel=4)

    def _assemble(self, res, n_init: int, t0: float) -> BuildResult:
        if self.kind == "dtmc" and self._overlap is not None:
            self._warn_overlap()
        rg, rs, col, prob, ca, S_all, dl = res
        n = len(rg) - 1
        labels = {}
        for name, c in self.labels:
            labels[name] = evaluate(c, S_all, n)
        init_mask = np.zeros(n, dtype=bool)
        init_mask[:n_init] = True
        labels["init"] = init_mask
        labels["deadlock"] = dl
        model = SparseMDP._adopt(rg, rs, col, prob, ca, self.action_names, labels,
                                 np.arange(n_init, dtype=np.int32), self.kind,
                                 tuple(v.name for v in self.vars), S_all.T,
                                 variable_types=tuple("bool" if v.is_bool else "int"
                                                      for v in self.vars), validate=False)
        ndead = int(dl.sum())
        if ndead:
            log.warning("%d deadlock state(s) fixed with self-loops (label \"deadlock\")", ndead)
        return BuildResult(model, ndead, time.perf_counter() - t0,
                           {k: v[1] for k, v in self.consts.items()})

    def _expand(self, S, frontier, invalid=None):
        """All choices of a frontier (``S`` its decoded states).

        Returns per choice its frontier position, group, combination key and
        action, and per transition entry its choice, successor code and
        probability.  A synchronised choice is folded module by module: the
        partial choices built from the first modules are extended by every
        enabled command of the next module (product of the distributions).

        With ``invalid`` (a bool array over the batch) errors do not raise:
        the states where they happen are marked instead.
        """
        k = S.shape[1]
        mod_names = self.mod_names
        strict = invalid is None
        blocks: dict[int, tuple] = {}

        def block(c: _Command):
            """(enabled mask, enabled positions, [(prob, code delta) per update])
            of command c on this frontier; prob is a scalar when constant."""
            b = blocks.get(c.index)
            if b is not None:
                return b
            en = evaluate(c.guard, S, k)
            idx = en.nonzero()[0]
            if not idx.size:
                b = blocks[c.index] = (en, idx, None)
                return b
            m = len(idx)
            Sx = S[:, idx]
            ups = []
            total = None if c.const_probs else np.zeros(m)
            for u in c.updates:
                if u.prob is None:
                    p = 1.0
                elif u.prob.is_const:
                    p = float(u.prob.const)
                    if (p < 0 or not np.isfinite(p)) and not strict:
                        invalid[idx] = True
                        p = 0.0
                    elif p < 0 or not np.isfinite(p):
                        raise self.error(f"{c.describe(mod_names)} has an update probability "
                                         f"{p:.10g} in state {self.state_name(Sx, 0)}",
                                         self._node(c))
                else:
                    p = evaluate(u.prob, Sx, m).astype(np.float64)
                    nb = ((p < 0) | ~np.isfinite(p)).nonzero()[0]
                    if nb.size and not strict:
                        invalid[idx[nb]] = True
                        p[nb] = 0.0
                    elif nb.size:
                        i = int(nb[0])
                        raise self.error(f"{c.describe(mod_names)} has an update probability "
                                         f"{float(p[i]):.10g} in state {self.state_name(Sx, i)}",
                                         self._node(c))
                if total is not None:
                    total += p
                delta = np.zeros(m, dtype=np.int64)
                for j, ex in u.assign:
                    vals = evaluate(ex, Sx, m)
                    var = self.vars[j]
                    oob = (vals < var.low) | (vals > var.high)
                    if oob.any():
                        if not np.isscalar(p):
                            oob &= p > 0
                        elif p == 0:
                            oob[:] = False
                        if oob.any() and not strict:
                            invalid[idx[oob]] = True
                        elif oob.any():
                            i = int(oob.nonzero()[0][0])
                            raise self.error(
                                f"{c.describe(mod_names)} sets {var.name} to {int(vals[i])}, "
                                f"outside its range [{var.low}..{var.high}], in state "
                                f"{self.state_name(Sx, i)}", self._node(c))
                        vals = np.clip(vals, var.low, var.high)
                    st = self.stride[j]
                    if st == 1:
                        delta += vals
                        delta -= Sx[j]
                    else:
                        delta += (vals - Sx[j]) * st
                ups.append((p, delta))
            if total is not None:
                bad = (np.abs(total - 1.0) > SUM_TOL).nonzero()[0]
                if bad.size and not strict:
                    invalid[idx[bad]] = True
                elif bad.size:
                    i = int(bad[0])
                    raise self.error(f"the probabilities of {c.describe(mod_names)} sum to "
                                     f"{total[i]:.10g}, not 1, in state {self.state_name(Sx, i)}",
                                     self._node(c))
            b = blocks[c.index] = (en, idx, ups)
            return b

        def rank_of(c: _Command):
            r = ranks.get(c.index)
            if r is None:
                idx = blocks[c.index][1]
                r = ranks[c.index] = np.full(k, -1, dtype=np.int64)
                r[idx] = np.arange(len(idx))
            return r

        ranks: dict[int, np.ndarray] = {}
        out_pos, out_gen, out_key, out_act = [], [], [], []
        out_ech, out_code, out_prob = [], [], []
        nch = 0
        for gi, (ai, per_module) in enumerate(self.groups):
            # partial choices: pos, key, written; entries: choice, delta, prob
            pos = key = wr = None
            ech = edelta = eprob = None
            for mi, cmds in enumerate(per_module):
                n_pos, n_key, n_wr, n_ech, n_delta, n_prob = [], [], [], [], [], []
                nc = 0
                for ci, c in enumerate(cmds):
                    en, idx, ups = block(c)
                    if ups is None:
                        continue
                    if pos is None:  # first module: the command's own choices
                        m = len(idx)
                        ids = np.arange(nc, nc + m)
                        n_pos.append(idx)
                        n_key.append(np.full(m, ci, dtype=np.int64))
                        n_wr.append(np.full(m, c.written, dtype=np.int64))
                        for p, d in ups:
                            n_ech.append(ids)
                            n_delta.append(d)
                            n_prob.append(np.full(m, p) if np.isscalar(p) else p)
                        nc += m
                        continue
                    sel = en[pos]
                    sel_ids = sel.nonzero()[0]
                    if not sel_ids.size:
                        continue
                    if c.written:
                        clash = (wr[sel_ids] & c.written) != 0
                        if clash.any() and not strict:
                            invalid[pos[sel_ids[clash]]] = True
                        elif clash.any():
                            j = (int(wr[sel_ids][clash][0]) & c.written).bit_length() - 1
                            raise self.error(
                                f"variable {self.vars[j].name!r} is updated by more than one of "
                                f"the modules synchronising on [{c.action}] (module "
                                f"{mod_names[c.module]} and another)", self._node(c))
                    newid = np.full(len(pos), -1, dtype=np.int64)
                    newid[sel_ids] = np.arange(nc, nc + len(sel_ids))
                    n_pos.append(pos[sel_ids])
                    n_key.append(key[sel_ids] * len(cmds) + ci)
                    n_wr.append(wr[sel_ids] | c.written)
                    e_ids = sel[ech].nonzero()[0]
                    e_new = newid[ech[e_ids]]
                    r = rank_of(c)[pos[ech[e_ids]]]
                    for p, d in ups:
                        n_ech.append(e_new)
                        n_delta.append(edelta[e_ids] + d[r])
                        n_prob.append(eprob[e_ids] * (p if np.isscalar(p) else p[r]))
                    nc += len(sel_ids)
                if not nc:
                    pos = None
                    break
                pos = np.concatenate(n_pos)
                key = np.concatenate(n_key)
                wr = np.concatenate(n_wr)
                ech = np.concatenate(n_ech)
                edelta = np.concatenate(n_delta)
                eprob = np.concatenate(n_prob)
            if pos is None or not len(pos):
                continue
            keep = eprob > 0
            out_pos.append(pos)
            out_gen.append(np.full(len(pos), gi, dtype=np.int64))
            out_key.append(key)
            out_act.append(np.full(len(pos), ai, dtype=np.int64))
            out_ech.append(ech[keep] + nch)
            out_code.append(frontier[pos[ech[keep]]] + edelta[keep])
            out_prob.append(eprob[keep])
            nch += len(pos)
        cat = lambda xs, dt: np.concatenate(xs) if xs else np.zeros(0, dt)  # noqa: E731
        return (cat(out_pos, np.int64), cat(out_gen, np.int64), cat(out_key, np.int64),
                cat(out_act, np.int64), cat(out_ech, np.int64), cat(out_code, np.int64),
                cat(out_prob, np.float64))

    def _node(self, c: _Command):
        return A.Ident("", c.line, c.column)


def build(program: A.Program, constants: Mapping[str, object] | None = None, *,
          fix_deadlocks: bool = True, max_states: int | None = None) -> BuildResult:
    """Build ``program`` and return the model with build information."""
    return _Builder(program, constants, fix_deadlocks, max_states).run()


def build_model(program: A.Program, constants: Mapping[str, object] | None = None, *,
                fix_deadlocks: bool = True, max_states: int | None = None) -> SparseMDP:
    """Build the reachable state space of ``program`` as a :class:`SparseMDP`.

    ``constants`` gives values for the undefined constants (``{"N": 10, "p": 0.3}``,
    ``{"N": "10"}`` or the text ``"N=10,p=0.3"``; see :mod:`pmc_kit.prism.constants`:
    constants that the model defines cannot be given).  Deadlock states get a self-loop
    and the label ``deadlock`` (``fix_deadlocks=False`` raises ModelError
    instead).  Labels ``init`` and ``deadlock`` are always present.
    """
    return build(program, constants, fix_deadlocks=fix_deadlocks, max_states=max_states).model


@dataclass(frozen=True)
class Rewards:
    """A reward structure evaluated on a built model.

    ``state[s]`` sums the state-reward items whose guard holds in ``s``;
    ``choice[a]`` sums the transition-reward items ``[act] guard : value``
    whose action is that of choice ``a`` (``[]`` matches unlabelled choices)
    and whose guard holds in the choice's state.
    """

    name: str
    state: np.ndarray
    choice: np.ndarray


def build_rewards(program: A.Program, model: SparseMDP,
                  constants: Mapping[str, object] | None = None) -> dict[str, Rewards]:
    """Evaluate the reward structures of ``program`` on ``model`` (built from it).

    Unnamed structures are called ``""`` (the first) and ``"#2"``, ``"#3"``, ...
    For a DTMC whose state had several enabled commands (merged uniformly)
    the choice is unlabelled, so only ``[]`` transition rewards apply to it.
    """
    b = _Builder(program, constants, True, None)
    if model.variables != tuple(v.name for v in b.vars) or model.valuations is None:
        raise ModelError("the model was not built from this program (its variables differ)")
    S = np.ascontiguousarray(model.valuations.T)
    n, c = model.num_states, model.num_choices
    scope = b.scope()
    out: dict[str, Rewards] = {}
    cs = model.choice_state
    for i, rs in enumerate(program.rewards):
        name = rs.name if rs.name is not None else ("" if "" not in out else f"#{i + 1}")
        if name in out:
            raise b.error(f"reward structure {name!r} is defined twice", rs.items[0] if rs.items else rs)
        st = np.zeros(n)
        ch = np.zeros(c)
        for item in rs.items:
            g = compile_expr(item.guard, scope)
            if g.type != "bool":
                raise b.error(f"a reward guard must be Boolean, not {g.type}", item.guard)
            v = compile_expr(item.value, scope)
            if v.type == "bool":
                raise b.error("a reward must be a number, not bool", item.value)
            holds = evaluate(g, S, n)
            val = evaluate(v, S, n).astype(np.float64)
            if item.action is None:
                st += np.where(holds, val, 0.0)
            else:
                if item.action not in model.action_names:
                    continue
                ai = model.action_names.index(item.action)
                sel = (model.choice_action == ai) & holds[cs]
                ch[sel] += val[cs[sel]]
        st.flags.writeable = False
        ch.flags.writeable = False
        out[name] = Rewards(name, st, ch)
    return out
