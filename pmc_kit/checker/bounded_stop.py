"""Sound early stops of bounded value iteration for large step bounds.

A phase of :mod:`.bounded` computes ``x_bottom = T^K x_top`` for a monotone step
``T`` (``opt_c (B y + b)``, ``B >= 0`` substochastic, ``b >= 0``).  When an
iterate repeats bitwise the phase is over; otherwise, for a large ``K``, two
certificates end it early with sound per-state bounds ``lo <= x_bottom <= hi``
(exact arithmetic on the model's floating-point probabilities):

*V-gap* (windows).  From ``W_hi`` = the indicator, the exact iterates of an
``F``/``U`` window are non-decreasing in the number of steps and bounded by the
unbounded optimum ``V`` of ``a U b`` (``G``: non-increasing, bounded below by
``V`` of ``G a``).  So once the current iterate ``w`` and a sound bound on
``V`` (from :func:`~pmc_kit.checker.reach.reach_prob` with a sound method) are
within ``2 * precision`` of each other at every state, every later iterate lies
between them: ``lo = w``, ``hi = V_up`` (``G``: ``lo = V_low``, ``hi = w``).

*Ratio bound* (homogeneous phases: ``G`` windows and prefixes, where ``b = 0``
so ``T(c y) = c T(y)`` for ``c >= 0``).  If ``r_lo v <= T v <= r_hi v`` for the
iterate ``v`` then, by monotonicity and homogeneity, ``r_lo^R v <= T^R v <=
r_hi^R v`` for every ``R`` (the Collatz-Wielandt bounds; ``r`` ranges over the
ratios ``(T v)_s / v_s``).  After enough steps ``v`` is close to the slowest
mode of ``T`` and the ratios agree to the last bits, so ``10^7`` remaining steps
cost a few thousand: on a slowly mixing model, where the values after ``10^7``
steps are far from ``V``, this is the certificate that applies.  The ratios of a
double-precision iterate scatter by its own rounding (about ``1e-16``), which
``R = 10^7`` steps would amplify to ``1e-9``; so the ratio test runs on short
stretches of the iteration in ``numpy.longdouble`` (64-bit mantissa on x86),
where that scatter is ``1e-19`` (where ``longdouble`` is ``double``, the test
still applies to coarser precisions and shorter tails).

Rounding.  The computed iterate ``x~`` is not the exact one: each step has a
relative error of at most ``gamma`` (:func:`~pmc_kit.checker.bounded_kernel.gamma`:
non-negative sums; the optimum is exact), and as ``T`` is monotone with
``T(c y) <= c T(y)`` for ``c >= 1`` (``b >= 0``), the errors of ``j`` steps stay
within the relative factor ``(1 + gamma)^j``: the exact iterate lies in
``[x~ (1 - G), x~ / (1 - G)]`` with ``G = sum gamma / (1 - sum gamma)``
(:class:`Rounding`), up to an absolute error below :data:`UNDERFLOW_SLACK` from
products below the smallest normal number (the ratio test checks that its own step
has none).  The bounds returned here include that factor and that slack, the ratio
test bounds the exact ``T v`` by ``fl(T v) / (1 -+ gamma)``, and a solver's bound on
``V`` is widened by :data:`SOLVER_SLACK` (its own rounding, "a few ulps"); they
are clipped to ``[0, 1]`` (a model whose rows sum to a few ulps above 1 may
have exact iterates a few ulps above 1, which are no probabilities).  So the bounds
contain the exact value of the property for the model's probabilities as
floating-point numbers; the full iteration, in contrast, is exact only up to its
rounding (about ``k`` ulps after ``k`` steps in the worst case).

Schedulers.  A stopped phase keeps, for its remaining (earlier) steps, the
decisions of the last computed step where the iterate itself is the bound that
matters (``Pmax`` of ``F``/``U``: ``T_sigma^R w >= w``; ``Pmin`` of ``G``:
``T_sigma^R w <= w``; the ratio bound: ``sigma`` is optimal for ``v``, and the
same bounds hold for the linear ``T_sigma``), and an optimal stationary scheduler
of ``V`` where ``V`` is the bound (``Pmin`` of ``F``/``U``, ``Pmax`` of ``G``).
"""

from __future__ import annotations

import numpy as np

