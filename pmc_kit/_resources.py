"""Access to the data files shipped with pmc_kit (grammars)."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

__all__ = ["grammar_text"]


@lru_cache(maxsize=None)
def grammar_text(name: str) -> str:
    """The text of ``grammars/<name>``.

    In an installed wheel the grammars live in the package (``pmc_kit/grammars``);
    in a source checkout (editable install) they live in the top-level
    ``grammars/`` folder.
    """
    here = Path(__file__).resolve().parent
    for src in (here / "grammars" / name, here.parent / "grammars" / name):
        if src.is_file():       # an installed wheel, or a source checkout
            return src.read_text(encoding="utf-8")
    from importlib import resources   # a package that is not on the file system
    res = resources.files("pmc_kit").joinpath("grammars", name)
    if res.is_file():
        return res.read_text(encoding="utf-8")
    raise FileNotFoundError(f"grammar {name!r} is missing from the pmc_kit installation")
