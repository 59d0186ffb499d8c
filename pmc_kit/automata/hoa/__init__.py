"""HOA v1 (Hanoi Omega-Automata format) input and output: :func:`to_hoa`
(:mod:`.write`) and :func:`parse_hoa` (:mod:`.read`)."""

from .read import parse_hoa, read_hoa
from .write import to_hoa

__all__ = ["to_hoa", "parse_hoa"]


def __getattr__(name: str):
    if name == "HoaAutomaton":  # deprecated, see read.HoaAutomaton
        from . import read
        return read.HoaAutomaton
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
