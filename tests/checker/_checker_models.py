"""Random models and exact brute-force oracles for the checker tests (the Storm runner
and the writer of Storm's explicit format are in tests/_storm.py)."""

from __future__ import annotations

import itertools
from fractions import Fraction

import numpy as np

from pmc_kit.explicit import SparseMDP

DEN = 8  # probabilities are multiples of 1/DEN: exact in binary floating point


def _composition(rng, total: int, parts: int) -> list[int]:
    cuts = sorted(rng.choice(np.arange(1, total), size=parts - 1, replace=False)) if parts > 1 else []
    bounds = [0, *cuts, total]
    return [bounds[i + 1] - bounds[i] for i in range(parts)]


def random_mdp_dict(rng, n: int, *, max_actions: int = 3, max_succ: int = 3,
                    p_absorb: float = 0.2, dtmc: bool = False, p_self: float = 0.3) -> dict:
    """``{s: {action: {t: p}}}`` with absorbing states, several actions and self-loops."""
    trans = {}
    for s in range(n):
        if rng.random() < p_absorb:
            trans[s] = {"a0": {s: 1.0}}
            continue
        k = 1 if dtmc else int(rng.integers(1, max_actions + 1))
        acts = {}
        for a in range(k):
            if rng.random() < p_self / 2:
                acts[f"a{a}"] = {s: 1.0}
                continue
            j = int(rng.integers(1, min(max_succ, n) + 1))
            succ = rng.choice(n, size=j, replace=False)
            parts = _composition(rng, DEN, j) if j <= DEN else [1] * j
            acts[f"a{a}"] = {int(t): w / DEN for t, w in zip(succ, parts)}
        trans[s] = acts
    return trans


def random_model(rng, n: int, *, p_target: float = 0.12, **kw) -> tuple[SparseMDP, dict]:
    """A random model with labels ``target`` (at least one state) and ``stay``."""
    kw.setdefault("p_absorb", 0.3)
    trans = random_mdp_dict(rng, n, **kw)
    target = [s for s in range(n) if rng.random() < p_target] or [int(rng.integers(n))]
    stay = [s for s in range(n) if rng.random() < 0.7]
    kind = "dtmc" if kw.get("dtmc") else "mdp"
    m = SparseMDP.from_dict(trans, labels={"target": target, "stay": stay}, kind=kind)
    return m, trans


# ----------------------------------------------------------------------- exact oracle
def _solve_exact(A: list[list[Fraction]], b: list[Fraction]) -> list[Fraction]:
    k = len(b)
    M = [row[:] + [b[i]] for i, row in enumerate(A)]
    for c in range(k):
        piv = next(r for r in range(c, k) if M[r][c] != 0)
        M[c], M[piv] = M[piv], M[c]
        inv = 1 / M[c][c]
        M[c] = [x * inv for x in M[c]]
        for r in range(k):
            if r != c and M[r][c] != 0:
                f = M[r][c]
                M[r] = [x - f * y for x, y in zip(M[r], M[c])]
    return [M[i][k] for i in range(k)]


def exact_dtmc_reach(P: list[dict[int, Fraction]], target: set[int], stay: set[int]) -> list[Fraction]:
    """Exact ``P(stay U target)`` of a DTMC given as rows ``{t: p}``."""
    n = len(P)
    # states that can reach target through stay states
    can = set(target)
    changed = True
    while changed:
        changed = False
        for s in range(n):
            if s not in can and s in stay and any(t in can and p > 0 for t, p in P[s].items()):
                can.add(s)
                changed = True
    unk = [s for s in range(n) if s in can and s not in target]
    idx = {s: i for i, s in enumerate(unk)}
    A = [[Fraction(0)] * len(unk) for _ in unk]
    b = [Fraction(0)] * len(unk)
    for s in unk:
        i = idx[s]
        A[i][i] += 1
        for t, p in P[s].items():
            if t in target:
                b[i] += p
            elif t in idx:
                A[i][idx[t]] -= p
    x = _solve_exact(A, b) if unk else []
    val = [Fraction(0)] * n
    for s in target:
        val[s] = Fraction(1)
    for s in unk:
        val[s] = x[idx[s]]
    return val


def exact_opt_reach(trans: dict, target, stay) -> tuple[list[Fraction], list[Fraction]]:
    """Exact ``(Pmax, Pmin)`` by enumerating all memoryless deterministic schedulers."""
    n = len(trans)
    target, stay = set(target), set(stay)
    acts = [list(trans[s].values()) for s in range(n)]
    best_max = [Fraction(-1)] * n
    best_min = [Fraction(2)] * n
    for pick in itertools.product(*[range(len(a)) for a in acts]):
        P = [{t: Fraction(p).limit_denominator(1 << 20) for t, p in acts[s][pick[s]].items()}
             for s in range(n)]
        v = exact_dtmc_reach(P, target, stay)
        best_max = [max(x, y) for x, y in zip(best_max, v)]
        best_min = [min(x, y) for x, y in zip(best_min, v)]
    return best_max, best_min


def num_schedulers(trans: dict) -> int:
    out = 1
    for s in trans:
        out *= len(trans[s])
    return out


