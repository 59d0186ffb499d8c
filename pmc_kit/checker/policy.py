"""Policies: verification against the ground truth, and scheduler files.

A *policy* can be given as

* a memoryless policy on model states: a sequence of length ``n`` of action names
  or of global choice indices, or a dict ``{state: action}``;
* a policy on (model state, automaton state) pairs: a dict ``{(s, q): action}``
  (missing pairs are an error if they are reachable);
* a callable ``policy(s, q) -> action`` (``q`` is the automaton state);
* a :class:`FiniteMemoryPolicy`, e.g. read back from a scheduler file written by
  ``pmckit check --scheduler``.

An action is an action name (``"up"``) or a global choice index (``int``).  The
policy, run on the product with the task's DRA, induces a DTMC; its probability of
satisfying the formula is computed exactly as in :func:`~pmc_kit.checker.ltl.check`
(accepting bottom SCCs, then reachability), and printed beside the optimum.
"""

from __future__ import annotations

import csv
import io
import json
from dataclasses import dataclass, replace
from typing import Mapping, Sequence

import numpy as np

from .._arrays import unique
from ..errors import ModelError
from ..explicit.mdp import SparseMDP
from .dtmc import induced_dtmc
from .product import Product, build_product
from .reach import bounded_reach, reach_prob

__all__ = ["FiniteMemoryPolicy", "PolicyResult", "product_choices", "verify_policy",
           "scheduler_rows", "write_scheduler", "read_policy"]

SCHEDULER_FORMAT = "pmc_kit-scheduler"


@dataclass(frozen=True)
class FiniteMemoryPolicy:
    """A policy on (model state, automaton state) pairs: ``table[(s, q)] = action``."""

    table: Mapping[tuple[int, int], object]
    automaton_hoa: str | None = None
    formula: str | None = None

    def __call__(self, s: int, q: int):
        return self.table[(int(s), int(q))]


def _choice_for(model: SparseMDP, s: int, action, where: str) -> int:
    lo, hi = int(model.row_group_start[s]), int(model.row_group_start[s + 1])
    if isinstance(action, (int, np.integer)) and not isinstance(action, bool):
        c = int(action)
        if lo <= c < hi:
            return c
        raise ModelError(f"the policy picks choice {c} in {where}, whose choices are {lo}..{hi - 1}")
    names = [model.action_names[a] for a in model.choice_action[lo:hi]]
    if action in names:
        return lo + names.index(action)
    shown = ", ".join(repr(x) for x in names)
    raise ModelError(f"the policy picks action {action!r} in {where}, which has the actions {shown}")


def product_choices(product: Product, policy) -> np.ndarray:
    """``int32[N]``: the product choice a policy takes in every product state."""
    model = product.model
    N = product.num_states
    rg_p = product.mdp.row_group_start
    rg = model.row_group_start
    s_all, q_all = product.orig_s, product.orig_q
    n = model.num_states

    def where(s, q=None):
        name = model.state_name(s)
        return f"state {name}" + ("" if q is None else f" with automaton state {q}")

    model_choice = np.empty(N, np.int64)
    if isinstance(policy, FiniteMemoryPolicy) or isinstance(policy, Mapping) and policy and \
            isinstance(next(iter(policy)), tuple):
        table = policy.table if isinstance(policy, FiniteMemoryPolicy) else policy
        for p in range(N):
            key = (int(s_all[p]), int(q_all[p]))
            if key not in table:
                raise ModelError(f"the policy has no action for the reachable pair {where(*key)}")
            model_choice[p] = _choice_for(model, key[0], table[key], where(*key))
    elif isinstance(policy, Mapping):
        per_state = {}
        for s in unique(s_all):
            s = int(s)
            if s not in policy:
                raise ModelError(f"the policy has no action for the reachable {where(s)}")
            per_state[s] = _choice_for(model, s, policy[s], where(s))
        model_choice[:] = [per_state[int(s)] for s in s_all]
    elif callable(policy):
        cache: dict[tuple[int, int], int] = {}
        for p in range(N):
            key = (int(s_all[p]), int(q_all[p]))
            if key not in cache:
                cache[key] = _choice_for(model, key[0], policy(*key), where(*key))
            model_choice[p] = cache[key]
    else:
        arr = np.asarray(policy)
        if arr.shape != (n,):
            raise ModelError(f"a memoryless policy needs one action per model state ({n}), "
                             f"got {arr.shape[0] if arr.ndim else 'a scalar'}")
        if arr.dtype.kind in "iu":
            bad = (arr < rg[:-1]) | (arr >= rg[1:])
            if bad.any():
                s = int(np.argmax(bad))
                _choice_for(model, s, int(arr[s]), where(s))  # raises with the message
            model_choice[:] = arr[s_all]
        else:
            per_state = {}
            for s in unique(s_all):
                s = int(s)
                per_state[s] = _choice_for(model, s, arr[s].item() if hasattr(arr[s], "item")
                                           else arr[s], where(s))
            model_choice[:] = [per_state[int(s)] for s in s_all]
    local = model_choice - rg[s_all]
    return (rg_p[:-1] + local).astype(np.int32)


