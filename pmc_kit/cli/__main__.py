"""``python -m pmc_kit.cli``: the ``pmckit`` command."""

from . import main

main()
