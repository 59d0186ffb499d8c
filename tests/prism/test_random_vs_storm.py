"""Differential test: random PRISM programs built by pmc_kit and by Storm.

The generator covers several modules, globals, bool and int variables,
synchronisation (with several commands per module and action), renaming,
formulas, state-dependent probabilities, ?: and the built-in functions,
deadlocks and init...endinit blocks.  Updates are clamped so that they stay
in range.
"""

from __future__ import annotations

import random

import pytest

from pmc_kit.prism import info_dict, load_prism
from _storm import storm_batch


def random_program(rng: random.Random) -> str:
    kind = rng.choice(["dtmc", "mdp"])
    nmod = rng.randint(1, 3)
    actions = ["a", "b", "c"][: rng.randint(0, 3)]
    lines = [kind, "", f"const int N = {rng.randint(1, 4)};", "const double p = 0.25;"]
    glob = rng.random() < 0.4
    if glob:
        lines.append("global g : [0..2] init 0;" if rng.random() < 0.7 else "global g : [0..2];")
    ivars, bvars = [], []
    use_init_block = rng.random() < 0.2
    mods = []
    for i in range(1, nmod + 1):
        ivars.append(f"x{i}")
        bvars.append(f"b{i}")
    allint = ivars + (["g"] if glob else [])

    def atom():
        r = rng.random()
        if r < 0.5:
            v = rng.choice(allint)
            return f"{v}{rng.choice(['<', '<=', '=', '!=', '>', '>='])}{rng.randint(0, 3)}"
        if r < 0.7:
            return rng.choice(bvars) if rng.random() < 0.5 else "!" + rng.choice(bvars)
        if r < 0.85:
            a, b = rng.sample(allint, 2) if len(allint) > 1 else (allint[0], allint[0])
            return f"{a}+{b}<=N"
        return f"mod({rng.choice(allint)}, 2)=0"

    def guard():
        g = atom()
        for _ in range(rng.randint(0, 2)):
            g = f"{g} {rng.choice(['&', '|'])} {atom()}"
        return g if rng.random() < 0.9 else "true"

    def int_expr(own):
        r = rng.random()
        if r < 0.3:
            return f"min({own}+1, N)"
        if r < 0.5:
            return f"max({own}-1, 0)"
        if r < 0.65:
            return str(rng.randint(0, 1))
        if r < 0.8:
            other = rng.choice(allint)
            return f"min(max({other}, 0), N)" if other != "g" else "min(g, N)"
        return f"({rng.choice(bvars)} ? min({own}+2, N) : 0)"

    def assignment(i, allow_global):
        r = rng.random()
        if r < 0.5:
            return f"(x{i}'={int_expr(f'x{i}')})"
        if r < 0.8 or not allow_global:
            return f"(b{i}'={rng.choice(['true', 'false', '!b%d' % i, 'x%d>1' % i])})"
        return "(g'=min(g+1, 2))"

    def update(i, allow_global):
        parts = rng.sample(["x", "b", "g"] if allow_global else ["x", "b"], rng.randint(1, 2))
        out = []
        for what in parts:
            if what == "x":
                out.append(f"(x{i}'={int_expr(f'x{i}')})")
            elif what == "b":
                out.append(f"(b{i}'={rng.choice(['true', 'false', '!b%d' % i, 'x%d>1' % i])})")
            else:
                out.append("(g'=min(g+1, 2))")
        return "&".join(out) if rng.random() < 0.9 else "true"

    def updates(i, allow_global):
        r = rng.random()
        if r < 0.3:
            return update(i, allow_global)
        if r < 0.6:
            return f"0.5:{update(i, allow_global)} + 0.5:{update(i, allow_global)}"
        if r < 0.8:
            return f"p:{update(i, allow_global)} + 1-p:{update(i, allow_global)}"
        return (f"(x{i}>0 ? 0.3 : 0.6):{update(i, allow_global)} + "
                f"(x{i}>0 ? 0.7 : 0.4):{update(i, allow_global)}")

    for i in range(1, nmod + 1):
        if i > 1 and rng.random() < 0.3:
            mods.append(("rename", i))
            continue
        body = [f"module m{i}",
                f"  x{i} : [0..N]{'' if use_init_block else ' init ' + str(rng.randint(0, 1))};",
                f"  b{i} : bool{'' if use_init_block else ' init ' + rng.choice(['true', 'false'])};"]
        for _ in range(rng.randint(1, 4)):
            act = rng.choice([""] + actions) if actions else ""
            allow_global = glob and (act == "" or nmod == 1)
            body.append(f"  [{act}] {guard()} -> {updates(i, allow_global)};")
        body.append("endmodule")
        mods.append(("module", i, body))
    base = next((m for m in mods if m[0] == "module"), None)
    for m in mods:
        if m[0] == "module":
            lines += [""] + m[2]
        else:
            j = m[1]
            k = base[1]
            ren = [f"x{k}=x{j}", f"b{k}=b{j}"]
            if actions and rng.random() < 0.5:
                ren.append(f"{actions[0]}={rng.choice(actions)}")
            text = "\n".join(base[2])
            if "g'" in text:  # a renamed copy would write the global in a synchronising command
                lines += ["", f"module m{j}", f"  x{j} : [0..N]{'' if use_init_block else ' init 0'};",
                          f"  b{j} : bool{'' if use_init_block else ' init false'};",
                          f"  [] x{j}<N -> (x{j}'=x{j}+1);", "endmodule"]
            else:
                lines += ["", f"module m{j} = m{k} [{', '.join(ren)}] endmodule"]
    if use_init_block:
        # (Storm cannot evaluate mod(...) in an init block, so none there)
        lines += ["", f"init {guard().replace('mod(', 'min(')} | x1=0 endinit"]
    lines += ["", f"formula f = x1 + {rng.randint(0, 2)};", f'label "l1" = f > 2;',
              f'label "l2" = {guard()};']
    return "\n".join(lines) + "\n"


