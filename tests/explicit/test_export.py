"""Exports of explicit models: PRISM text, .tra/.lab and DRN, read back by us and by Storm."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pmc_kit.explicit import GridWorld, SparseMDP, to_drn, to_prism, to_tra_lab, write_drn, write_tra_lab
from pmc_kit.explicit.export import safe_identifier
from pmc_kit.prism import build_model, load_prism, parse_prism
from _storm import storm_explicit_info, storm_info

ROOT = Path(__file__).resolve().parents[2]


def small_mdp():
    return SparseMDP.from_dict(
        {0: {"go": {1: 0.5, 2: 0.5}, "stay": {0: 1.0}},
         1: {"go": {2: 1.0}},
         2: {"back home": {0: 0.25, 2: 0.75}, "": {1: 1.0}}},
        labels={"goal": [2], "two words": [1, 2]})


def small_dtmc():
    return SparseMDP.from_dict({0: {1: 0.3, 0: 0.7}, 1: {2: 1.0}, 2: {2: 1.0}}, initial=[0, 1],
                               labels={"end": [2]})


MODELS = {
    "mdp": small_mdp,
    "dtmc": small_dtmc,
    "grid_obstacles": lambda: GridWorld(5, 4, start=(0, 0), obstacles=[(2, 1), (2, 2)],
                                        labels={"goal": [(4, 3)]}).build(),
    "die": lambda: load_prism(ROOT / "models" / "die.prism"),
    "herman": lambda: load_prism(ROOT / "tests" / "prism" / "casestudies" / "herman5.prism"),
}


@pytest.mark.parametrize("name", sorted(MODELS))
def test_prism_export_round_trip(name):
    m = MODELS[name]()
    text = to_prism(m)
    back = build_model(parse_prism(text))
    # the exported program numbers states s=0..n-1; our build explores from the initial
    # states, so map back through the valuation s
    perm = back.valuations[:, 0]
    assert sorted(perm.tolist()) == list(range(m.num_states))
    inv = np.empty_like(perm)
    inv[perm] = np.arange(len(perm))
    assert (back.num_states, back.num_choices, back.num_transitions) == \
        (m.num_states, m.num_choices, m.num_transitions)
    for s in range(m.num_states):
        t = int(inv[s])
        da = sorted((tuple(m.successors(c)[0].tolist()), tuple(np.round(m.successors(c)[1], 12)))
                    for c in m.choices(s))
        db = sorted((tuple(sorted(perm[back.successors(c)[0]].tolist())),
                     tuple(np.round(back.successors(c)[1][np.argsort(perm[back.successors(c)[0]])], 12)))
                    for c in back.choices(t))
        assert da == db
    for lab, mask in m.labels.items():
        if lab in ("init", "deadlock"):
            continue
        key = lab if lab.isidentifier() else "l_" + lab.replace(" ", "_")
        assert np.array_equal(back.labels[key][inv], mask)


def test_tra_lab_text():
    tra, lab = to_tra_lab(small_mdp())
    assert tra.splitlines()[:4] == ["mdp", "0 0 1 0.5", "0 0 2 0.5", "0 1 0 1.0"]
    assert lab.splitlines() == ["#DECLARATION", "init goal l_two_words", "#END", "0 init",
                                "1 l_two_words", "2 goal l_two_words"]
    tra, _ = to_tra_lab(small_dtmc())
    assert tra.splitlines() == ["dtmc", "0 0 0.7", "0 1 0.3", "1 2 1.0", "2 2 1.0"]


def test_drn_text():
    d = to_drn(small_mdp())
    assert "@type: MDP" in d and "@nr_states\n3" in d and "@nr_choices\n5" in d
    assert "state 2 goal l_two_words\n\taction back_home" not in d  # names are sanitised
    assert "\taction a_back_home\n\t\t0 : 0.25\n\t\t2 : 0.75" in d
    g = to_drn(GridWorld.paper().build())
    assert "state 0\n//[x=0, y=0]\n\taction UP" in g
    assert "\taction __NOLABEL__\n\t\t1 : 1.0" in d


def test_safe_identifier():
    assert safe_identifier("go") == "go"
    assert safe_identifier("init") == "a_init"
    assert safe_identifier("2x") == "a_2x"
    assert safe_identifier("a-b") == "a_a_b"


def _storm_labels(info):
    return {k: v for k, v in info["labels"].items() if k != "deadlock"}


def _expected_labels(m):
    out = {}
    for k, v in m.labels.items():
        if k == "deadlock":
            continue
        key = k if k.isidentifier() else "l_" + k.replace(" ", "_")
        out[key] = int(v.sum())
    out["init"] = len(m.initial)
    return out


@pytest.mark.storm
@pytest.mark.parametrize("name", sorted(MODELS))
def test_storm_reads_all_exports(tmp_path, name):
    m = MODELS[name]()
    n, c, t = m.num_states, m.num_choices, m.num_transitions
    want = _expected_labels(m)
    (tmp_path / "m.prism").write_text(to_prism(m))
    st = storm_info(tmp_path / "m.prism")
    assert (st["states"], st["choices"], st["transitions"]) == (n, c, t)
    assert _storm_labels(st) == want
    write_tra_lab(m, tmp_path / "m.tra", tmp_path / "m.lab")
    st = storm_explicit_info("tra", tmp_path / "m.tra", tmp_path / "m.lab")
    assert (st["states"], st["choices"], st["transitions"]) == (n, c, t)
    assert _storm_labels(st) == want
    write_drn(m, tmp_path / "m.drn")
    st = storm_explicit_info("drn", tmp_path / "m.drn")
    assert (st["states"], st["choices"], st["transitions"]) == (n, c, t)
    assert _storm_labels(st) == want


@pytest.mark.storm
def test_storm_checks_exported_grid_like_the_prism_file(tmp_path):
    import tomllib
    exp = tomllib.loads((ROOT / "models" / "expected.toml").read_text())["grid10"]
    m = GridWorld.paper().build()
    write_drn(m, tmp_path / "g.drn")
    (tmp_path / "g.prism").write_text(to_prism(m))
    props = [p["property"] for p in exp["properties"]]
    st = storm_info(tmp_path / "g.prism", properties=props)
    for got, p in zip(st["values"], exp["properties"]):
        assert got == pytest.approx(p["value"], abs=1e-5), p["property"]
