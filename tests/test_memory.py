"""pmc_kit._memory.keep_freed_memory: applied on Linux/glibc, off with PMC_KIT_MALLOC=default."""

import os
import subprocess
import sys

import pytest

CODE = "from pmc_kit._memory import keep_freed_memory as k; a = k(); print(a, k() == a)"


def _run(env_extra):
    env = dict(os.environ, **env_extra)
    r = subprocess.run([sys.executable, "-c", CODE], capture_output=True, text=True, env=env,
                       timeout=60)
    assert r.returncode == 0, r.stderr
    return r.stdout.split()


def _glibc() -> bool:
    import platform
    return sys.platform.startswith("linux") and platform.libc_ver()[0] == "glibc"


@pytest.mark.skipif(not _glibc(), reason="the tuning applies to glibc's malloc only")
def test_applied_on_glibc_and_idempotent():
    assert _run({"PMC_KIT_MALLOC": ""}) == ["True", "True"]


def test_opt_out():
    assert _run({"PMC_KIT_MALLOC": "default"}) == ["False", "True"]


def test_cli_still_checks_with_and_without_tuning(tmp_path):
    """The CLI (which tunes malloc) gives the same value either way."""
    model = os.path.join(os.path.dirname(__file__), "..", "models", "grid10.prism")
    outs = []
    for value in ("", "default"):
        env = dict(os.environ, PMC_KIT_MALLOC=value)
        r = subprocess.run([sys.executable, "-m", "pmc_kit.cli", "check", model,
                            "!C U (A & (!C U T))", "--json"],
                           capture_output=True, text=True, env=env, timeout=120)
        assert r.returncode == 0, r.stderr
        import json
        outs.append(json.loads(r.stdout)["value"])
    assert outs[0] == outs[1]
