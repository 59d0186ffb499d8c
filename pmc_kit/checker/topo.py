"""Topological sound iteration for reachability on the MEC quotient of the undecided states.

:func:`topological_bounds` solves ``x = opt_a (B_a x + b_a)`` (``opt`` = max or min over
the rows of each group) on a quotient without end components (the undecided states
of ``Pmax`` after collapsing their MECs, or the undecided states of ``Pmin``), whose
fixpoint is unique.  It returns sound lower and upper bounds ``lo <= x* <= up``
with ``max(up - lo) <= 2 * precision``.

1. The graph of the quotient is split into strongly connected components
   (scipy, C speed); scipy numbers them in reverse topological order, which is
   checked.  Components are grouped into *levels* (level 0: only constant
   successors; level ``i``: successors in levels ``< i``), computed by vectorised
   Kahn rounds; after ``max_levels`` rounds the rest forms one last block.
2. Levels are solved in order, with the already solved successors as constants:
   the *lower* bounds of the successors enter the lower iteration and their
   *upper* bounds the upper iteration, so the bounds compose soundly (the Bellman
   operator is monotone).  A level without internal edges (trivial components)
   is solved exactly in one vectorised pass.
3. A level with internal edges is solved

   * by interval iteration restricted to the level (lower and upper bound in one
     sparse matrix product with two columns), or
   * when it is large, by *solve and verify*: policy iteration gives near-exact
     values ``x_lo``, ``x_up`` (for the lower / upper constants) and the expected
     number of steps ``w`` under the policy.  It starts from cheapest paths (Dijkstra)
     towards the helpful exits weighted by a few-step estimate of the harmful mass,
     which is often optimal already; a policy is evaluated by a sparse LU
     factorisation, or, when it differs in few rows from the last factorised one, by
     GMRES preconditioned with that factorisation (re-factorising when GMRES is slow).
     The candidates ``x_lo - eps * w`` and ``x_up + eps * w`` are then *verified*:
     ``l <= B_sigma(l)`` proves ``l <= x_sigma <= x*`` (for ``Pmax``; every policy is
     proper because the quotient has no end component), ``B(u) <= u`` proves
     ``u >= x*`` (the fixpoint being unique), and symmetrically for ``Pmin``; the
     rounding slack is scaled by the checked ``min(w - P_sigma w)``, so an inexact
     ``w`` is safe too.
     If a check fails the level falls back to interval iteration (started from
     whatever bound was verified); with ``exact=True``, should that stall or converge
     too slowly (:class:`.exact.ConvergenceWatch`), the level is solved exactly
     (:func:`.exact.solve_quotient`) for its lower and its upper constants.

   The inherited gap of a level (a weighted average of its successors' gaps) never
   exceeds theirs, so level ``i`` of ``L`` is solved to a gap of at most
   ``2 * precision * (i + 1) / L``: every level can reach its threshold and the
   last one meets ``2 * precision``.

As everywhere in :mod:`.reach`, the bounds hold in exact arithmetic and, in
floating point, up to the rounding error of evaluating the Bellman operator once in floating
point (about ``entries of the row + 2`` ulps of 1; the verifications are done in floating point).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse.csgraph import connected_components

from .._arrays import unique
from ..errors import LimitExceeded
from .graph import concat_ranges
from .exact import ConvergenceWatch, solve_quotient
from .linalg import PermutedLU as _PermutedLU
from .linalg import gmres as _gmres
from .linalg import refined as _refined
from .topo_start import risk_policy as _risk_policy

__all__ = ["topological_bounds", "quotient_levels"]

#: Levels with at least this many groups are solved by policy iteration + verification.
PI_MIN_GROUPS = 1
#: At most this many policy-iteration rounds per level before falling back.
PI_MAX_ROUNDS = 30
#: Bellman rounds of the optimistic verification of an upper bound.
OVI_ROUNDS = 64
#: Least rounding slack of the verifications (a few ulps of 1: probabilities are rounded);
#: rows with many entries get their dot product's forward error bound instead.
_EPS = np.finfo(float).eps
_ULPS = 8 * _EPS
#: Residual (max norm) a Krylov solve of a policy's values has to reach (LU level).
_KRYLOV_TOL = 1e-15
#: Kahn rounds after which the remaining components form one block.
MAX_LEVELS = 512
#: Preconditioner solves a Krylov solve of a new policy may take before re-factorising.
KRYLOV_MAX_ITER = 24
#: A policy differing from the factorised one in more rows is factorised anew.
KRYLOV_MAX_CHANGED = 1000


def quotient_levels(B: sp.csr_matrix, offs: np.ndarray, max_levels: int | None = None,
                    info: dict | None = None) -> tuple[np.ndarray, int]:
    """Topological level of every group of the quotient ``(B, offs)``.

    ``B`` has one row per choice (rows sorted by group, group ``g`` owning rows
    ``offs[g]:offs[g+1]``) and one column per group.  Returns ``(level int64[k],
    num_levels)``: groups of one strongly connected component share a level, and
    every edge goes to the same or a strictly lower level (within one level only
    inside a component, except for the last, catch-all level).
    """
    if max_levels is None:
        max_levels = MAX_LEVELS
    k = B.shape[1]
    if k == 0:
        return np.zeros(0, np.int64), 0
    ends = np.r_[offs, B.shape[0]]
    gptr = B.indptr[ends].astype(np.int64)
    # (int32, no copies where possible: fresh memory is expensive on big models)
    a, z = int(gptr[0]), int(gptr[-1])
    dst = B.indices[a:z]
    cnt = np.diff(gptr)
    if B.nnz:
        nz = B.data[a:z] != 0
        if not nz.all():
            cs = np.zeros(len(nz) + 1, np.int64)
            np.cumsum(nz, out=cs[1:])
            cnt = np.diff(cs[gptr - a])
            dst = dst[nz]
    # edges grouped by source: build the CSR arrays directly (parallel edges do not matter)
    gp = np.zeros(k + 1, np.int64)
    np.cumsum(cnt, out=gp[1:])
    if gp[-1] < 2**31 - 1:
        gp = gp.astype(np.int32)
    G = sp.csr_matrix((np.ones(len(dst), np.int8), dst, gp), shape=(k, k))
    ncomp, lab = connected_components(G, directed=True, connection="strong")
    if ncomp == k and B.shape[0] == k and k >= PI_MIN_GROUPS:
        # an acyclic chain (one row per group): one block, solved by a triangular LU in
        # topological order, instead of one pass per level; ``info["order"]`` hands the
        # order over (scipy numbers components in reverse topological order)
        if info is not None:
            info["order"] = np.argsort(lab, kind="stable")
        return np.zeros(k, np.int64), 1
    cu, cv = np.repeat(lab, cnt), lab[dst]
    cross = cu != cv
    cu, cv = cu[cross].astype(np.int64), cv[cross].astype(np.int64)
    lab = lab.astype(np.int64)
    if ncomp == 1 or cu.size == 0:
        return np.zeros(k, np.int64), 1
    # condensation edges (unique), reverse adjacency: for each component its predecessors
    code = unique(cu * ncomp + cv)
    cu, cv = code // ncomp, code % ncomp
    outdeg = np.bincount(cu, minlength=ncomp).astype(np.int64)
    order = np.argsort(cv, kind="stable")
    pred = cu[order]
    pptr = np.zeros(ncomp + 1, np.int64)
    np.cumsum(np.bincount(cv, minlength=ncomp), out=pptr[1:])
    clevel = np.full(ncomp, -1, np.int64)
    frontier = np.flatnonzero(outdeg == 0)
    lev = 0
    while frontier.size:
        if lev >= max_levels - 1:
            clevel[clevel < 0] = lev  # catch-all block: solved jointly
            break
        clevel[frontier] = lev
        lev += 1
        p = pred[concat_ranges(pptr[frontier], pptr[frontier + 1])]
        if p.size == 0:
            break
        st, cnt = unique(p, return_counts=True)
        outdeg[st] -= cnt
        frontier = st[outdeg[st] == 0]
    if np.any(clevel < 0):  # cannot happen on a DAG; be safe: one joint block
        return np.zeros(k, np.int64), 1
    level = clevel[lab]
    return level, int(level.max()) + 1


class _Block:
    """Rows and local matrix of one level of the quotient."""

    def __init__(self, B, b, offs, groups, num_rows):
        k = len(groups)
        ends = np.r_[offs, num_rows]
        rows = concat_ranges(ends[groups], ends[groups + 1])
        lens = ends[groups + 1] - ends[groups]
        self.k = k
        self.offs = np.zeros(k, np.int64)
        if k > 1:
            np.cumsum(lens[:-1], out=self.offs[1:])
        self.single = len(rows) == k
        sub = B[rows]
        self.sub = sub
        self.b = b[rows]
        # int32 throughout (k < 2**31): fresh memory is expensive on big models
        loc = np.full(B.shape[1], -1, np.int32)
        loc[groups] = np.arange(k, dtype=np.int32)
        cm = loc[sub.indices]
        keep = cm >= 0
        idx_t = np.int32 if len(keep) < 2**31 - 1 else np.int64
        cs = np.zeros(len(keep) + 1, idx_t)
        np.cumsum(keep, out=cs[1:])
        self.inner = sp.csr_matrix((sub.data[keep], cm[keep], cs[sub.indptr]),
                                   shape=(len(rows), k))
        self.rows = rows

    def consts(self, LO, UP):
        """Constant parts ``b + B_out @ LO`` and ``b + B_out @ UP`` (unsolved groups are 0)."""
        return self.b + self.sub @ LO, self.b + self.sub @ UP


def _reduce(q, offs, single, maximize):
    if single:
        return q
    return (np.maximum if maximize else np.minimum).reduceat(q, offs, axis=0)


def _interval_block(blk, bl, bu, lo, up, maximize, thresh, max_iterations, it0, watch=False):
    """Interval iteration on one block from sound bounds ``lo <= x* <= up``.

    Raises :class:`LimitExceeded` when it stalls, runs out of iterations or (``watch``)
    converges too slowly (:class:`.exact.ConvergenceWatch`); the exception carries the
    bounds reached (``bounds``) and the reason (``cause``)."""
    A = blk.inner
    X = np.column_stack([lo, up])
    C = np.column_stack([bl, bu])
    it = it0
    rate = ConvergenceWatch(thresh) if watch else None

    def stop(cause, msg):
        e = LimitExceeded(msg)
        e.bounds, e.cause, e.iterations = (X[:, 0].copy(), X[:, 1].copy()), cause, it
        return e

    while True:
        gap = float(np.max(X[:, 1] - X[:, 0])) if blk.k else 0.0
        if gap <= thresh:
            return X[:, 0].copy(), X[:, 1].copy(), it, gap
        if it >= max_iterations:
            raise stop("reached max_iterations",
                       f"interval iteration did not reach precision {thresh / 2:g} within "
                       f"{max_iterations} iterations (achieved bound {gap / 2:.3g}); raise "
                       f"max_iterations or precision")
        if rate is not None and rate.too_slow(it - it0, gap):
            raise stop("converged too slowly",
                       f"interval iteration converges too slowly (bound {gap / 2:.3g} after "
                       f"{it - it0} iterations)")
        it += 1
        Q = A @ X
        Q += C
        Q = _reduce(Q, blk.offs, blk.single, maximize)
        if not (np.any(Q[:, 0] > X[:, 0]) or np.any(Q[:, 1] < X[:, 1])):
            raise stop("stalled", f"interval iteration stalled after {it} iterations at bound "
                                  f"{gap / 2:.3g}: precision {thresh / 2:g} is below the "
                                  f"floating-point resolution")
        np.maximum(Q[:, 0], X[:, 0], out=X[:, 0])
        np.minimum(Q[:, 1], X[:, 1], out=X[:, 1])


def _exact_block(blk, bl, bu, maximize, bounds, st):
    """The block solved exactly (up to rounding, :func:`.exact.solve_quotient`) for its
    lower and for its upper constants, each solution checked against the interval
    iteration's ``bounds`` (and kept within them)."""
    lo_it, up_it = bounds
    xl, solver, _ = solve_quotient(blk.inner, bl, blk.offs, maximize, lo_it, up_it)
    xu = xl if np.array_equal(bl, bu) else \
        solve_quotient(blk.inner, bu, blk.offs, maximize, lo_it, up_it)[0]
    st["exact"] = st.get("exact", 0) + 1
    st["exact_solver"] = solver
    lo = np.clip(xl, lo_it, up_it)
    up = np.clip(xu, lo_it, up_it)
    return np.minimum(lo, up), np.maximum(lo, up)


