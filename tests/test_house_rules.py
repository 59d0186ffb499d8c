"""House rules for the code of pmc_kit (the layer rule is in test_layers.py).

* no import cycle inside a package, counting imports inside functions too (a package's
  modules and sub-packages form a DAG; the package's own ``__init__`` is its facade and
  is left out);
* no module imports another module's private name (``from .x import _y``); dunders
  such as ``__version__`` and the public names of a private module (``from ._io import
  read_text``) are fine;
* every module under 600 lines, the parsers aside;
* in pmc_kit.prism, every import at the top of its module;
* the product speaks of itself only: no workflow words in the code, the docs, the
  benchmarks, README.md and CHANGELOG.md.

"""

from __future__ import annotations

import ast
import re
from collections import defaultdict
from pathlib import Path

import networkx as nx

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "pmc_kit"

MAX_LINES = 600
PARSERS = {"prism/parse.py", "ltl/parse.py", "automata/hoa/read.py"}

#: where the product speaks: folders (every text file in them) and files, from the root
PRODUCT_TEXT = ["pmc_kit", "docs", "bench", "CHANGELOG.md", "README.md"]
TEXT_SUFFIXES = {".py", ".md", ".rst", ".txt", ".toml", ".lark", ".cfg", ".ini", ".json",
                 ".csv", ".prism", ".props", ".sh", ".yaml", ".yml", ".html", ".css", ".js"}
WORKFLOW_WORDS = re.compile(r"\bissue\s*#?\s*\d+|\bsession\b|\bhelper\b|TODO\(issue",
                            re.IGNORECASE)