@dataclass(eq=False)
class PolicyResult:
    """The answer of :func:`verify_policy` (values at the initial state; minimum over several)."""

    value: float
    optimum: float | None
    bounded: float | None
    horizon: int | None
    expected_reward: float | None
    product: Product
    choices: np.ndarray

    @property
    def ratio(self) -> float | None:
        if self.optimum is None:
            return None
        if self.optimum == 0:
            return 1.0 if self.value == 0 else float("inf")
        return self.value / self.optimum

    def summary(self) -> str:
        s = f"policy {self.value:.4f}"
        if self.optimum is not None:
            s += f", optimum {self.optimum:.4f}"
            r = self.ratio
            if r is not None and np.isfinite(r):
                s += f", {100 * r:.1f}%"
        if self.bounded is not None:
            s += f"; within {self.horizon} steps {self.bounded:.4f}"
        return s


def verify_policy(model: SparseMDP, formula, policy, *, optimum: bool = True,
                  horizon: int | None = None, reward: Sequence[float] | None = None,
                  dra=None, labels=None) -> PolicyResult:
    """The exact probability that ``policy`` satisfies ``formula`` on ``model``.

    Parameters
    ----------
    model : SparseMDP
    formula : Formula or str
    policy : see the module docstring
    optimum : bool
        Also compute ``Pmax`` for comparison.
    horizon : int, optional
        Also the probability of entering an accepting automaton state (one in some
        ``Inf_i``) within ``horizon`` steps, the paper's episode success.
    reward : float[n], or an object with ``state: float[n]`` and ``choice: float[c]``
        arrays (a PRISM reward structure, see :func:`pmc_kit.prism.build_rewards`), optional
        Also the expected reward accumulated until an accepting automaton state is
        entered (``inf`` if that does not happen almost surely).
    dra : DRA, optional
        The automaton the policy's automaton states refer to (default: translate).
    """
    from ..ltl import parse_ltl
    from .ltl import accepting_components, check

    phi = parse_ltl(formula) if isinstance(formula, str) else formula
    if dra is None and isinstance(policy, FiniteMemoryPolicy) and policy.automaton_hoa:
        from ..automata import parse_hoa
        dra = parse_hoa(policy.automaton_hoa)
    if dra is None:
        from ..automata import translate
        dra = translate(phi)
    prod = build_product(model, dra, labels=labels)
    choices = product_choices(prod, policy)
    chain = induced_dtmc(prod.mdp, choices)
    ind = replace(prod, mdp=chain)
    acc, _, _ = accepting_components(ind)
    res = reach_prob(chain, acc, method="linear", scheduler=False)
    init = np.asarray(prod.mdp.initial)
    value = float(res.values[init].min())
    opt = None
    if optimum:
        opt = check(model, phi, dra=dra, labels=labels, scheduler=False).value
    bnd = None
    goal = prod.inf.any(axis=0)
    if horizon is not None:
        bnd = float(bounded_reach(chain, goal, int(horizon))[init].min())
    rew = None
    if reward is not None:
        from .reach import expected_reward
        if hasattr(reward, "state") and hasattr(reward, "choice"):
            r_state = np.asarray(reward.state, dtype=np.float64)
            r_choice = np.asarray(reward.choice, dtype=np.float64)
        else:
            r_state, r_choice = np.asarray(reward, dtype=np.float64), None
        if r_state.shape != (model.num_states,):
            raise ModelError(f"reward needs one value per model state ({model.num_states})")
        per_choice = None
        if r_choice is not None:
            if r_choice.shape != (model.num_choices,):
                raise ModelError(f"choice rewards need one value per choice ({model.num_choices})")
            per_choice = r_choice[prod.orig_choice[choices]]
        er = expected_reward(chain, goal, r_state[prod.orig_s], per_choice, scheduler=False)
        rew = float(er.values[init].max())
    return PolicyResult(value=value, optimum=opt, bounded=bnd, horizon=horizon,
                        expected_reward=rew, product=prod, choices=choices)


