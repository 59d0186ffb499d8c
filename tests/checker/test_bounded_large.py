"""Large step bounds: the early stop against the full iteration, closed forms, Storm, and
the schedulers of stopped runs (verified exactly)."""

from __future__ import annotations

import time
from decimal import Decimal, getcontext
from pathlib import Path

import numpy as np
import pytest

from pmc_kit.checker.bounded import check_bounded, verify_step_scheduler
from pmc_kit.explicit import SparseMDP
from pmc_kit.ltl import Ap, Not
from pmc_kit.prism import StepBounded, build_model, parse_prism, parse_properties, \
    property_labels

MODELS = Path(__file__).resolve().parents[2] / "models"


def _walk(n: int, lazy: bool = False) -> str:
    """The random walk on 0..n; ``lazy``: it stays put half of the time (aperiodic)."""
    text = (MODELS / "random_walk.prism").read_text()
    if lazy:
        text = text.replace("p : (x'=x+1) + 1-p : (x'=x-1)",
                            "p/2 : (x'=x+1) + (1-p)/2 : (x'=x-1) + 0.5 : true")
    return text.replace("const int N = 20;", f"const int N = {n};")


_PROGRAMS = {}


def _setup(name: str, text: str | None = None):
    if name not in _PROGRAMS:
        prog = parse_prism(text if text is not None else (MODELS / name).read_text())
        _PROGRAMS[name] = (prog, build_model(prog))
    return _PROGRAMS[name]


def _check(name, prop, text=None, **kw):
    prog, m = _setup(name, text)
    spec = parse_properties(prop, program=prog)[0]
    labels = property_labels(spec, m, prog)
    return m, spec, labels, check_bounded(m, spec, maximize=spec.maximize_for(m),
                                          labels=labels, **kw)


# (model, property, the certificate of its phases); moderate bounds, so that the full
# iteration is the oracle
CASES = [
    ("grid10.prism", 'Pmax=? [ G<=20000 !"C" ]', {"window": "ratio"}),
    ("grid10.prism", 'Pmin=? [ G<=20000 !"C" ]', {"window": "vgap"}),
    ("grid10.prism", 'Pmin=? [ !(G<=20000 !"C") ]', {"window": "ratio"}),
    ("grid25.prism", 'Pmin=? [ !"C" U<=6000 "T" ]', {"window": "vgap"}),
    ("grid10.prism", 'Pmin=? [ F[20000,20010] "T" ]', {"prefix": "ratio"}),
    ("grid10.prism", 'Pmax=? [ !"C" U[20000,20005] "T" ]', {"prefix": "ratio"}),
    ("grid10.prism", 'Pmax=? [ !"C" U>=20000 "T" ]', {"prefix": "ratio"}),
    ("grid10.prism", 'Pmin=? [ G[20000,30000] !"C" ]', {"window": "vgap", "prefix": "ratio"}),
    ("grid10.prism", 'Pmax=? [ G[20000,30000] !"C" ]', {"window": "ratio"}),
    ("walk40", 'P=? [ F<=20000 "goal" ]', {"window": "vgap"}),
    ("lazy100", 'P=? [ G<=20000 (!"goal" & !"bottom") ]', {"window": "ratio"}),
]


def _text(name):
    return {"walk40": _walk(40), "lazy100": _walk(100, lazy=True)}.get(name)


@pytest.mark.parametrize("name, prop, how", CASES, ids=[c[1] for c in CASES])
def test_early_stop_agrees_with_the_full_iteration(name, prop, how):
    m, spec, labels, r = _check(name, prop, _text(name), scheduler=m_is_mdp(name))
    assert r.stopped == how, r.steps
    assert not r.exact and r.bound <= 1e-10
    assert r.lower <= r.value <= r.upper and r.upper - r.lower <= 2e-10
    full = check_bounded(m, spec, maximize=spec.maximize_for(m), labels=labels,
                         early_stop=False)
    assert full.exact == (spec.bounded.hi is not None)
    assert sum(s[0] for s in full.steps.values()) > sum(s[0] for s in r.steps.values())
    slack = sum(s[0] for s in full.steps.values()) * 8 * 2.0 ** -53  # its own rounding
    assert r.lower - slack <= full.value <= r.upper + slack, (r.lower, full.value, r.upper)
    assert np.all(np.abs(r.values - full.values) <= 2e-10 + slack)
    if r.scheduler is not None:
        # the exported scheduler achieves the reported bound (verified without stopping)
        v = verify_step_scheduler(m, spec, r.scheduler, labels=labels, early_stop=False)
        assert v.exact
        if spec.maximize_for(m):
            assert v.value >= r.lower - slack
        else:
            assert v.value <= r.upper + slack
        # and its verification with the early stop brackets the same value
        w = verify_step_scheduler(m, spec, r.scheduler, labels=labels)
        assert w.lower - slack <= v.value <= w.upper + slack and w.bound <= 1e-10