def _greedy(q, offs, k, maximize):
    """Index (into the block's rows) of a best row per group (first one on ties)."""
    best = _reduce(q, offs, False, maximize)
    grp = np.repeat(np.arange(k), np.diff(np.r_[offs, len(q)]))
    flag = q == best[grp]
    idx = np.flatnonzero(flag)
    _, first = unique(grp[idx], return_index=True)
    return idx[first], best, grp


def _acyclic_order(blk) -> np.ndarray | None:
    """A topological order of the block's groups if its graph is acyclic (every strongly
    connected component a single group; self-loops allowed), else None: then every
    ``I - P_sigma`` is triangular in that order."""
    known = getattr(blk, "topo_order", None)
    if known is not None:
        return known
    A = blk.inner
    k = blk.k
    ptr = np.r_[blk.offs, A.shape[0]]
    grp = np.repeat(np.arange(k, dtype=np.int32), np.diff(ptr))
    src = np.repeat(grp, np.diff(A.indptr))
    keep = (A.data != 0) & (src != A.indices)
    G = sp.csr_matrix((np.ones(int(keep.sum()), np.int8), (src[keep], A.indices[keep])),
                      shape=(k, k))
    ncomp, lab = connected_components(G, directed=True, connection="strong")
    if ncomp != k:
        return None
    # scipy numbers components in reverse topological order (successors first)
    return np.argsort(lab, kind="stable")


