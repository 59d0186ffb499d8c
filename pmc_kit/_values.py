"""Parsing and checking of command-line values, without click (the CLI wraps these in
click parameter types, so that a bad value is reported for its option)."""

from __future__ import annotations

from collections.abc import Sequence

from .errors import OptionError

__all__ = ["comma_list"]


def comma_list(text: str, *, choices: Sequence[str] | None = None,
               low: int | None = None) -> list:
    """``"0,1,2"`` -> ``[0, 1, 2]`` (integers, at least ``low``), or with ``choices``
    ``"dqn,diql"`` -> ``["dqn", "diql"]`` (names from ``choices``); items are distinct.

    Raises :class:`~pmc_kit.errors.OptionError` (a ValueError) on a bad item.
    """
    items = [x.strip() for x in str(text).split(",")]
    what = "names" if choices is not None else "integers"
    if not any(items):
        raise OptionError(f"expected a comma-separated list of {what}, got {text!r}")
    out: list = []
    for x in items:
        if not x:
            raise OptionError(f"empty item in {text!r}")
        if choices is not None:
            if x not in choices:
                raise OptionError(f"{x!r} is not one of {', '.join(choices)}")
            v: int | str = x
        else:
            try:
                v = int(x)
            except ValueError:
                raise OptionError(f"{x!r} is not an integer (in {text!r})") from None
            if low is not None and v < low:
                raise OptionError(f"{v} is smaller than {low}")
        if v in out:
            raise OptionError(f"{x!r} is given twice")
        out.append(v)
    return out