# -- scheduler files -------------------------------------------------------------
def scheduler_rows(product: Product, choices: np.ndarray) -> list[dict]:
    """One row per reachable product state: state valuation, indices, automaton state, action."""
    model = product.model
    rg = model.row_group_start
    mc = product.orig_choice[np.asarray(choices)]
    rows = []
    for p in range(product.num_states):
        s = int(product.orig_s[p])
        c = int(mc[p])
        if model.valuations is not None and model.variables:
            state = {v: int(x) for v, x in zip(model.variables, model.valuations[s])}
        else:
            state = {"s": s}
        rows.append({"state": state, "index": s, "dra": int(product.orig_q[p]),
                     "action": model.action_names[model.choice_action[c]],
                     "choice": c - int(rg[s])})
    return rows


def write_scheduler(path: str, product: Product, choices: np.ndarray, *, formula: str = "",
                    fmt: str | None = None) -> None:
    """Write a scheduler as JSON (default) or CSV (``.csv`` or ``fmt="csv"``), atomically."""
    from .._io import atomic_write
    rows = scheduler_rows(product, choices)
    fmt = fmt or ("csv" if str(path).endswith(".csv") else "json")
    if fmt == "csv":
        buf = io.StringIO()
        names = list(rows[0]["state"]) if rows else []
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(names + ["index", "dra", "action", "choice"])
        for r in rows:
            w.writerow([r["state"][k] for k in names] + [r["index"], r["dra"], r["action"],
                                                         r["choice"]])
        text = buf.getvalue()
    elif fmt == "json":
        try:
            from ..automata import to_hoa
            hoa = to_hoa(product.dra)
        except ImportError:  # pragma: no cover
            hoa = None
        doc = {"format": SCHEDULER_FORMAT, "version": 1, "formula": formula,
               "memory": "automaton state (the DRA of the formula)",
               "model": {"states": product.model.num_states,
                         "choices": product.model.num_choices},
               "automaton_hoa": hoa, "rows": rows}
        text = json.dumps(doc, indent=1) + "\n"
    else:
        raise ValueError(f"fmt: got {fmt!r}, expected one of ('json', 'csv')")
    atomic_write(path, text)


def read_policy(path: str, model: SparseMDP) -> FiniteMemoryPolicy:
    """Read a scheduler/policy file (JSON written by :func:`write_scheduler` or CSV)."""
    from .._io import read_text
    text = read_text(path)
    rows: list[dict]
    hoa = formula = None
    if str(path).endswith(".csv"):
        rd = csv.DictReader(io.StringIO(text))
        rows = []
        for r in rd:
            try:
                rows.append({"index": int(r["index"]), "dra": int(r["dra"]), "action": r["action"]})
            except (KeyError, ValueError) as e:
                raise ModelError(f"{path}: not a pmc_kit scheduler CSV ({e})") from None
    else:
        try:
            doc = json.loads(text)
        except json.JSONDecodeError as e:
            raise ModelError(f"{path}: not valid JSON (line {e.lineno}, column {e.colno}: "
                             f"{e.msg})") from None
        if not isinstance(doc, dict) or doc.get("format") not in (SCHEDULER_FORMAT, "pmc_kit-policy"):
            raise ModelError(f"{path}: not a pmc_kit scheduler or policy file "
                             f"(expected \"format\": \"{SCHEDULER_FORMAT}\")")
        rows = doc.get("rows", [])
        hoa, formula = doc.get("automaton_hoa"), doc.get("formula")
        m = doc.get("model", {})
        if m and (m.get("states") != model.num_states or m.get("choices") != model.num_choices):
            raise ModelError(f"{path}: the policy was made for a model with {m.get('states')} "
                             f"states and {m.get('choices')} choices, but this model has "
                             f"{model.num_states} states and {model.num_choices} choices")
    table: dict[tuple[int, int], object] = {}
    for r in rows:
        s = int(r["index"])
        if not 0 <= s < model.num_states:
            raise ModelError(f"{path}: state index {s} is out of range for this model")
        table[(s, int(r["dra"]))] = r["action"]
    return FiniteMemoryPolicy(table=table, automaton_hoa=hoa, formula=formula)

