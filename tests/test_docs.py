"""The documentation: the API reference covers every exported name, and the site
builds with warnings as errors and every tutorial notebook executed."""

import importlib
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
PACKAGES = ["ltl", "automata", "explicit", "prism", "checker", "planning", "rl"]


def _listed(page: Path) -> set[str]:
    """Names in the autosummary blocks of an API page."""
    return set(re.findall(r"^   ~?([A-Za-z_][\w.]*)\s*$", page.read_text(encoding="utf-8"), re.M))


@pytest.mark.parametrize("package", PACKAGES)
def test_api_reference_lists_every_exported_name(package):
    mod = importlib.import_module(f"pmc_kit.{package}")
    missing = sorted(set(mod.__all__) - _listed(DOCS / "api" / f"{package}.rst"))
    assert not missing, f"docs/api/{package}.rst lacks {missing}"


def test_api_reference_lists_the_facade():
    import pmc_kit
    listed = {name.rsplit(".", 1)[-1] for name in _listed(DOCS / "api" / "index.rst")}
    assert set(pmc_kit.__all__) - {"errors"} <= listed


def test_every_page_is_in_a_toctree():
    pages = {p.relative_to(DOCS).with_suffix("").as_posix()
             for p in DOCS.rglob("*") if p.suffix in (".md", ".rst")
             and not {"_build", "_templates", "generated"} & set(p.parts)}
    text = "\n".join(p.read_text(encoding="utf-8") for p in DOCS.rglob("index.*")
                     if p.suffix in (".md", ".rst"))
    entries = set(re.findall(r"^\s*([a-z_]+(?:/[a-z_]+)?)\s*$", text, re.M))
    for index in DOCS.rglob("index.*"):
        base = index.parent.relative_to(DOCS).as_posix()
        entries |= {f"{base}/{e}" for e in entries if base != "."}
    orphans = sorted(p for p in pages - {"index"} if p not in entries)
    assert not orphans, f"pages outside every toctree: {orphans}"


def test_the_home_page_example_runs(capsys, monkeypatch):
    """The Python blocks of the home page, run in order from the repository root, as a
    newcomer would paste them: the product, a pair and back, Pmax, its scheduler and a
    hand-made policy verified against it."""
    blocks = re.findall(r"^```python\n(.*?)^```", (DOCS / "index.md").read_text(encoding="utf-8"),
                        re.M | re.S)
    assert len(blocks) >= 2 and sum(b.count("\n") for b in blocks) < 20
    monkeypatch.chdir(ROOT)
    scope: dict = {}
    for block in blocks:
        exec(compile(block, "docs/index.md", "exec"), scope)
    product, p, s, q = scope["product"], scope["p"], scope["s"], scope["q"]
    assert product.state(p) == (s, q) and product.index(s, q) == p
    assert scope["verified"].optimum == pytest.approx(scope["result"].value)
    assert 0.0 <= scope["verified"].value <= scope["verified"].optimum + 1e-9
    out = capsys.readouterr().out
    assert out.startswith("1.0 exact\nProduct(mdp, 298 states")


@pytest.mark.slow
def test_docs_build_without_warnings(tmp_path):
    pytest.importorskip("sphinx")  # the docs extra; every other dependency must be there
    r = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html",
                        str(DOCS), str(tmp_path / "html")],
                       cwd=ROOT, capture_output=True, text=True, timeout=900)
    warnings = "\n".join(line for line in r.stderr.splitlines() if "IPKernelApp" not in line)
    assert r.returncode == 0, warnings
    for page in ["index", "api/index", "api/generated/pmc_kit.check",
                 "tutorials/check_prism", "tutorials/learning"]:
        assert (tmp_path / "html" / f"{page}.html").is_file(), page
    # the notebooks ran: their outputs are in the pages
    html = (tmp_path / "html" / "tutorials" / "check_prism.html").read_text(encoding="utf-8")
    assert "100 states, 500 choices, 2300 transitions" in html