# ------------------------------------------------------------------ reading the code
def _modules() -> dict[str, ast.Module]:
    """``{dotted name below pmc_kit: tree}``; a package is named by its folder."""
    out = {}
    for p in sorted(PKG.rglob("*.py")):
        parts = list(p.relative_to(PKG).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = ast.parse(p.read_text(encoding="utf-8"), filename=str(p))
    return out


MODULES = _modules()
PACKAGES = {name for name in MODULES
            if (PKG / name.replace(".", "/") / "__init__.py").exists()}  # "" is pmc_kit


def _rel(name: str) -> str:
    """The file of a module, relative to pmc_kit/."""
    path = name.replace(".", "/")
    return _join(path, "__init__.py").replace(".__init__", "/__init__") if name in PACKAGES \
        else f"{path}.py"


def _join(*parts: str) -> str:
    return ".".join(p for p in parts if p)


def _imports(name: str, tree: ast.Module, modules=MODULES, packages=PACKAGES):
    """``(module, imported names, node)`` of every import of a pmc_kit module, anywhere
    in the module (functions included); ``module`` is dotted below pmc_kit."""
    pkg = name if name in packages else name.rpartition(".")[0]
    here = pkg.split(".") if pkg else []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name == "pmc_kit" or a.name.startswith("pmc_kit."):
                    yield a.name.removeprefix("pmc_kit").lstrip("."), [], node
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = ".".join(here[:len(here) - node.level + 1])
                target = _join(base, node.module or "")
            elif node.module == "pmc_kit" or (node.module or "").startswith("pmc_kit."):
                target = node.module.removeprefix("pmc_kit").lstrip(".")
            else:
                continue
            names = [a.name for a in node.names]
            # from . import x / from pmc_kit.checker import reach: the modules x, reach
            subs = [n for n in names if _join(target, n) in modules]
            for n in subs:
                yield _join(target, n), [], node
            if len(subs) < len(names) or not names:
                yield target, [n for n in names if n not in subs], node


# ------------------------------------------------------------------ the rules
def _cycles(modules=MODULES, packages=PACKAGES) -> set[str]:
    """One cycle per strongly connected component of each package's import graph: its
    nodes are the package's modules and sub-packages (a module of a sub-package counts
    as the sub-package)."""
    graphs: dict[str, nx.DiGraph] = defaultdict(nx.DiGraph)
    for name, tree in modules.items():
        for target, _, _ in _imports(name, tree, modules, packages):
            for pkg in packages - {name}:  # a package's own __init__ is left out
                prefix = pkg + "." if pkg else ""
                if name.startswith(prefix) and target.startswith(prefix):
                    a = name[len(prefix):].split(".")[0]
                    b = target[len(prefix):].split(".")[0]
                    if a != b:
                        graphs[pkg].add_edge(a, b)
    out = set()
    for pkg, g in graphs.items():
        for comp in nx.strongly_connected_components(g):
            if len(comp) > 1:
                cycle = [u for u, _ in nx.find_cycle(g.subgraph(comp))]
                out.add(f"cycle: pmc_kit{'.' + pkg if pkg else ''}: "
                        + " -> ".join(cycle + cycle[:1]))
    return out


def _private_imports() -> set[str]:
    out = set()
    for name, tree in MODULES.items():
        for target, names, _ in _imports(name, tree):
            for n in names:
                private = n.startswith("_") and not (n.startswith("__") and n.endswith("__"))
                if private and target != name:
                    out.add(f"private: {_rel(name)} imports {target}.{n}")
    return out


def _big_modules() -> set[str]:
    out = set()
    for name in MODULES:
        rel = _rel(name)
        lines = len((PKG / rel).read_text(encoding="utf-8").splitlines())
        if lines >= MAX_LINES and rel not in PARSERS:
            out.add(f"size: {rel}")
    return out


def _product_files():
    for entry in PRODUCT_TEXT:
        p = ROOT / entry
        if p.is_file():
            yield p
        elif p.is_dir():
            for f in sorted(p.rglob("*")):
                if f.is_file() and f.suffix in TEXT_SUFFIXES and "__pycache__" not in f.parts:
                    yield f


def _workflow_words() -> set[str]:
    out = set()
    for f in _product_files():
        for i, line in enumerate(f.read_text(encoding="utf-8", errors="replace").splitlines(), 1):
            for m in WORKFLOW_WORDS.finditer(line):
                out.add(f"words: {f.relative_to(ROOT).as_posix()}:{i}: {m.group(0)!r}")
    return out


def _check(found: set[str], kind: str) -> None:
    assert not found, f"{kind}:\n" + "\n".join(sorted(found))


def test_no_import_cycle_inside_a_package():
    _check(_cycles(), "cycle")


def test_no_private_names_of_other_modules():
    _check(_private_imports(), "private")


def test_modules_stay_small():
    assert PARSERS <= {_rel(n) for n in MODULES}, "a listed parser does not exist"
    _check(_big_modules(), "size")


def test_prism_imports_at_the_top():
    bad = []
    for name, tree in MODULES.items():
        if name != "prism" and not name.startswith("prism."):
            continue
        top = set(map(id, tree.body))
        for node in ast.walk(tree):
            if isinstance(node, (ast.Import, ast.ImportFrom)) and id(node) not in top:
                bad.append(f"{_rel(name)}:{node.lineno}: import inside a function or block")
    assert not bad, "\n".join(bad)


def test_no_workflow_words_in_the_product():
    _check(_workflow_words(), "words")


def test_the_rules_see_what_they_look_for():
    """The readers find the breaches they are meant to find."""
    tree = ast.parse("from .graph import _mask, __all__\nfrom . import reach\n"
                     "def f():\n    from ..errors import ModelError\n")
    got = {(t, tuple(n)) for t, n, _ in _imports("checker.mec", tree)}
    assert got == {("checker.graph", ("_mask", "__all__")), ("checker.reach", ()),
                   ("errors", ("ModelError",))}
    fake = {"": "", "a": "from .x import f\n", "a.x": "def g():\n    from . import y\n",
            "a.y": "from pmc_kit.a.x import h\n", "a.z": "from . import x\n",
            "b": "", "b.u": "from ..a import z\n", "b.v": "from . import u\n"}
    trees = {k: ast.parse(v) for k, v in fake.items()}
    assert _cycles(trees, {"", "a", "b"}) == {"cycle: pmc_kit.a: x -> y -> x"} or \
        _cycles(trees, {"", "a", "b"}) == {"cycle: pmc_kit.a: y -> x -> y"}
    assert WORKFLOW_WORDS.search("see Issue #12") and WORKFLOW_WORDS.search("a Helper")
    assert not WORKFLOW_WORDS.search("array helpers, the issues it warns about")
