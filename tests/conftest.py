"""The markers of the optional extras, for the whole test suite.

* ``@pytest.mark.storm``: the test runs Storm (stormpy, always in a subprocess through
  ``tests/_storm.py``, or through ``pmckit check --storm``); skipped when stormpy is
  not installed (the ``storm`` extra).
* ``@pytest.mark.rl``: the test needs the ``rl`` extra (torch, gymnasium, matplotlib);
  skipped when one of them is missing.  Tabular learning needs none of them, so its
  tests carry no marker and run everywhere.

Each marker skips with one reason, which names the extra to install.  ``-m "not storm"``
deselects the Storm tests (the slowest ones) on a machine that has stormpy.
"""

from __future__ import annotations

import importlib.util

import pytest

#: marker -> (the modules it needs, the skip reason)
EXTRAS = {
    "storm": (("stormpy",), "needs stormpy: pip install 'pmc_kit[storm]'"),
    "rl": (("torch", "gymnasium", "matplotlib"),
           "needs the rl extra (torch, gymnasium, matplotlib): pip install 'pmc_kit[rl]'"),
}


def _installed(module: str) -> bool:
    return importlib.util.find_spec(module) is not None


def pytest_configure(config):
    config.addinivalue_line("markers", "storm: runs Storm (stormpy) in a subprocess; skipped "
                                       "when stormpy is not installed")
    config.addinivalue_line("markers", "rl: needs torch, gymnasium and matplotlib (the rl "
                                       "extra); skipped when one is missing")
    config.addinivalue_line("markers", "slow: a long-running test (the documentation build)")


def pytest_collection_modifyitems(config, items):
    for marker, (modules, reason) in EXTRAS.items():
        if all(_installed(m) for m in modules):
            continue
        skip = pytest.mark.skip(reason=reason)
        for item in items:
            if item.get_closest_marker(marker) is not None:
                item.add_marker(skip)
