"""Benchmark of the checker's graph algorithms and reachability numerics.

Usage::

    python bench/graph.py                 # 10^5 states
    python bench/graph.py --states 1000000 --kinds random grid

Two model families, built vectorised:

* ``random``: every state has ``--choices`` choices with ``--succ`` uniformly
  random successors (probabilities multiples of 1/8), 1% absorbing targets,
  1% absorbing sinks, and a local "stay" choice on 5% of the states (end components).
* ``grid``: a ``k x k`` grid world with actions N/E/S/W/wait; a move succeeds with
  0.8, slips sideways with 0.09 each and falls into a hole with 0.02; target in
  one corner.  Every state is undecided for ``Pmax`` and the ``wait`` self-loops
  are end components that interval iteration must collapse.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from pmc_kit.checker.graph import prob0a, prob0e, prob1a, prob1e, scc, structure
from pmc_kit.checker.mec import mec_decomposition
from pmc_kit.checker.reach import bounded_reach, pmax, pmin
from pmc_kit.explicit import SparseMDP


def random_mdp(n: int, choices: int = 2, succ: int = 4, seed: int = 0) -> SparseMDP:
    rng = np.random.default_rng(seed)
    kind = rng.random(n)
    absorbing = kind < 0.02
    local = (kind >= 0.02) & (kind < 0.07)
    nch = np.where(absorbing, 1, choices)
    rg = np.zeros(n + 1, np.int64)
    np.cumsum(nch, out=rg[1:])
    c = int(rg[-1])
    cstate = np.repeat(np.arange(n), nch)
    first = rg[:-1]
    ns = np.full(c, succ)
    ns[first[absorbing]] = 1
    ns[first[local]] = 1
    rs = np.zeros(c + 1, np.int64)
    np.cumsum(ns, out=rs[1:])
    m = int(rs[-1])
    echoice = np.repeat(np.arange(c), ns)
    col = rng.integers(0, n, size=m).astype(np.int32)
    single = ns[echoice] == 1
    col[single] = cstate[echoice[single]]  # self-loops: absorbing / local choices
    # probabilities: (1 + w) / sum, multiples of 1/8 for succ = 4
    w = np.full(m, 1.0 / succ)
    w[single] = 1.0
    labels = {"target": absorbing & (kind < 0.01), "sink": absorbing & (kind >= 0.01)}
    return SparseMDP(rg, rs, col, w, np.zeros(c, np.int32), ("a",), labels, [0], validate=False)


def grid_mdp(k: int) -> SparseMDP:
    n = k * k + 1  # last state: hole
    hole = n - 1
    x, y = np.divmod(np.arange(k * k), k)
    moves = np.array([(-1, 0), (0, 1), (1, 0), (0, -1)])

    def dest(dx, dy):
        nx, ny = np.clip(x + dx, 0, k - 1), np.clip(y + dy, 0, k - 1)
        return nx * k + ny

    cols, probs = [], []
    for a in range(4):
        d, l, r = moves[a], moves[(a + 1) % 4], moves[(a + 3) % 4]
        cols.append(np.stack([dest(*d), dest(*l), dest(*r), np.full(k * k, hole)], 1))
        probs.append(np.tile([0.8, 0.09, 0.09, 0.02], (k * k, 1)))
    cols.append(np.stack([np.arange(k * k)] * 4, 1))  # wait (duplicate entries merged below)
    probs.append(np.tile([1.0, 0.0, 0.0, 0.0], (k * k, 1)))
    C = np.stack(cols, 1).reshape(-1, 4)  # state-major: 5 choices per state
    P = np.stack(probs, 1).reshape(-1, 4)
    target = np.zeros(n, bool)
    target[k * k - 1] = True
    keep = P > 0
    ns = keep.sum(1)
    ns = np.concatenate([ns, [1]])
    rs = np.zeros(len(ns) + 1, np.int64)
    np.cumsum(ns, out=rs[1:])
    col = np.concatenate([C[keep], [hole]])
    prob = np.concatenate([P[keep], [1.0]])
    rg = np.concatenate([np.arange(0, 5 * k * k + 1, 5), [5 * k * k + 1]])
    hole_mask = np.zeros(n, bool)
    hole_mask[hole] = True
    return SparseMDP(rg, rs, col, prob, np.zeros(len(ns), np.int32), ("a",),
                     {"target": target, "hole": hole_mask}, [0], validate=False)


def timed(label, f):
    t = time.perf_counter()
    out = f()
    dt = time.perf_counter() - t
    print(f"  {label:<28s} {dt:8.3f} s")
    return out


def run(model: SparseMDP, precision: float) -> None:
    print(f"  states {model.num_states:,}  choices {model.num_choices:,}  "
          f"transitions {model.num_transitions:,}")
    T = model.labels["target"]
    timed("structure (cached indices)", lambda: structure(model).reverse_start)
    k, _ = timed("SCCs", lambda: scc(model))
    print(f"    {k:,} SCCs")
    dec = timed("MEC decomposition", lambda: mec_decomposition(model))
    print(f"    {dec.num_mecs:,} MECs, {dec.rounds} rounds")
    timed("prob0a + prob1e (Pmax 0/1)", lambda: (prob0a(model, T), prob1e(model, T)))
    timed("prob0e + prob1a (Pmin 0/1)", lambda: (prob0e(model, T), prob1a(model, T)))
    r = timed("Pmax interval + scheduler", lambda: pmax(model, T, precision=precision))
    print(f"    {r.iterations} iterations, bound {r.bound:.2e}, Pmax(s0) = {r.values[0]:.6f}")
    r = timed("Pmax optimistic + scheduler",
              lambda: pmax(model, T, precision=precision, method="optimistic"))
    print(f"    {r.iterations} iterations, bound {r.bound:.2e}, Pmax(s0) = {r.values[0]:.6f}")
    r = timed("Pmin interval + scheduler", lambda: pmin(model, T, precision=precision))
    print(f"    {r.iterations} iterations, bound {r.bound:.2e}, Pmin(s0) = {r.values[0]:.6f}")
    timed("bounded Pmax, 100 steps", lambda: bounded_reach(model, T, 100))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--states", type=int, nargs="+", default=[100_000])
    ap.add_argument("--kinds", nargs="+", default=["random", "grid"], choices=["random", "grid"])
    ap.add_argument("--precision", type=float, default=1e-10)
    args = ap.parse_args()
    for n in args.states:
        for kind in args.kinds:
            if kind == "random":
                print(f"random MDP, {n:,} states")
                model = random_mdp(n)
            else:
                k = int(round(n ** 0.5))
                print(f"grid world {k} x {k}")
                model = grid_mdp(k)
            run(model, args.precision)


if __name__ == "__main__":
    main()
