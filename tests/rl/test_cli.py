"""pmckit learn / experiment smoke runs through the command line."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
TASK = "!C U (A & (!C U T))"


@pytest.mark.parametrize("method", [pytest.param("diql", marks=pytest.mark.rl),
                                    pytest.param("dqn", marks=pytest.mark.rl),
                                    "qlearning", "model-based"])
def test_learn_then_verify(tmp_path, method):
    pol = tmp_path / "policy.json"
    r = subprocess.run([sys.executable, "-m", "pmc_kit.cli", "learn", "models/grid10.prism", TASK,
                        "--method", method, "--steps", "300", "--eval-every", "0", "--quiet",
                        "-o", str(pol)], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "P(phi)" in r.stdout
    learned = float(r.stdout.split("P(phi) ")[1].split()[0])
    v = subprocess.run([sys.executable, "-m", "pmc_kit.cli", "verify", "models/grid10.prism", TASK,
                        str(pol), "--json"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert v.returncode == 0, v.stderr
    d = json.loads(v.stdout)
    assert d["value"] == pytest.approx(learned, abs=5e-5)
    assert 0.99 < d["optimum"] < 1


@pytest.mark.rl
def test_experiment_command(tmp_path):
    cfg = tmp_path / "tiny.toml"
    cfg.write_text(f'''name = "tiny"
model = "{ROOT / 'models' / 'grid10.prism'}"
formula = "{TASK}"
methods = ["qlearning", "diql"]
seeds = [0]
steps = 300
eval_every = 150
horizon = 200
''', encoding="utf-8")
    r = subprocess.run([sys.executable, "-m", "pmc_kit.cli", "experiment", str(cfg), "--backend",
                        "serial", "-o", str(tmp_path / "out")], cwd=ROOT, capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    out = tmp_path / "out" / "tiny"
    assert (out / "summary.json").exists()
    assert list(out.glob("*.png"))


def test_learn_bad_label_is_clear():
    r = subprocess.run([sys.executable, "-m", "pmc_kit.cli", "learn", "models/grid10.prism",
                        "F goal", "--steps", "10"], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 2 and "unknown label 'goal'" in r.stderr
    assert "Traceback" not in r.stderr
