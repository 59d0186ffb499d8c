"""The grammar ships inside the wheel and loads from an installed copy."""

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    out = tmp_path_factory.mktemp("wheel")
    pytest.importorskip("hatchling")
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation",
                        "-q", "-w", str(out), str(ROOT)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    (whl,) = out.glob("pmc_kit-*.whl")
    return whl


def test_wheel_contains_grammars(wheel):
    names = zipfile.ZipFile(wheel).namelist()
    assert "pmc_kit/grammars/ltl.lark" in names
    assert "pmc_kit/cli/__init__.py" in names and "pmc_kit/cli/__main__.py" in names


def test_installed_wheel_parses(wheel, tmp_path):
    site = tmp_path / "site"
    r = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target",
                        str(site), str(wheel)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    code = ("import pmc_kit, pmc_kit._resources as res; from pmc_kit.ltl import parse_ltl;"
            "print(pmc_kit.__file__); print(parse_ltl('◇(A ∧ ◇T)'))")
    env = dict(os.environ, PYTHONPATH=str(site))
    r = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True,
                       text=True)
    assert r.returncode == 0, r.stderr
    where, printed = r.stdout.splitlines()
    assert where.startswith(str(site))          # the installed copy, not the source tree
    assert not (site / "grammars").exists()     # so the grammar came from inside the package
    assert printed == "F(A & F T)"
