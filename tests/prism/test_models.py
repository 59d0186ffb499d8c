"""Our builds of models/ and casestudies/ against Storm's numbers."""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest

from pmc_kit.prism import ExploreOptions, info_dict, load_prism
from _storm import storm_info

HERE = Path(__file__).resolve().parent
MODELS = HERE.parents[1] / "models"
CASES = HERE / "casestudies"


def _entries(folder: Path):
    data = tomllib.loads((folder / "expected.toml").read_text())
    return [(folder / e["file"], name, e) for name, e in sorted(data.items())]


ALL = _entries(MODELS) + _entries(CASES)
IDS = [name for _, name, _ in ALL]


def test_every_model_has_expected_numbers():
    files = {p.name for p in MODELS.glob("*.prism")} | {p.name for p in CASES.glob("*.prism")}
    assert files == {path.name for path, _, _ in ALL}
    assert len(list(CASES.glob("*.prism"))) >= 10
    assert len(list(MODELS.glob("*.prism"))) >= 9


@pytest.mark.parametrize("path,name,exp", ALL, ids=IDS)
def test_counts_match_expected(path, name, exp):
    m = load_prism(path)
    info = info_dict(m)
    assert info["type"] == exp["type"]
    assert (info["states"], info["choices"], info["transitions"]) == \
        (exp["states"], exp["choices"], exp["transitions"])
    assert len(info["initial"]) == exp["initial"]
    assert info["labels"] == exp["labels"]
    m.check()


@pytest.mark.storm
@pytest.mark.parametrize("path,name,exp", ALL, ids=IDS)
def test_counts_match_storm(path, name, exp):
    st = storm_info(path)
    info = info_dict(load_prism(path))
    assert (info["states"], info["choices"], info["transitions"]) == \
        (st["states"], st["choices"], st["transitions"])
    assert info["labels"] == st["labels"]


def test_paper_grid_layout():
    m = load_prism(MODELS / "grid10.prism")
    assert m.variables == ("x", "y")
    assert m.state_name(int(m.initial[0])) == "(x=4, y=1)"
    cells = {name: sorted(tuple(int(v) for v in m.valuations[s]) for s in np.flatnonzero(mask))
             for name, mask in m.labels.items()}
    assert cells["A"] == [(2, 7)] and cells["B"] == [(5, 2)] and cells["T"] == [(8, 8)]
    assert cells["C"] == [(2, 2), (3, 3), (4, 4), (5, 5), (6, 6)]
    assert set(m.action_names) >= {"UP", "RIGHT", "DOWN", "LEFT", "NONE"}
    # from the start (4,1), UP: 0.8 to (4,2), 0.05 each to (5,1), (4,0), (3,1), (4,1)
    s0 = int(m.initial[0])
    up = next(a for a in m.choices(s0) if m.action_names[m.choice_action[a]] == "UP")
    succ, prob = m.successors(up)
    got = {m.state_name(int(t)): round(float(p), 12) for t, p in zip(succ, prob)}
    assert got == {"(x=4, y=2)": 0.8, "(x=5, y=1)": 0.05, "(x=4, y=0)": 0.05,
                   "(x=3, y=1)": 0.05, "(x=4, y=1)": 0.05}
    # in a corner the moves into the walls stay: NONE at (0,0)
    corner = next(s for s in range(m.num_states) if m.state_name(s) == "(x=0, y=0)")
    none = next(a for a in m.choices(corner) if m.action_names[m.choice_action[a]] == "NONE")
    succ, prob = m.successors(none)
    got = {m.state_name(int(t)): round(float(p), 12) for t, p in zip(succ, prob)}
    assert got == {"(x=0, y=0)": 0.9, "(x=1, y=0)": 0.05, "(x=0, y=1)": 0.05}


@pytest.mark.storm
def test_constants_from_outside_match_storm(tmp_path):
    text = (MODELS / "gambler.prism").read_text().replace("const int N = 10;", "const int N;")
    f = tmp_path / "g.prism"
    f.write_text(text)
    for n in (6, 13):
        st = storm_info(f, f"N={n}")
        m = load_prism(f, f"N={n}")
        assert (m.num_states, m.num_choices, m.num_transitions) == \
            (st["states"], st["choices"], st["transitions"])


@pytest.mark.parametrize("path,name,exp", ALL, ids=IDS)
def test_strategies_agree(path, name, exp):
    """Layered breadth-first search and whole-code-space evaluation build the same model."""
    out = []
    for strategy in ("layered", "full", "auto"):
        out.append(load_prism(path, options=ExploreOptions(strategy=strategy)))
    for m in out[1:]:
        for f in ("row_group_start", "row_start", "col", "prob", "choice_action", "valuations"):
            assert np.array_equal(getattr(out[0], f), getattr(m, f)), f