def exact_dtmc_steps(P: list[dict[int, Fraction]], done: set[int]) -> list[Fraction | None]:
    """Exact expected number of steps of a DTMC until it enters ``done`` (0 on ``done``;
    ``None`` where ``done`` is not reached almost surely)."""
    n = len(P)
    # states that can reach done; the others, and those that can reach them, never finish a.s.
    can = set(done)
    changed = True
    while changed:
        changed = False
        for s in range(n):
            if s not in can and any(t in can and p > 0 for t, p in P[s].items()):
                can.add(s)
                changed = True
    bad = set(range(n)) - can
    changed = True
    while changed:
        changed = False
        for s in range(n):
            if s not in bad and s not in done and any(t in bad and p > 0 for t, p in P[s].items()):
                bad.add(s)
                changed = True
    unk = [s for s in range(n) if s not in done and s not in bad]
    idx = {s: i for i, s in enumerate(unk)}
    A = [[Fraction(0)] * len(unk) for _ in unk]
    b = [Fraction(1)] * len(unk)
    for s in unk:
        i = idx[s]
        A[i][i] += 1
        for t, p in P[s].items():
            if t in idx:
                A[i][idx[t]] -= p
    x = _solve_exact(A, b) if unk else []
    out: list[Fraction | None] = [None] * n
    for s in done:
        out[s] = Fraction(0)
    for s in unk:
        out[s] = x[idx[s]]
    return out


def _exact_rows(trans: dict, pick) -> list[dict[int, Fraction]]:
    acts = [list(trans[s].values()) for s in range(len(trans))]
    return [{t: Fraction(p).limit_denominator(1 << 20) for t, p in acts[s][pick[s]].items()}
            for s in range(len(trans))]


def exact_lex_opt(trans: dict, target, stay, maximize: bool):
    """The lexicographic optimum over memoryless deterministic schedulers, exactly: the
    optimal values ``v`` of ``P(stay U target)`` (max or min), and among the schedulers
    optimal in every state the least expected number of steps ``t`` until a target state
    or a state of value 0 is entered (pointwise minimum; ``None`` where infinite)."""
    n = len(trans)
    target, stay = set(target), set(stay)
    picks = list(itertools.product(*[range(len(trans[s])) for s in range(n)]))
    vals = [exact_dtmc_reach(_exact_rows(trans, p), target, stay) for p in picks]
    opt = [max(v[s] for v in vals) if maximize else min(v[s] for v in vals) for s in range(n)]
    done = target | {s for s in range(n) if opt[s] == 0}
    best: list[Fraction | None] = [None] * n
    for p, v in zip(picks, vals):
        if v != opt:
            continue
        t = exact_dtmc_steps(_exact_rows(trans, p), done)
        best = [b if x is None else (x if b is None else min(b, x)) for b, x in zip(best, t)]
    return opt, best


def exact_scheduler_value_steps(trans: dict, pick, target, stay, done):
    """Exact values and expected steps to ``done`` of the memoryless scheduler ``pick``
    (one action index per state, in the order of ``trans[s]``)."""
    P = _exact_rows(trans, pick)
    return exact_dtmc_reach(P, set(target), set(stay)), exact_dtmc_steps(P, set(done))


# ----------------------------------------------------------------------- slow chains
def leaky_chain(N: int, p: float, q: float, *, mdp: bool = False) -> SparseMDP:
    """The chain of ``models/leaky_chain.prism`` (``_mdp.prism`` with ``mdp``) as a
    SparseMDP: states ``0..N``, ``0`` and ``N`` absorbing (``goal`` = ``N``); an inner state
    moves right w.p. ``q``, left w.p. ``p``, else stays; the MDP may also swap ``p`` and ``q``."""
    trans = {}
    for i in range(N + 1):
        if i in (0, N):
            trans[i] = {"end": {i: 1.0}}
            continue
        trans[i] = {"right": {i + 1: q, i - 1: p, i: 1.0 - p - q}}
        if mdp:
            trans[i]["left"] = {i + 1: p, i - 1: q, i: 1.0 - p - q}
    return SparseMDP.from_dict(trans, labels={"goal": [N], "ruin": [0]}, initial=N // 2,
                               kind="mdp" if mdp else "dtmc")


def leaky_chain_exact(N: int, p: float, q: float, s: int) -> Fraction:
    """Exact ``P(F goal)`` from ``s`` in :func:`leaky_chain`'s DTMC (gambler's ruin):
    ``(1 - r^s) / (1 - r^N)`` with ``r = p / q``, or ``s / N`` if ``p = q``.  (The MDP's
    ``Pmax`` is this with the larger of the two as ``q``, its ``Pmin`` with the smaller.)"""
    p, q = Fraction(p), Fraction(q)
    if p == q:
        return Fraction(s, N)
    r = p / q
    return (1 - r ** s) / (1 - r ** N)


def leaky_chain_value(N: int, p: float, q: float, s: int) -> float:
    """:func:`leaky_chain_exact` to 60 significant digits (``decimal``; fast for long
    chains, where the exact rational has hundreds of thousands of digits), as a float."""
    import decimal
    with decimal.localcontext() as ctx:
        ctx.prec = 60
        P, Q = decimal.Decimal(p), decimal.Decimal(q)  # exact: binary fractions
        if P == Q:
            return float(decimal.Decimal(s) / decimal.Decimal(N))
        r = P / Q
        return float((1 - r ** s) / (1 - r ** N))