def m_is_mdp(name: str) -> bool:
    return not name.startswith(("walk", "lazy"))


def test_large_bounds_are_fast():
    for name, prop in [("grid10.prism", 'Pmax=? [ G<=10000000 !"C" ]'),
                       ("grid25.prism", 'Pmin=? [ !"C" U<=10000000 "T" ]'),
                       ("grid10.prism", 'Pmax=? [ F<=10000000 "T" ]'),
                       ("grid10.prism", 'Pmax=? [ F>=1000000 "T" ]'),
                       ("die.prism", 'P=? [ F<=10000000 "done" ]')]:
        t = time.perf_counter()
        *_, r = _check(name, prop)
        assert time.perf_counter() - t < 5, (prop, r.steps)
        assert sum(s[0] for s in r.steps.values()) < 20000, (prop, r.steps)
        assert r.bound <= 1e-10


def _decimal_power(M, v, k: int):
    """``M^k v`` for a small matrix of Decimals, by repeated squaring."""
    n = len(v)

    def mul(A, B):
        return [[sum(A[i][t] * B[t][j] for t in range(n)) for j in range(n)] for i in range(n)]
    R = [[Decimal(int(i == j)) for j in range(n)] for i in range(n)]
    while k:
        if k & 1:
            R = mul(R, M)
        M = mul(M, M)
        k >>= 1
    return [sum(R[i][j] * v[j] for j in range(n)) for i in range(n)]


@pytest.mark.parametrize("k", [100_000, 1_234_567, 10_000_000])
def test_slow_leak_against_a_closed_form(k):
    # a DTMC on two states that leaks to "bad" slowly and mixes: P(G<=k !bad) is the
    # first entry of M^k 1 (M: the chain on the two good states), to 50 digits
    getcontext().prec = 60
    m = SparseMDP.from_dict({0: {0: 0.7, 1: 0.2999999, 2: 1 - 0.7 - 0.2999999},
                             1: {0: 0.4, 1: 0.59999995, 2: 1 - 0.4 - 0.59999995},
                             2: {2: 1.0}}, labels={"bad": [2]}, kind="dtmc")
    # the exact probabilities are the doubles stored in the model
    P = m.prob
    M = [[Decimal(float(x)) for x in row] for row in ([P[0], P[1]], [P[3], P[4]])]
    assert M[0][0] == Decimal(0.7) and M[1][1] == Decimal(0.59999995)
    exact = _decimal_power(M, [Decimal(1), Decimal(1)], k)[0]
    r = check_bounded(m, StepBounded("G", 0, k, Not(Ap("bad"))))
    assert r.stopped == {"window": "ratio"} and r.bound <= 1e-10
    assert Decimal(r.lower) <= exact <= Decimal(r.upper), (r.lower, exact, r.upper)


