"""Sphinx configuration of the sea-design documentation.

Build (warnings are errors)::

    python -m pip install -e ".[docs]"
    python -m sphinx -W -b html docs docs/_build/html

The theory pages are the Markdown files in ``docs/`` (MyST), picked up by the
glob of the "Theory and findings" toctree in ``index.md``; the paper errata
are ``derivations/README.md``, included by ``site/derivations.md``. The API
reference (``site/api.rst``) is generated from ``sea_design.__all__`` and the
notebooks are copied into ``site/notebooks/`` by ``_ext/sea_docs.py``; the
CLI reference is generated from the argparse parsers by ``_ext/sea_cli.py``.

The notebook pages show their figures: ``_ext/sea_docs.py`` executes the
notebooks (concurrently, in their reduced ``SEA_DESIGN_SMALL=1`` mode) into
``site/notebooks/`` and reuses an executed copy until the notebook or the
``sea_design`` sources change; myst-nb renders the copies as they are.
``SEA_DOCS_EXECUTE=0`` renders the stored, stripped notebooks (no figures).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
REPO = DOCS.parent
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(DOCS / "_ext"))

import sea_design  # noqa: E402

project = "sea-design"
author = "the sea-design authors"
copyright = "sea-design authors"
release = sea_design.__version__
version = release

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "numpydoc",
    "myst_nb",
    "sea_docs",
    "sea_cli",
]

source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".ipynb": "myst-nb"}
root_doc = "index"
exclude_patterns = ["_build", "_ext", "**/.ipynb_checkpoints", "Thumbs.db", ".DS_Store"]
templates_path: list[str] = []

# -- autodoc / numpydoc ------------------------------------------------------
autodoc_typehints = "none"  # numpydoc sections carry the types, with units
autodoc_member_order = "bysource"
autodoc_default_options = {"exclude-members": "__init__, __new__"}
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
add_module_names = False
smartquotes = False  # "--wd" in CLI help stays two hyphens

# -- MyST / notebooks --------------------------------------------------------
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
myst_heading_anchors = 3
# sea_docs executes the notebooks before the sources are read (sea_docs_execute,
# SEA_DOCS_EXECUTE=0 to skip); myst-nb renders them with their outputs
nb_execution_mode = "off"
sea_docs_execute = os.environ.get("SEA_DOCS_EXECUTE", "1") != "0"

# -- HTML --------------------------------------------------------------------
html_theme = "furo"
html_title = f"sea-design {release}"
html_static_path: list[str] = []