__all__ = ["EarlyStop", "Rounding", "U_DOUBLE", "U_LONG", "EXTENDED", "SOLVER_SLACK",
           "UNDERFLOW_SLACK", "vgap_bounds", "ratio_bounds", "widen"]

U_DOUBLE = 2.0 ** -53
#: the unit roundoff of numpy.longdouble on this machine
U_LONG = float(np.finfo(np.longdouble).eps) / 2
#: whether longdouble is more precise than double here
EXTENDED = U_LONG < U_DOUBLE / 2
#: absolute allowance for the rounding of a sound solver's bounds
SOLVER_SLACK = 16 * U_DOUBLE
#: absolute allowance for products below the smallest normal number (each such
#: rounding is below 1e-323; this covers more than 1e20 of them)
UNDERFLOW_SLACK = 1e-300

#: the first check after this many steps, then after every half as many more again
FIRST_CHECK = 256
#: a V-gap test every this many steps once V is known
VGAP_EVERY = 32
#: the solver of V may iterate a sixteenth of the remaining steps, within these
#: limits (a V that converges more slowly than that would not end the phase early)
TAIL_ITERATIONS = (1000, 20000)
#: the ratio tests of a stretch, at these steps after a check
STRETCH_TESTS = (8, 32, 128, 256)
#: below this scatter of the ratios, the iterate's rounding limits the ratio test: a
#: stretch in extended precision follows
NOISE_FLOOR = 1e3 * U_DOUBLE


class Rounding:
    """The accumulated relative rounding bound ``sum gamma`` of the computed iterates
    since the last exact values (or sound bounds)."""

    def __init__(self) -> None:
        self.total = 0.0

    @staticmethod
    def factor(total: float) -> float:
        """``G`` with ``(1 + gamma)^j <= 1 / (1 - G)`` and ``1 / (1 + gamma)^j >= 1 - G``."""
        return total / (1.0 - total) if total < 0.5 else float("inf")


def widen(dtype, rel: float, up: bool):
    """The factor ``1 + rel`` (``up``) or ``1 - rel`` (at least 0) in the float type
    ``dtype``, with two more units of its roundoff, so that the factor's own
    rounding cannot make it tighter."""
    t = np.dtype(dtype).type
    u = float(np.finfo(dtype).eps) / 2
    return t(1) + t(rel + 2 * u) if up else max(t(0), t(1) - t(rel + 2 * u))


def _down(a: np.ndarray) -> np.ndarray:
    """Round down to double (from any float dtype)."""
    d = np.asarray(a, np.float64)
    return np.where(d > a, np.nextafter(d, -np.inf), d) if a.dtype != np.float64 else d


def _up(a: np.ndarray) -> np.ndarray:
    d = np.asarray(a, np.float64)
    return np.where(d < a, np.nextafter(d, np.inf), d) if a.dtype != np.float64 else d


def vgap_bounds(mode: str, w: np.ndarray, total: float, v_lo: np.ndarray, v_hi: np.ndarray):
    """Bounds on the end of a phase from its current iterate ``w`` (rounding ``total``)
    and bounds ``v_lo <= V <= v_hi`` on the fixed point ``V`` of its step.  ``mode``:
    ``"up"`` (the exact iterates are non-decreasing: ``F``/``U`` windows),
    ``"down"`` (non-increasing: ``G`` windows) or ``"any"``, where only the step's
    monotonicity and non-expansiveness are used: with ``d = max_s |w_s - V_s|``
    every later iterate is within ``d`` of ``V`` at every state.  None if the
    bounds contradict each other (a sign of a wrong bound on ``V``)."""
    g = Rounding.factor(total)
    w_lo = np.maximum(0.0, w * widen(np.float64, g + 2 * U_DOUBLE, False) - UNDERFLOW_SLACK)
    w_hi = np.minimum(1.0, w * widen(np.float64, g / (1 - g) + 2 * U_DOUBLE, True)
                      + UNDERFLOW_SLACK)
    v_lo = np.maximum(0.0, v_lo - SOLVER_SLACK)
    v_hi = np.minimum(1.0, v_hi + SOLVER_SLACK)
    if mode == "up":
        lo, hi = w_lo, v_hi
    elif mode == "down":
        lo, hi = v_lo, w_hi
    else:
        above = max(0.0, float(np.max(w_hi - v_lo, initial=0.0)))
        below = max(0.0, float(np.max(v_hi - w_lo, initial=0.0)))
        lo = np.maximum(0.0, v_lo - below)
        hi = np.minimum(1.0, v_hi + above)
    if np.any(lo > hi):
        return None
    return lo, hi


