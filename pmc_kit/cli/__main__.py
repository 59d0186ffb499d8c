"""``python -m pmc_kit.cli``: the ``pmckit`` command."""

from . import main

if __name__ == "__main__":
    main()
