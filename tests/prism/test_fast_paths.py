"""The PRISM front end's fast paths give exactly what the general code gives:
the combined-key sort of the model builder, and parsers loaded from the
per-user parser cache."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pmc_kit._arrays import lexsort
from pmc_kit.ltl import _lark_cache

MODELS = Path(__file__).resolve().parents[2] / "models"


def test_lexsort_matches_numpy():
    rng = np.random.default_rng(2)
    for t in range(2000):
        n = int(rng.integers(0, 200))
        keys = []
        for _ in range(int(rng.integers(1, 4))):
            dt = [np.int64, np.int32, np.int8, np.uint16][int(rng.integers(0, 4))]
            lo = 0 if dt is np.uint16 else int(rng.integers(-50, 50))
            keys.append(rng.integers(lo, lo + int(rng.integers(1, 20)), n).astype(dt))
        if t % 50 == 0 and n:  # too wide for one combined key: numpy's lexsort
            keys[0] = rng.integers(-2 ** 62, 2 ** 62, n)
        if t % 70 == 0 and n:  # not integers: numpy's lexsort
            keys[-1] = rng.random(n)
        got, want = lexsort(tuple(keys)), np.lexsort(tuple(keys))
        assert got.dtype == want.dtype and np.array_equal(got, want)


_DUMP = r"""
import glob, hashlib, sys
from pmc_kit.prism import load_prism, parse_prism, parse_properties
from pmc_kit.ltl import parse_ltl
h = hashlib.sha256()
for p in sorted(glob.glob(sys.argv[1] + "/*.prism")):
    m = load_prism(p)
    for a in (m.row_group_start, m.row_start, m.col, m.prob, m.choice_action):
        h.update(a.tobytes())
    for k in sorted(m.labels):
        h.update(k.encode() + m.labels[k].tobytes())
    h.update(repr(parse_prism(open(p).read())).encode())
for p in sorted(glob.glob(sys.argv[1] + "/*.props")):
    h.update(repr(parse_properties(open(p).read())).encode())
h.update(str(parse_ltl("F(A & F(B & F T)) & G F A & G F B & G !C")).encode())
print(h.hexdigest())
"""


def _run(env_dir):
    import os
    env = dict(os.environ, PMC_KIT_CACHE_DIR=env_dir)
    out = subprocess.run([sys.executable, "-c", _DUMP, str(MODELS)], capture_output=True,
                         text=True, check=True, env=env)
    return out.stdout.strip()


def test_cached_parsers_give_the_same_results(tmp_path):
    cache = tmp_path / "cache"
    uncached = _run("")                 # cache disabled
    first = _run(str(cache))            # builds the parsers and writes the cache
    files = sorted(p.name for p in cache.iterdir())
    assert any(f.startswith("lark-prism-model-") for f in files)
    assert any(f.startswith("lark-ltl-") for f in files)
    second = _run(str(cache))           # loads them from the cache
    assert uncached == first == second
    # a damaged cache file is rebuilt, with the same results
    for p in cache.iterdir():
        p.write_bytes(b"garbage")
    assert _run(str(cache)) == uncached


def test_cache_location(monkeypatch, tmp_path):
    monkeypatch.setattr(_lark_cache, "_dir_checked", {})
    monkeypatch.setenv("PMC_KIT_CACHE_DIR", "")
    assert _lark_cache.lark_cache("x", "start: A") is False
    monkeypatch.setenv("PMC_KIT_CACHE_DIR", str(tmp_path / "c"))
    a = _lark_cache.lark_cache("x", "start: A", parser="lalr")
    b = _lark_cache.lark_cache("x", "start: B", parser="lalr")
    c = _lark_cache.lark_cache("x", "start: A", parser="lalr", start="s")
    assert len({a, b, c}) == 3 and all(Path(p).parent == tmp_path / "c" for p in (a, b, c))
    assert (tmp_path / "c").stat().st_mode & 0o777 == 0o700
    # a directory others may write into is not used
    bad = tmp_path / "open"
    bad.mkdir()
    bad.chmod(0o777)
    monkeypatch.setenv("PMC_KIT_CACHE_DIR", str(bad))
    assert _lark_cache.lark_cache("x", "start: A") is False


def test_paused_gc_restores_the_state():
    import gc
    assert gc.isenabled()
    with _lark_cache.paused_gc():
        assert not gc.isenabled()
    assert gc.isenabled()
    gc.disable()
    try:
        with _lark_cache.paused_gc():
            pass
        assert not gc.isenabled()
    finally:
        gc.enable()
    with pytest.raises(RuntimeError):
        with _lark_cache.paused_gc():
            raise RuntimeError
    assert gc.isenabled()
