"""Sphinx configuration of the pmc_kit documentation.

Build with ``sphinx-build -W -b html docs docs/_build/html`` from the repository root
(needs the ``docs`` extra).  The tutorials are MyST notebooks, executed at every build.
"""

import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
# the tutorials read models/ relative to the repository root (see _setup.py)
os.environ.setdefault("PMC_KIT_REPO", str(ROOT))

import pmc_kit  # noqa: E402

project = "pmc_kit"
author = "pmc_kit developers"
copyright = "pmc_kit developers"
version = release = pmc_kit.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "myst_nb",
]

source_suffix = {".rst": "restructuredtext", ".md": "myst-nb"}
exclude_patterns = ["_build", "_templates", "**/.ipynb_checkpoints", "jupyter_execute"]
root_doc = "index"
templates_path = ["_templates"]

# -- API reference -------------------------------------------------------------------
autosummary_generate = True
autosummary_imported_members = True
autodoc_default_options = {"member-order": "bysource"}
autodoc_typehints = "none"  # numpydoc's Parameters sections carry the types
autodoc_inherit_docstrings = False  # e.g. gymnasium's docstrings are not numpydoc
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
numpydoc_validation_checks = set()

# -- tutorials (MyST notebooks) ------------------------------------------------------
myst_enable_extensions = ["colon_fence", "dollarmath"]
nb_execution_mode = "force"
nb_execution_timeout = 300
nb_execution_raise_on_error = True
nb_execution_show_tb = True
nb_merge_streams = True

# -- HTML ------------------------------------------------------------------------------
html_theme = "pydata_sphinx_theme"
html_title = f"pmc_kit {release}"
html_static_path = []
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "secondary_sidebar_items": ["page-toc"],
    "footer_start": ["copyright"],
    "footer_end": [],
}
html_sidebars = {"index": []}
html_show_sourcelink = False


# -- Signatures ------------------------------------------------------------------------
#: classes made only through constructor functions: no signature of their own
NO_SIGNATURE = {"pmc_kit.ltl.Formula", "pmc_kit.ltl.formula.Formula"}


def _no_signature(app, what, name, obj, options, signature, return_annotation):
    if what == "class" and name in NO_SIGNATURE:
        return "", None
    return None


def setup(app):
    app.connect("autodoc-process-signature", _no_signature)
