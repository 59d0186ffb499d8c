"""Step-bounded path formulas: ``F<=k a``, ``a U[lo,hi] b``, ``G>=k a``.

A PRISM time bound on ``F``, ``G`` or ``U`` in a discrete-time model becomes a
step window ``[lo, hi]`` (``hi`` None: unbounded above), with PRISM's and
Storm's semantics (step ``i`` is the state reached after ``i`` transitions; the
initial state is step 0):

=========  =============  ==========================================
bound      window         note
=========  =============  ==========================================
``<=k``    ``[0, k]``     ``F<=0 a`` is ``a`` now
``<k``     ``[0, k-1]``   ``<0`` is an error (no step is below 0)
``>=k``    ``[k, inf)``
``>k``     ``[k+1, inf)``
``=k``     ``[k, k]``
``[a,b]``  ``[a, b]``     ``b < a`` is an error
=========  =============  ==========================================

* ``F[lo,hi] a``: ``a`` holds at some step ``i`` in the window;
* ``G[lo,hi] a``: ``a`` holds at every step in the window (``!F[lo,hi] !a``);
* ``a U[lo,hi] b``: ``b`` holds at some step ``i`` in the window and ``a`` at
  every step before ``i``.

:class:`StepBounded` is one such operator whose operands are state formulas
(Boolean combinations of propositions), possibly negated: the shape that
:mod:`pmc_kit.checker.bounded` computes by bounded value iteration for any
window.  :func:`unroll` expands an operator into nested ``X`` (for operators
nested in a larger LTL formula, and as an independent oracle); it is iterative
and its size grows with the window, so callers bound the window first.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..ltl import FALSE, TRUE, And, F, Formula, G, Not, Or, U, X

__all__ = ["StepBounded", "unroll", "window_text", "unrolled_depth", "storm_path"]


def window_text(lo: int, hi: int | None) -> str:
    """The PRISM bound of a window: ``<=k``, ``=k``, ``>=k`` or ``[lo,hi]``."""
    if hi is None:
        return f">={lo}"
    if lo == hi:
        return f"={lo}"
    if lo == 0:
        return f"<={hi}"
    return f"[{lo},{hi}]"


def unrolled_depth(lo: int, hi: int | None) -> int:
    """How many ``X`` the unrolling of a window nests: ``lo`` plus the window's width."""
    return lo + (0 if hi is None else max(hi - lo, 0))


def unroll(op: str, lo: int, hi: int | None, right: Formula, left: Formula = TRUE) -> Formula:
    """``F``/``G``/``U`` on the window ``[lo, hi]`` as nested ``X`` (built iteratively).

    ``F[lo,hi] a = X^lo (a | X(a | ... X a))`` with ``hi - lo`` nested ``X``;
    ``G`` dually with ``&``; ``a U[lo,hi] b = (a & X)^lo (b | (a & X(b | ...)))``;
    ``hi = None`` ends in the unbounded operator.
    """
    if op not in ("F", "G", "U"):
        raise ValueError(f"op: got {op!r}, expected 'F', 'G' or 'U'")
    if hi is not None and hi < lo:
        return TRUE if op == "G" else FALSE
    if op in ("F", "G"):
        unbounded, join = (F, Or) if op == "F" else (G, And)
        if hi is None:
            f = unbounded(right)
        else:
            f = right
            for _ in range(hi - lo):
                f = join(right, X(f))
        for _ in range(lo):
            f = X(f)
        return f
    if hi is None:
        f = U(left, right)
    else:
        f = right
        for _ in range(hi - lo):
            f = Or(right, And(left, X(f)))
    for _ in range(lo):
        f = And(left, X(f))
    return f


@dataclass(frozen=True)
class StepBounded:
    """``[!] op[lo,hi]`` on state formulas: ``F`` and ``G`` use ``right``, ``U`` is
    ``left U right``.

    Attributes
    ----------
    op : ``"F"``, ``"G"`` or ``"U"``
    lo, hi : int, int or None
        The step window (``hi`` None: unbounded above; ``lo <= hi``).
    right, left : Formula
        Temporal-free formulas over proposition names (``left`` is ``true`` for F, G).
    negated : bool
        The path formula is the negation ``!(op[lo,hi] ...)``.
    """

    op: str
    lo: int
    hi: int | None
    right: Formula
    left: Formula = TRUE
    negated: bool = False

    def __post_init__(self):
        if self.op not in ("F", "G", "U"):
            raise ValueError(f"op: got {self.op!r}, expected 'F', 'G' or 'U'")
        if self.lo < 0 or (self.hi is not None and self.hi < self.lo):
            raise ValueError(f"invalid step window [{self.lo}, {self.hi}]")
        if not (self.right.is_boolean() and self.left.is_boolean()):
            raise ValueError("the operands of a step-bounded operator must be state formulas")

    @property
    def horizon(self) -> int:
        """The last step the window constrains (``hi``; ``lo`` when unbounded above)."""
        return self.lo if self.hi is None else self.hi

    def aps(self) -> tuple[str, ...]:
        return tuple(sorted(set(self.left.aps()) | set(self.right.aps())))

    def unroll(self) -> Formula:
        """The equivalent LTL formula with nested ``X`` (size grows with the window)."""
        f = unroll(self.op, self.lo, self.hi, self.right, self.left)
        return Not(f) if self.negated else f

    def __str__(self) -> str:
        b = window_text(self.lo, self.hi)
        if self.op == "U":
            s = f"({self.left}) U{b} ({self.right})"
        else:
            s = f"{self.op}{b} ({self.right})"
        return f"!({s})" if self.negated else s


def storm_path(b: StepBounded, show) -> str:
    """Storm's text of a step-bounded path (``show`` renders a state formula).

    Storm has no bounded G (``G[w] a`` is written ``!F[w] !a``); its MDP engine
    wants an upper bound; and its bounded-until engine counts a start in ``b`` as
    success for ``a U[lo,hi] b`` with ``lo > 0`` even where ``a`` fails.  Such
    windows go through Storm's LTL path (chosen by a conjunction with true),
    which has PRISM's semantics.
    """
    w = window_text(b.lo, b.hi)
    neg = b.negated
    if b.op == "G":
        body, neg = f"F{w} ({show(Not(b.right))})", not neg
    elif b.op == "F":
        body = f"F{w} ({show(b.right)})"
    else:
        body = f"({show(b.left)}) U{w} ({show(b.right)})"
    if neg:
        body = f"!({body})"
    ltl = b.hi is None or (b.op == "U" and b.lo > 0 and b.left is not TRUE)
    return f"({body}) & true" if ltl else body
