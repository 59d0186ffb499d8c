"""The certificates of the early stop (pmc_kit.checker.bounded_stop) against exact rational
arithmetic, and the step kernel's layouts against a plain reduction."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from pmc_kit.checker.bounded_kernel import StepKernel, gamma
from pmc_kit.checker.bounded_stop import (EXTENDED, U_DOUBLE, U_LONG, ratio_bounds,
                                          vgap_bounds, widen)
from pmc_kit.checker.graph import structure
from pmc_kit.explicit import SparseMDP


@st.composite
def operators(draw, max_states=4, max_choices=3, leak=True):
    """``(rows, groups)``: per choice a dict successor -> probability (multiples of 1/64,
    summing to at most 1, or exactly 1 without ``leak``), and per state its choices."""
    n = draw(st.integers(1, max_states))
    rows, groups = [], []
    for _ in range(n):
        g = []
        for _ in range(draw(st.integers(1, max_choices))):
            k = draw(st.integers(1, min(3, n)))
            succ = draw(st.lists(st.integers(0, n - 1), min_size=k, max_size=k, unique=True))
            total = 64 if not leak else draw(st.integers(1, 64))
            cuts = sorted(draw(st.lists(st.integers(0, total), min_size=k - 1,
                                        max_size=k - 1)))
            parts = [b - a for a, b in zip([0] + cuts, cuts + [total])]
            g.append(len(rows))
            rows.append({t: Fraction(p, 64) for t, p in zip(succ, parts) if p})
        groups.append(g)
    return rows, groups


def _exact_step(rows, groups, x, maximize, const=None):
    opt = max if maximize else min
    out = []
    for s, g in enumerate(groups):
        vals = [sum((p * x[t] for t, p in rows[c].items()), Fraction(0))
                + (const[c] if const is not None else 0) for c in g]
        out.append(opt(vals))
    return out


def _float_step(rows, groups, v, maximize, dtype):
    n = len(groups)
    B = np.zeros((len(rows), n), dtype)
    for c, r in enumerate(rows):
        for t, p in r.items():
            B[c, t] = dtype(p.numerator) / dtype(p.denominator)
    q = B @ v
    red = np.max if maximize else np.min
    return np.array([red(q[g]) for g in groups], dtype)


values = st.lists(st.one_of(st.just(0), st.integers(1, 2 ** 20)), min_size=4, max_size=4)


@settings(max_examples=300, deadline=None)
@given(op=operators(), vals=values, maximize=st.booleans(), R=st.integers(0, 40),
       extended=st.booleans())
def test_ratio_bounds_contain_the_exact_iterate(op, vals, maximize, R, extended):
    rows, groups = op
    n = len(groups)
    dtype = np.longdouble if extended else np.float64
    u = U_LONG if extended else U_DOUBLE
    v = np.array([Fraction(a, 2 ** 20) for a in vals[:n]], object)
    vf = np.array([dtype(a) / dtype(2 ** 20) for a in vals[:n]], dtype)
    w = _float_step(rows, groups, vf, maximize, dtype)
    terms = max(len(r) for r in rows) + 1
    lo, hi, _ = ratio_bounds(vf, w, 0.0, gamma(terms, u), u, R + 1, 1 / 64, False)
    x = list(v)
    for _ in range(R + 1):
        x = _exact_step(rows, groups, x, maximize)
    if lo is None:  # T v is positive where v is 0: no bound without the monotone cap
        assert any(a == 0 for a in v) and hi is None
        return
    for s in range(n):
        assert Fraction(float(lo[s])) <= x[s] <= Fraction(float(hi[s])), (s, lo, hi, x)


@settings(max_examples=200, deadline=None)
@given(op=operators(), maximize=st.booleans(), j=st.integers(0, 12), R=st.integers(0, 30))
def test_monotone_cap_and_accumulated_rounding(op, maximize, j, R):
    # a G window: from the all-ones vector the exact iterates are non-increasing;
    # the bounds start from the *computed* iterate after j steps (rounding total)
    rows, groups = op
    n = len(groups)
    terms = max(len(r) for r in rows) + 1
    g = gamma(terms, U_DOUBLE)
    vf = np.ones(n)
    for _ in range(j):
        vf = _float_step(rows, groups, vf, maximize, np.float64)
    w = _float_step(rows, groups, vf, maximize, np.float64)
    lo, hi, _ = ratio_bounds(vf, w, j * g, g, U_DOUBLE, R + 1, 1 / 64, True)
    x = [Fraction(1)] * n
    for _ in range(j + R + 1):
        x = _exact_step(rows, groups, x, maximize)
    for s in range(n):
        assert Fraction(float(lo[s])) <= x[s] <= Fraction(float(hi[s]))


def _exact_fixed_point(rows, groups, const):
    """The unbounded value of a DTMC (one choice per state): solve (I - B) V = b exactly."""
    n = len(groups)
    A = [[Fraction(int(i == k)) - rows[groups[i][0]].get(k, Fraction(0)) for k in range(n)]
         + [const[groups[i][0]]] for i in range(n)]
    for c in range(n):  # Gauss-Jordan on a non-singular system (every state leaks)
        piv = next(r for r in range(c, n) if A[r][c] != 0)
        A[c], A[piv] = A[piv], A[c]
        A[c] = [a / A[c][c] for a in A[c]]
        for r in range(n):
            if r != c and A[r][c] != 0:
                A[r] = [a - A[r][c] * b for a, b in zip(A[r], A[c])]
    return [A[i][n] for i in range(n)]


@settings(max_examples=200, deadline=None)
@given(op=operators(max_choices=1), j=st.integers(0, 30), R=st.integers(0, 30),
       slack=st.tuples(st.integers(0, 5), st.integers(0, 5)), mode=st.sampled_from(["up", "any"]),
       start=st.lists(st.integers(0, 8), min_size=4, max_size=4))
def test_vgap_bounds_contain_the_exact_iterate(op, j, R, slack, mode, start):
    # a DTMC window y -> B y + b (b: the leak goes to a goal of value 1, in part)
    rows, groups = op
    n = len(groups)
    const = [(1 - sum(r.values(), Fraction(0))) / 2 for r in rows]
    y = [Fraction(0)] * n if mode == "up" else [Fraction(a, 8) for a in start[:n]]
    try:
        V = _exact_fixed_point(rows, groups, const)
    except StopIteration:  # singular: a closed class without leak
        return
    for _ in range(j):
        y = _exact_step(rows, groups, y, True, const)
    w = np.array([float(a) for a in y])      # the computed iterate, rounded
    v_lo = np.array([float(a) for a in V]) - slack[0] * 1e-3
    v_hi = np.array([float(a) for a in V]) + slack[1] * 1e-3
    b = vgap_bounds(mode, w, 4 * U_DOUBLE, v_lo, v_hi)
    x = y
    for _ in range(R):
        x = _exact_step(rows, groups, x, True, const)
    assert b is not None
    lo, hi = b
    for s in range(n):
        assert Fraction(float(lo[s])) <= x[s] <= Fraction(float(hi[s])), (mode, s, lo, hi, x)


def test_margins_below_double_precision_survive():
    # an exact ratio (37/64) in extended precision: the margins of the bound are below
    # the resolution of a double and must still widen it
    ld = np.longdouble
    v = np.array([ld(3125) / ld(2 ** 20)], ld)
    w = v * (ld(37) / ld(64))
    lo, hi, _ = ratio_bounds(v, w, 0.0, gamma(2, U_LONG), U_LONG, 39, 1 / 64, False)
    exact = Fraction(37, 64) ** 39 * Fraction(3125, 2 ** 20)
    assert Fraction(float(lo[0])) <= exact <= Fraction(float(hi[0]))
    for dt in (np.float64, np.longdouble):
        u = float(np.finfo(dt).eps) / 2
        assert widen(dt, u / 8, True) > 1 and widen(dt, u / 8, False) < 1
        assert widen(dt, 2.0, False) == 0


def test_vgap_rejects_contradicting_bounds():
    w = np.array([0.5, 0.9])
    assert vgap_bounds("up", w, 0.0, np.array([0.0, 0.0]), np.array([0.6, 0.8])) is None
    assert vgap_bounds("down", w, 0.0, np.array([0.6, 0.0]), np.array([1.0, 1.0])) is None


def test_extended_precision_is_finer_where_available():
    assert U_LONG <= U_DOUBLE
    assert EXTENDED == (U_LONG < U_DOUBLE / 2)


# ------------------------------------------------------------------ kernel layouts
@settings(max_examples=60, deadline=None)
@given(op=operators(max_states=6, max_choices=4, leak=False), maximize=st.booleans(),
       data=st.data())
def test_kernel_layouts_agree_with_a_plain_reduction(op, maximize, data):
    rows, groups = op
    n = len(groups)
    trans = {s: {f"c{i}": {t: float(p) for t, p in rows[c].items()} for i, c in enumerate(g)}
             for s, g in enumerate(groups)}
    m = SparseMDP.from_dict(trans)
    S = structure(m)
    act = np.array(sorted(data.draw(st.sets(st.integers(0, n - 1), min_size=1))))
    one = np.zeros(n, bool)
    one[sorted(data.draw(st.sets(st.integers(0, n - 1))))] = True
    one[act] = False
    x = np.array(data.draw(st.lists(st.floats(0, 1), min_size=n, max_size=n)))
    x[one] = 1.0
    M = S.matrix
    q = M @ x
    red = np.maximum.reduceat if maximize else np.minimum.reduceat
    want = red(q, S.row_group_start[:-1])[act]
    first = []
    for s_ in act:
        vals = q[S.row_group_start[s_]:S.row_group_start[s_ + 1]]
        first.append(int(S.row_group_start[s_]) + int(np.flatnonzero(vals == (vals.max() if maximize
                                                                  else vals.min()))[0]))
    inside = np.isin(np.arange(n), act)
    ref = red(M @ np.where(one, 1.0, np.where(inside, x, 0.0)), S.row_group_start[:-1])[act]
    for layout in ("layers", "groups", None):
        K = StepKernel(S, act, one, maximize, layout=layout)
        out = np.empty(len(act))
        qk = K.first(x)
        K.reduce(qk, out)
        assert np.array_equal(out, want), (layout, K.kind)
        # decisions: the first optimal choice of every state
        assert list(K.pos_choice[K.first_optimal(qk, out)]) == first
        # a later step: the constant part is a last column, times a stored 1
        y = K.buffer(1, np.float64)
        y[:len(act)] = x[act]
        K.reduce(K.matrix_for(np.float64) @ y, out)
        assert np.allclose(out, ref, rtol=1e-15, atol=0)
        K.reduce(K.matrix_for(np.longdouble) @ y.astype(np.longdouble), out)
        assert np.allclose(out, ref, rtol=1e-15, atol=0)


def test_kernel_rejects_an_unknown_layout():
    m = SparseMDP.from_dict({0: {"a": {0: 1.0}}})
    with pytest.raises(ValueError, match="layout"):
        StepKernel(structure(m), np.array([0]), np.zeros(1, bool), True, layout="rows")
    assert sp.issparse(StepKernel(structure(m), np.array([0]), np.zeros(1, bool),
                                  True).first_matrix)