def test_symmetric_mdp_against_a_closed_form():
    # two mirror states; each choice keeps (stay + switch) = 1 - leak, the leak differs:
    # Pmax G<=k !bad = (1 - 2^-21)^k, Pmin = (1 - 2^-20)^k
    getcontext().prec = 60
    e1, e2 = 2.0 ** -21, 2.0 ** -20
    m = SparseMDP.from_dict({0: {"a": {0: 0.25, 1: 0.75 - e1, 2: e1},
                                 "b": {0: 0.5, 1: 0.5 - e2, 2: e2}},
                             1: {"a": {1: 0.25, 0: 0.75 - e1, 2: e1},
                                 "b": {1: 0.5, 0: 0.5 - e2, 2: e2}},
                             2: {"a": {2: 1.0}}}, labels={"bad": [2]})
    k = 10_000_000
    for maximize, leak in ((True, e1), (False, e2)):
        r = check_bounded(m, StepBounded("G", 0, k, Not(Ap("bad"))), maximize=maximize,
                          scheduler=True)
        exact = (1 - Decimal(leak)) ** k
        assert Decimal(r.lower) <= exact <= Decimal(r.upper) and r.bound <= 1e-10
        best = "a" if maximize else "b"
        c = r.scheduler.choices_at(0)[:2]
        assert [m.action_names[m.choice_action[x]] for x in c] == [best, best]


def test_bounds_are_sound_for_a_random_large_mdp():
    rng = np.random.default_rng(7)
    n, k_ch, succ = 3000, 3, 4
    c = n * k_ch
    col = (np.repeat(np.arange(n), k_ch * succ) + rng.integers(-30, 31, c * succ)) % n
    col = np.sort(col.reshape(c, succ), axis=1)
    w = rng.random((c, succ)) + 0.05
    w /= w.sum(axis=1, keepdims=True)
    m = SparseMDP._adopt(np.arange(0, c + 1, k_ch), np.arange(0, c * succ + 1, succ),
                         col.ravel(), w.ravel(), np.tile(np.arange(k_ch), n),
                         ("a0", "a1", "a2"), {"goal": rng.random(n) < 0.002}, [0],
                         validate=False)
    goal = Ap("goal")
    stops = set()
    for prop in (StepBounded("F", 0, 3000, goal), StepBounded("G", 0, 3000, Not(goal)),
                 StepBounded("U", 3000, None, goal, Not(goal)),
                 StepBounded("F", 2000, 3000, goal)):
        for maximize in (True, False):
            r = check_bounded(m, prop, maximize=maximize, scheduler=True)
            stops |= set(r.stopped.items())
            full = check_bounded(m, prop, maximize=maximize, early_stop=False)
            slack = 3000 * 8 * 2.0 ** -53
            assert r.lower - slack <= full.value <= r.upper + slack, (prop, maximize)
            assert np.all(np.abs(r.values - full.values) <= 2e-10 + slack)
            # the scheduler achieves the bound (the one of V where V is the bound)
            v = verify_step_scheduler(m, prop, r.scheduler, early_stop=False)
            assert (v.value >= r.lower - slack) if maximize else (v.value <= r.upper + slack)
            assert np.all(v.values >= r.values - 2e-10 - slack) if maximize else \
                np.all(v.values <= r.values + 2e-10 + slack)
    assert stops == {("window", "vgap"), ("window", "ratio"), ("prefix", "ratio")}


@pytest.mark.storm
def test_large_bounds_against_storm():
    from _storm import storm_values
    jobs = [  # (model, ours, Storm's property, whether Storm's value is 1 - ours)
        ("grid10.prism", 'Pmax=? [ G<=100000 !"C" ]', 'Pmin=? [ F<=100000 "C" ]', True),
        ("grid10.prism", 'Pmin=? [ G<=100000 !"C" ]', 'Pmax=? [ F<=100000 "C" ]', True),
        ("grid10.prism", 'Pmax=? [ F[100000,100010] "T" ]', None, False),
        ("grid10.prism", 'Pmin=? [ F[100000,100010] "T" ]', None, False),
        ("grid10.prism", 'Pmax=? [ !"C" U[100000,100010] "T" ]', None, False),
        ("grid25.prism", 'Pmin=? [ !"C" U<=20000 "T" ]', None, False),
    ]
    answers = storm_values([{"path": str(MODELS / f), "prop": sp or p}
                            for f, p, sp, _ in jobs])
    for (f, prop, _, dual), ans in zip(jobs, answers):
        assert ans["error"] is None, (prop, ans)
        *_, r = _check(f, prop)
        theirs = 1 - ans["value"] if dual else ans["value"]
        assert abs(r.value - theirs) <= 1e-9, (prop, r.value, theirs)