def _solve_verify(blk, bl, bu, maximize, thresh):
    """Policy iteration + verified bounds on one block; ``None`` if not verified.

    Returns ``(lo, up, lo_ok, up_ok, rounds)``: the bounds with flags saying which of
    them was verified (an unverified one is replaced by the trivial bound).
    """
    A = blk.inner
    k = blk.k
    bm = 0.5 * (bl + bu)
    offs = blk.offs
    eye = sp.identity(k, format="csr")
    # start: cheapest paths towards the exits that help (value > 0 for Pmax, < 1 for Pmin)
    # around the harmful ones
    out = np.maximum(1.0 - np.asarray(A.sum(axis=1)).ravel(), 0.0)
    good = np.clip(bm if maximize else out - bm, 0.0, out)
    # one row per group (a DTMC): nothing to choose
    pol = np.arange(k) if blk.single else _risk_policy(blk, good, out - good)
    lu = lu_pol = x = None
    factorisations = 0
    topo = _acyclic_order(blk)

    def factorise(M):
        nonlocal lu, lu_pol, factorisations
        if topo is not None:
            try:
                lu = _PermutedLU(M, topo)
            except RuntimeError:
                return False
            lu_pol = pol
            factorisations += 1
            return True
        try:
            # I - P_sigma is a nonsingular M-matrix (sigma is proper): LU without
            # pivoting under a symmetric permutation is stable, and twice as fast;
            # small supernode panels are another ~25% faster on grid-like models
            lu = spla.splu(M.tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                           relax=1, panel_size=5, options={"SymmetricMode": True})
        except RuntimeError:  # singular: numerically improper policy
            return False
        lu_pol = pol
        factorisations += 1
        return True

    def krylov(M, rhs, x0, tol):
        # the LU of an earlier policy preconditions the new one (few rows differ)
        y, ok = _gmres(M, rhs, x0, lu.solve, tol, KRYLOV_MAX_ITER)
        return y if ok else None

    rounds = 0
    # improvements below this are left to the optimistic verification (LU noise)
    tol = min(1e-12, thresh / 64)
    for rounds in range(1, PI_MAX_ROUNDS + 1):
        M = (eye - (A if blk.single else A[pol])).tocsr()
        rhs = bm[pol]
        y = None
        if lu is not None and np.count_nonzero(pol != lu_pol) <= KRYLOV_MAX_CHANGED:
            y = krylov(M, rhs, x, _KRYLOV_TOL)
        if y is None:
            if not factorise(M):
                return None
            y = _refined(lu, M, rhs, 1)
        x = y
        if not np.all(np.isfinite(x)):
            return None
        q = A @ x + bm
        best = _reduce(q, offs, False, maximize)
        improve = best > x + tol if maximize else best < x - tol
        # improvements far below the precision are left to the optimistic verification
        if not improve.any() or float(np.max(np.abs(best - x))) <= thresh / 8:
            break
        if rounds == PI_MAX_ROUNDS:
            break  # not converged: keep the evaluated policy, the verification decides
        newpol, _, _ = _greedy(q, offs, k, maximize)
        pol = np.where(improve, newpol, pol)
    P = A if blk.single else A[pol]
    ones = np.ones(k)
    # x solves the system for bm; xl = x - d and xu = x + d with M d = (bu - bl) / 2 (zero
    # on the first level, else small: few digits suffice); w needs w - P w close to 1 only
    h = 0.5 * (bu - bl)[pol]
    sol = None
    if lu_pol is not pol:
        d = np.zeros(k) if not h.any() else krylov(M, h, np.zeros(k), _KRYLOV_TOL)
        w = None if d is None else krylov(M, ones, np.zeros(k), 1e-2)
        if w is not None:
            sol = x - d, x + d, w
    for _ in range(2):
        if sol is None:
            if lu_pol is not pol and not factorise(M):
                return None
            if h.any():
                d, w = _refined(lu, M, np.column_stack([h, ones]), 1).T
            else:
                d, w = 0.0, _refined(lu, M, ones, 1)
            sol = x - d, x + d, w
        xl, xu, w = sol
        if not (np.all(np.isfinite(xl)) and np.all(np.isfinite(xu))
                and np.all(np.isfinite(w))):
            return None
        w = np.maximum(w, 1.0)
        # w - P w >= cw: raising a bound by t * w raises its Bellman image by >= t * cw
        cw = min(float(np.min(w - P @ w)), 1.0)
        if cw > 0.5:
            break
        if lu_pol is pol:
            return None
        sol = None
    stats = getattr(blk, "stats", None)
    if stats is not None:
        stats["factorisations"] = stats.get("factorisations", 0) + factorisations
        stats["rounds"] = stats.get("rounds", 0) + rounds
    # floating-point slack of the checks: the forward error bound of evaluating one row
    # (a dot product of its entries plus the constant) is about (entries + 2) ulps of 1
    row_slack = (np.diff(A.indptr).astype(np.float64) + 2.0) * _EPS
    slack_pol = np.maximum(row_slack[pol], _ULPS)
    slack_grp = np.maximum(np.maximum.reduceat(row_slack, offs) if k else row_slack, _ULPS)
    ulps_w = float(slack_pol.max(initial=_ULPS)) / cw * (1.0 + 1e-9)
    # residuals decide the first epsilon; verified in floating point, enlarged on failure
    rl = np.abs(xl - (P @ xl + bl[pol]))
    ru = np.abs(xu - (P @ xu + bu[pol]))
    eps = max(4.0 * float(max(rl.max(initial=0.0), ru.max(initial=0.0))) / cw, 1e-15)
    wmax = float(w.max())
    eps0 = eps
    lo_ok = up_ok = False
    lo = up = None

    for _ in range(6):
        if eps * wmax > thresh:
            break
        l = np.maximum(xl - eps * w, 0.0)
        u = np.minimum(xu + eps * w, 1.0)
        if maximize:  # lower: l <= B_sigma(l);  upper: B(u) <= u
            if not lo_ok and np.all(P @ l + bl[pol] >= l - slack_pol):
                # l <= B_sigma(l) + t with P_sigma w <= w - cw gives
                # l - (t / cw) w <= B_sigma(l - (t / cw) w)
                lo, lo_ok = np.maximum(l - ulps_w * w, 0.0), True
            if not up_ok:
                bad = _reduce(A @ u + bu, offs, blk.single, True) - u - slack_grp
                if np.all(bad <= 0):
                    up, up_ok = u, True
        else:  # lower: B(l) >= l;  upper: u >= B_sigma(u)
            if not lo_ok and np.all(_reduce(A @ l + bl, offs, blk.single, False) >= l - slack_grp):
                lo, lo_ok = l, True
            if not up_ok and np.all(P @ u + bu[pol] <= u + slack_pol):
                up, up_ok = np.minimum(u + ulps_w * w, 1.0), True
        if lo_ok and up_ok:
            break
        eps *= 8.0
    if not up_ok and (lo_ok or not maximize):
        # optimistic verification (Hartmanns & Kaminski): guess slightly above the
        # candidate and apply the Bellman operator until the guess is inductive; first
        # with the residual-sized slack (a slack proportional to w is not inductive where
        # the values are flat and other actions take longer), then with the enlarged one
        for e in ((eps0, eps) if eps0 < eps else (eps,)):
            u = np.minimum(xu + (e * w + thresh / 16), 1.0)
            for _ in range(OVI_ROUNDS):
                if maximize:
                    nu = _reduce(A @ u + bu, offs, blk.single, True)
                else:
                    nu = P @ u + bu[pol]
                if np.all(nu <= u + (slack_grp if maximize else slack_pol)):
                    up, up_ok = u, True
                    break
                np.minimum(nu, 1.0, out=u)
            if up_ok:
                break
    if lo is None:
        lo = np.zeros(k)
    if up is None:
        up = np.ones(k)
    return lo, up, lo_ok, up_ok, rounds