def _pow(r, e: int, u: float, down: bool):
    """``r**e`` rounded outwards (``r >= 0``, ``e >= 0``, in ``r``'s float type)."""
    if r <= 0:
        return r * 0
    err = 4 * u * (1 + e * abs(float(np.log(r))))
    return (r ** e) * widen(type(r), err, not down)


def ratio_bounds(v: np.ndarray, w: np.ndarray, total_v: float, gam: float, u: float,
                 exponent: int, min_prob: float, monotone_down: bool):
    """Bounds on ``T^exponent`` of the exact iterate at ``v`` (rounding ``total_v``), from
    ``w = fl(T v)`` (one step with relative error ``gam``, unit roundoff ``u``), as
    doubles, and the relative scatter of the ratios ``w / v``; ``(None, None, scatter)``
    when no bound follows (a product might underflow, or ``T v`` is positive where
    ``v`` is 0 and no monotone cap applies)."""
    pos = v > 0
    if not pos.any():
        z = np.zeros(len(v))
        return z, z + UNDERFLOW_SLACK, 0.0
    vp = v[pos]
    if float(vp.min()) * min_prob < float(np.finfo(v.dtype).tiny) * 2.0 ** 64:
        return None, None, None
    grows = bool(np.any(w[~pos] > 0))
    r = w[pos] / vp
    r_min, r_max = r.min(), r.max()
    scatter = float((r_max - r_min) / r_max) if r_max > 0 else 0.0
    dt = v.dtype
    # exact (T v)_s / v_s lies within [r (1 - u)(1 - gam), r (1 + u) / (1 - gam)]
    r_lo = r_min * widen(dt, gam + 2 * u, False)
    r_hi = r_max * widen(dt, gam * (1 + 2 * gam) + 2 * u, True)
    g = Rounding.factor(total_v)
    lo = _pow(r_lo, exponent, u, True) * v * widen(dt, g + 2 * u, False)
    cap = v * widen(dt, g / (1 - g) + 2 * u, True)
    if monotone_down and (grows or r_hi >= 1):
        hi = cap
    elif grows:
        return None, None, scatter
    else:
        hi = _pow(r_hi, exponent, u, False) * cap
        if monotone_down:
            hi = np.minimum(hi, cap)
    return (np.maximum(0.0, _down(lo) - UNDERFLOW_SLACK),
            np.minimum(1.0, _up(hi) + UNDERFLOW_SLACK), scatter)


