"""PMC speed: an optimal accepting run on N x N grids with the paper's task, and the
expert's query time once the labels are fixed.

Usage:  python bench/plan.py [--sizes 10,50,100,200] [--queries 100000]
"""

from __future__ import annotations

import argparse
import os
import platform
import random
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _grids import paper_grid_prism  # noqa: E402

TASK = "F(A & F(B & F T)) & G F A & G F B & G !C"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="10,50,100,200")
    ap.add_argument("--queries", type=int, default=100_000)
    args = ap.parse_args()
    from pmc_kit.automata import translate
    from pmc_kit.planning import PMCExpert, build_rpa, synthesize
    from pmc_kit.explicit.ts import TransitionSystem
    from pmc_kit.ltl import parse_ltl
    from pmc_kit.prism import load_prism

    print(f"# machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    t0 = time.perf_counter()
    dra = translate(parse_ltl(TASK))
    t_tr = time.perf_counter() - t0
    print(f"# task: {TASK}: DRA {dra.num_states} states, {dra.num_pairs} pairs, {t_tr:.3f} s")
    print(f"# {'grid':<9} {'regions':>8} {'product':>9} {'ts s':>7} {'rpa s':>7} {'synth s':>8} "
          f"{'plan s':>7} {'cost':>7} {'expert us/query':>16} {'first query ms':>15}")
    with tempfile.TemporaryDirectory() as d:
        for n in [int(x) for x in args.sizes.split(",") if x]:
            path = os.path.join(d, f"grid{n}.prism")
            Path(path).write_text(paper_grid_prism(n), encoding="utf-8")
            m = load_prism(path)
            t0 = time.perf_counter()
            ts = TransitionSystem.from_mdp(m)
            t_ts = time.perf_counter() - t0
            t0 = time.perf_counter()
            rpa = build_rpa(ts, dra)
            t_rpa = time.perf_counter() - t0
            t0 = time.perf_counter()
            run = synthesize(rpa)
            t_syn = time.perf_counter() - t0
            expert = PMCExpert(ts, dra, run.rabin_sequence())
            rng = random.Random(0)
            qs = list(range(dra.num_states))
            t0 = time.perf_counter()
            expert.action(int(m.initial[0]), int(rpa.q[0]))
            t_first = time.perf_counter() - t0
            for q in qs:   # warm the per-letter-set caches once
                expert.action(0, q)
            pairs = [(rng.randrange(m.num_states), rng.choice(qs)) for _ in range(args.queries)]
            t0 = time.perf_counter()
            for s, q in pairs:
                expert.action(s, q)
            per = (time.perf_counter() - t0) / len(pairs) * 1e6
            print(f"  {n}x{n:<6} {ts.num_regions:>8} {rpa.num_states:>9} {t_ts:>7.3f} {t_rpa:>7.3f} "
                  f"{t_syn:>8.3f} {t_ts + t_rpa + t_syn:>7.3f} {run.cost:>7g} {per:>16.2f} "
                  f"{t_first * 1e3:>15.2f}", flush=True)


if __name__ == "__main__":
    main()