N_MODELS = 120


@pytest.mark.storm
def test_random_programs_match_storm(tmp_path):
    rng = random.Random(4)
    paths, ours = [], []
    for i in range(N_MODELS):
        text = random_program(rng)
        path = tmp_path / f"r{i}.prism"
        path.write_text(text)
        try:
            m = load_prism(path)
            ours.append(info_dict(m))
        except Exception as e:  # noqa: BLE001
            ours.append({"error": f"{type(e).__name__}: {e}"})
        paths.append(path)
    theirs = storm_batch(paths)
    compared = 0
    bad = []
    for path, a, b in zip(paths, ours, theirs):
        if "error" in a or "error" in b:
            # both must reject the same programs
            if ("error" in a) != ("error" in b):
                bad.append((path.name, a.get("error"), b.get("error")))
            continue
        compared += 1
        if (a["states"], a["choices"], a["transitions"]) != (b["states"], b["choices"], b["transitions"]) \
                or a["labels"] != b["labels"]:
            bad.append((path.name, a, b))
    assert not bad, (bad[:3], [p.read_text() for p in paths if p.name == bad[0][0]])
    assert compared >= N_MODELS * 0.8


def test_random_programs_same_model_for_both_strategies():
    """Without Storm: layered search and whole-code-space evaluation agree exactly."""
    import numpy as np

    from pmc_kit.errors import PmcKitError
    from pmc_kit.prism import ExploreOptions, build_model, parse_prism
    rng = random.Random(7)
    compared = 0
    for _ in range(150):
        prog = parse_prism(random_program(rng))
        out = []
        for strategy in ("layered", "full"):
            try:
                out.append(build_model(prog, options=ExploreOptions(strategy=strategy)))
            except PmcKitError as e:
                out.append(type(e))
        a, b = out
        if isinstance(a, type) or isinstance(b, type):
            assert a == b
            continue
        compared += 1
        for f in ("row_group_start", "row_start", "col", "prob", "choice_action", "valuations", "initial"):
            assert np.array_equal(getattr(a, f), getattr(b, f)), f
    assert compared >= 100
