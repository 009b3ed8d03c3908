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

Notebooks are rendered from their stored (stripped) form; set
``SEA_DOCS_EXECUTE=1`` to execute them during the build (in the reduced
``SEA_DESIGN_SMALL=1`` mode, a few minutes) so the pages show their figures.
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
nb_execution_mode = "force" if os.environ.get("SEA_DOCS_EXECUTE") == "1" else "off"
nb_execution_timeout = 300
nb_execution_raise_on_error = True
if nb_execution_mode != "off":
    os.environ.setdefault("SEA_DESIGN_SMALL", "1")
    os.environ.setdefault("MPLBACKEND", "Agg")

# -- HTML --------------------------------------------------------------------
html_theme = "furo"
html_title = f"sea-design {release}"
html_static_path: list[str] = []
