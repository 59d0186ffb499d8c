"""Learning without the ``rl`` extra's heavy packages: tabular Q-learning and the
model-based agent need neither torch nor gymnasium nor matplotlib; DQN, DIQL and the
experiment plots name the extra to install.  One subprocess in which a meta-path
finder makes those packages unimportable."""

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

_CODE = r"""
import json, os, sys
BLOCKED = ('torch', 'gymnasium', 'matplotlib')
class Block:
    def find_spec(self, name, path=None, target=None):
        if name.split('.')[0] in BLOCKED:
            raise ImportError('blocked for this test: ' + name)
sys.meta_path.insert(0, Block())
from click.testing import CliRunner
from pmc_kit.cli import main
grid, cfg, out = sys.argv[1:4]
task = '!C U (A & (!C U T))'
res = {}
for method in ('qlearning', 'model-based', 'dqn', 'diql'):
    pol = os.path.join(out, method + '.json')
    r = CliRunner().invoke(main, ['learn', grid, task, '--method', method, '--steps', '200',
                                  '--eval-every', '0', '-o', pol])
    res[method] = [r.exit_code, r.output, os.path.exists(pol)]
for methods in ('qlearning', 'dqn'):
    r = CliRunner().invoke(main, ['experiment', cfg, '--methods', methods, '--backend', 'serial',
                                  '-o', os.path.join(out, 'exp-' + methods)])
    res['experiment-' + methods] = [r.exit_code, r.output,
                                    os.path.exists(os.path.join(out, 'exp-' + methods))]
res['imported'] = sorted(m for m in BLOCKED if m in sys.modules)
print('RESULT' + json.dumps(res))
"""


def test_tabular_learning_needs_no_torch(tmp_path):
    cfg = tmp_path / "tiny.toml"
    cfg.write_text(f'name = "tiny"\nmodel = "{ROOT / "models" / "grid10.prism"}"\n'
                   'formula = "F T"\nmethods = ["qlearning"]\nsteps = 100\n', encoding="utf-8")
    r = subprocess.run([sys.executable, "-c", _CODE, str(ROOT / "models" / "grid10.prism"),
                        str(cfg), str(tmp_path)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    line = [x for x in r.stdout.splitlines() if x.startswith("RESULT")][0]
    res = json.loads(line[len("RESULT"):])
    for method in ("qlearning", "model-based"):
        code, out, wrote = res[method]
        assert code == 0, out
        assert "P(phi)" in out and wrote
        assert "step " not in out  # no progress lines: stderr is not a terminal
    for method in ("dqn", "diql"):
        code, out, wrote = res[method]
        assert code == 2 and not wrote, out
        assert out == (f"error: learning with --method {method} needs torch: "
                       "pip install 'pmc_kit[rl]'\n")
    code, out, made = res["experiment-qlearning"]  # the plots need matplotlib
    assert code == 2 and not made, out
    assert "needs matplotlib: pip install 'pmc_kit[rl]'" in out
    code, out, made = res["experiment-dqn"]
    assert code == 2 and not made, out
    assert "learning with method 'dqn'" in out and "needs torch: pip install 'pmc_kit[rl]'" in out
    assert res["imported"] == []
