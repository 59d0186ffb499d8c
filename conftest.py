"""Doctest collection over ``pmc_kit``: modules that import an optional dependency at
the top (torch for the deep agents) are left out when it is not installed."""

import ast
import importlib.util
from pathlib import Path

OPTIONAL = ("torch", "gymnasium", "matplotlib", "ray", "stormpy")


def _installed(name: str) -> bool:
    try:
        return importlib.util.find_spec(name) is not None
    except (ImportError, ValueError):
        return False


def _top_level_imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    out = set()
    for node in tree.body:
        if isinstance(node, ast.Import):
            out.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            out.add(node.module.split(".")[0])
    return out


_missing = {name for name in OPTIONAL if not _installed(name)}
collect_ignore = sorted(
    str(p.relative_to(Path(__file__).parent))
    for p in (Path(__file__).parent / "pmc_kit").rglob("*.py")
    if _missing & _top_level_imports(p)
) if _missing else []