def topological_bounds(B: sp.csr_matrix, b: np.ndarray, offs: np.ndarray, maximize: bool,
                       precision: float, max_iterations: int, *, solve: bool = True,
                       stats: dict | None = None,
                       exact: bool = False) -> tuple[np.ndarray, np.ndarray, int, float]:
    """Sound bounds on the unique fixpoint of the quotient ``(B, b, offs)``.

    Returns ``(lo, up, iterations, bound)`` with ``bound = max(up - lo) / 2 <= precision``;
    ``iterations`` counts interval-iteration sweeps (each over one level) plus
    policy-iteration rounds.  ``solve=False`` disables solve-and-verify (pure
    topological interval iteration).  Raises :class:`LimitExceeded` like interval iteration,
    unless ``exact``: then a level whose interval iteration stalls, runs out of
    iterations or converges too slowly (:class:`.exact.ConvergenceWatch`) is solved
    exactly instead (:func:`.exact.solve_quotient`, for its lower and its upper
    constants: exact up to rounding), whose solutions become its bounds; ``stats`` then
    counts such levels (``exact``) with the solver and the reason.
    """
    k = B.shape[1]
    LO = np.zeros(k)
    UP = np.zeros(k)
    if k == 0:
        return LO, UP, 0, 0.0
    info: dict = {}
    level, L = quotient_levels(B, offs, info=info)
    order = np.argsort(level, kind="stable")
    splits = np.searchsorted(level[order], np.arange(1, L))
    blocks = np.split(order, splits)
    # levels with internal edges (the only ones adding to the gap): their thresholds grow
    # linearly up to 2 * precision, so each is strictly above what it inherits
    ptr = np.r_[offs, B.shape[0]]
    row_group = np.repeat(np.arange(k), np.diff(ptr))
    lev = level.astype(np.int32)
    lsrc = np.repeat(lev[row_group], np.diff(B.indptr))
    same = lsrc == lev[B.indices]
    inner = np.zeros(len(blocks), bool)
    inner[lsrc[same]] = True
    J = max(int(inner.sum()), 1)
    it = 0
    st = {"levels": L, "trivial": 0, "interval": 0, "verified": 0, "fallback": 0}
    j = 0
    for i, groups in enumerate(blocks):
        blk = _Block(B, b, offs, groups, B.shape[0])
        if "order" in info and L == 1:
            blk.topo_order = info["order"]  # the block is the whole quotient, in order
        if blk.inner.nnz:
            j += 1
        thresh = 2.0 * precision * min(j, J) / J
        bl, bu = blk.consts(LO, UP)
        blk.sub = None  # not needed any more: keeps the memory peak of the solvers low
        if blk.inner.nnz == 0:  # trivial components: exact in one pass
            lo = _reduce(bl, blk.offs, blk.single, maximize)
            up = _reduce(bu, blk.offs, blk.single, maximize)
            st["trivial"] += 1
        else:
            lo0, up0 = np.zeros(blk.k), np.ones(blk.k)
            done = False
            if solve and blk.k >= PI_MIN_GROUPS:
                blk.stats = st
                res = _solve_verify(blk, bl, bu, maximize, thresh)
                if res is not None:
                    lo0, up0, lo_ok, up_ok, rounds = res
                    it += rounds
                    done = lo_ok and up_ok and float(np.max(up0 - lo0)) <= thresh
                    st["verified" if done else "fallback"] += 1
                else:
                    st["fallback"] += 1
            if done:
                lo, up = lo0, up0
            else:
                st["interval"] += 1
                try:
                    lo, up, it, _ = _interval_block(blk, bl, bu, lo0, up0, maximize, thresh,
                                                    max_iterations, it, watch=exact)
                except LimitExceeded as e:
                    if not exact:
                        raise
                    st["exact_cause"] = f"interval iteration {e.cause}"
                    it = e.iterations
                    lo, up = _exact_block(blk, bl, bu, maximize, e.bounds, st)
        LO[groups] = lo
        UP[groups] = up
    if stats is not None:
        stats.update(st)
    gap = float(np.max(UP - LO))
    return LO, UP, it, gap / 2
