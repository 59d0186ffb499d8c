"""Random small MDPs/DTMCs for differential tests, and their PRISM text for Storm."""

from __future__ import annotations

import random

import numpy as np

from pmc_kit.explicit import SparseMDP

APS = ("a", "b", "c")


def random_model(rng: random.Random, *, kind: str = "mdp", max_states: int = 7,
                 max_actions: int = 3, max_succ: int = 3, p_absorbing: float = 0.2,
                 deterministic: bool = False) -> SparseMDP:
    """A random model with labels a, b, c; probabilities are multiples of 1/8."""
    n = rng.randint(1, max_states)
    trans = {}
    for s in range(n):
        acts = {}
        k = 1 if kind == "dtmc" else rng.randint(1, max_actions)
        absorbing = rng.random() < p_absorbing
        for a in range(k):
            if absorbing:
                acts[f"a{a}"] = {s: 1.0}
                continue
            m = 1 if deterministic else rng.randint(1, min(max_succ, n))
            succ = rng.sample(range(n), m)
            cuts = sorted(rng.sample(range(1, 8), m - 1)) if m > 1 else []
            parts = [b - a_ for a_, b in zip([0] + cuts, cuts + [8])]
            acts[f"a{a}"] = {t: w / 8 for t, w in zip(succ, parts)}
        trans[s] = acts if kind == "mdp" else acts["a0"]
    labels = {ap: [s for s in range(n) if rng.random() < 0.4] for ap in APS}
    return SparseMDP.from_dict(trans, initial=rng.randrange(n), labels=labels, kind=kind)


def to_prism_text(m: SparseMDP) -> str:
    """The model as a PRISM program over one variable ``s``."""
    n = m.num_states
    lines = [m.kind, "", "module M", f"  s : [0..{max(n - 1, 0)}] init {int(m.initial[0])};"]
    for s in range(n):
        for c in m.choices(s):
            cols, probs = m.successors(c)
            upd = " + ".join(f"{float(p)!r}:(s'={int(t)})" for t, p in zip(cols, probs))
            act = m.action_names[m.choice_action[c]] if m.kind == "mdp" else ""
            lines.append(f"  [{act}] s={s} -> {upd};")
    lines.append("endmodule")
    for name, mask in m.labels.items():
        states = np.flatnonzero(mask)
        expr = "|".join(f"s={int(x)}" for x in states) if states.size else "false"
        lines.append(f'label "{name}" = {expr};')
    return "\n".join(lines) + "\n"