class EarlyStop:
    """When and how a phase of bounded value iteration may stop early.

    ``kind``: ``"up"`` (an ``F``/``U`` window), ``"down"`` (a ``G`` window) or
    ``"free"`` (a prefix: homogeneous, not monotone).  ``tail``: a callable
    ``tail(max_iterations)`` returning ``(cols, scheduler)``, the unbounded value
    ``V`` (columns value, lower, upper, of every state) and its scheduler, or None
    (computed at most once, when at least as many steps remain as are done, with
    at most :data:`TAIL_ITERATIONS` solver iterations: a
    :class:`~pmc_kit.errors.LimitExceeded` disables the test).  ``structural``: the
    iterates are monotone by construction (a window of the optimal operator from
    its indicator); otherwise the V-gap test uses only non-expansiveness (mode
    ``"any"`` of :func:`vgap_bounds`) and the ratio test no monotone cap.
    ``ratio``: the ratio test applies (default: a homogeneous phase, not ``"up"``).
    """

    def __init__(self, kind: str, precision: float, tail=None, *, structural: bool = True,
                 ratio: bool | None = None, extended: bool = EXTENDED):
        if kind not in ("up", "down", "free"):
            raise ValueError(f"kind: got {kind!r}")
        self.kind = kind
        self.precision = float(precision)
        self.tail = tail if kind != "free" else None
        self.ratio = (kind != "up") if ratio is None else ratio
        self.structural = structural
        self.extended = extended
        self.V = None              # (lo, hi) on the phase's states
        self.V_sched = None
        self.checkpoint = FIRST_CHECK
        self.next_vgap = None
        self.stretch = None        # steps of the ratio tests of the current stretch
        self.next_at = FIRST_CHECK
        self.how = None            # "vgap" or "ratio" after a stop
        self.spread = None         # relative scatter of the ratios at the last test

    # ------------------------------------------------------------ bookkeeping
    def _schedule(self) -> None:
        cands = [self.checkpoint]
        if self.next_vgap is not None:
            cands.append(self.next_vgap)
        if self.stretch:
            cands.append(self.stretch[0])
        self.next_at = min(cands)

    def visit(self, done: int, remaining: int, act: np.ndarray, v: np.ndarray,
              w: np.ndarray, total_v: float, total_w: float, gam: float, u: float,
              min_prob: float, col_lo: int | None, col_hi: int | None):
        """Called when ``done >= next_at``.  ``v``, ``w``: the iterates before and after
        the last step (rows of ``act``; ``col_lo``/``col_hi`` the columns to bound
        from below/above, None for a 1-D iterate), ``total_v``/``total_w`` their
        rounding bounds, ``gam``/``u`` the step's.  Returns ``("stop", lo, hi)``,
        ``("precise", on)`` (start/end an extended-precision stretch) or None."""
        out = None
        ratio_now = False
        if done >= self.checkpoint:
            self.checkpoint = done + done // 2
            if self.tail is not None and self.V is None and remaining >= done:
                self._compute_tail(act, remaining)
                if self.V is not None:
                    self.next_vgap = done
            if remaining >= 2 * STRETCH_TESTS[-1] and self.ratio and not self.stretch:
                ratio_now = True
                self.stretch = [done + s for s in STRETCH_TESTS]
        if self.next_vgap is not None and done >= self.next_vgap:
            self.next_vgap = done + VGAP_EVERY
            b = self._vgap(w, total_w)
            if b is not None:
                return self._stop("vgap", b)
        if self.stretch and (ratio_now or done >= self.stretch[0]):
            while self.stretch and self.stretch[0] <= done:
                self.stretch.pop(0)
            b = self._ratio(v, w, total_v, gam, u, remaining + 1, min_prob, col_lo, col_hi)
            if b is not None:
                return self._stop("ratio", b)
            if ratio_now and self.extended and u >= U_DOUBLE and self.spread is not None \
                    and self.spread < NOISE_FLOOR:
                out = ("precise", True)
            elif not self.stretch and u < U_DOUBLE:
                out = ("precise", False)
        self._schedule()
        return out

    def _stop(self, how, b):
        self.how = how
        self.stretch = None
        self.next_vgap = None
        return ("stop",) + tuple(b)

    def _compute_tail(self, act: np.ndarray, remaining: int) -> None:
        from ..errors import LimitExceeded
        cap = min(max(remaining // 16, TAIL_ITERATIONS[0]), TAIL_ITERATIONS[1])
        try:
            cols, sched = self.tail(cap)
        except LimitExceeded:
            self.tail = None
            return
        self.tail = None
        self.V = (cols[act, 1], cols[act, 2])
        self.V_sched = sched

    def _good(self, lo, hi) -> bool:
        return float(np.max(hi - lo, initial=0.0)) <= 2 * self.precision

    def _vgap(self, w, total_w):
        if w.ndim != 1:
            return None
        mode = self.kind if self.structural else "any"
        b = vgap_bounds(mode, w, total_w, *self.V)
        if b is None:
            self.V = None
            self.next_vgap = None
            return None
        return b if self._good(*b) else None

    def _ratio(self, v, w, total_v, gam, u, exponent, min_prob, col_lo, col_hi):
        down = self.kind == "down" and self.structural
        if v.ndim == 1:
            lo, hi, sc = ratio_bounds(v, w, total_v, gam, u, exponent, min_prob, down)
        else:
            lo, _, s1 = ratio_bounds(v[:, col_lo], w[:, col_lo], total_v, gam, u, exponent,
                                     min_prob, down)
            _, hi, s2 = ratio_bounds(v[:, col_hi], w[:, col_hi], total_v, gam, u, exponent,
                                     min_prob, down)
            sc = None if s1 is None or s2 is None else max(s1, s2)
        self.spread = sc
        if lo is None or hi is None:
            return None
        return (lo, hi) if self._good(lo, hi) else None
