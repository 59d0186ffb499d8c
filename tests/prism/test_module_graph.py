"""The modules of pmc_kit.prism form a DAG: no import cycle, every import at the top of
its module, no private name taken from another module, and modules under 600 lines
(the parser aside)."""

import ast
from pathlib import Path

PRISM = Path(__file__).resolve().parents[2] / "pmc_kit" / "prism"


def _trees():
    return {p.stem: ast.parse(p.read_text(encoding="utf-8")) for p in sorted(PRISM.glob("*.py"))}


def _sibling_imports(tree):
    """(module, names, node) of every import of a sibling module (``from .x import ...``)."""
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level == 1:
            if node.module is None:  # from . import x
                for a in node.names:
                    yield a.name, [], node
            else:
                yield node.module, [a.name for a in node.names], node


def test_no_import_cycle():
    trees = _trees()
    graph = {m: {dep for dep, _, _ in _sibling_imports(t) if dep in trees} for m, t in trees.items()}
    graph.pop("__init__")
    state = {}

    def visit(m, path):
        state[m] = 1
        for d in sorted(graph.get(m, ())):
            assert state.get(d) != 1, "import cycle: " + " -> ".join(path + [d])
            if d not in state:
                visit(d, path + [d])
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m, [m])


def test_imports_at_the_top_and_no_private_names():
    bad = []
    for m, tree in _trees().items():
        top = set(map(id, tree.body))
        for node in ast.walk(tree):
            if isinstance(node, (ast.Import, ast.ImportFrom)) and id(node) not in top:
                bad.append(f"{m}.py:{node.lineno}: import inside a function or block")
        for dep, names, node in _sibling_imports(tree):
            bad += [f"{m}.py:{node.lineno}: imports {dep}.{n}" for n in names if n.startswith("_")]
    assert not bad, "\n".join(bad)


def test_modules_stay_small():
    sizes = {p.name: len(p.read_text(encoding="utf-8").splitlines()) for p in PRISM.glob("*.py")}
    assert {name: n for name, n in sizes.items() if n >= 600 and name != "parse.py"} == {}
