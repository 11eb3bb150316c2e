"""Sphinx configuration of the drake_quad manual (``make docs``).

Sphinx with MyST: Drake's own manual is Sphinx (its pydrake API pages are
autodoc with the ``pydrake_system`` directive), so the docstrings render the
same way here, and MyST keeps the pages Markdown. The pages under
``_generated`` (API, commands, scenario reference, notebooks) are written
when the build starts (``_ext/generated_pages.py``); the results pages are
generated from the outputs by ``make results``.
"""

import os
import pathlib
import sys

DOCS = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS / "_ext"))
sys.path.insert(0, str(DOCS.parent))  # the package of this checkout

# Notebooks: short runs unless QUICK=0 (make docs QUICK=0); every output in
# one folder of the build; plots shown inline (no MPLBACKEND override).
os.environ["DRAKE_QUAD_QUICK"] = os.environ.get("DRAKE_QUAD_QUICK", "1")
os.environ.setdefault("DRAKE_QUAD_OUT",
                      str(DOCS / "_build" / "notebook_outputs"))
os.environ.pop("MPLBACKEND", None)

import drake_quad  # noqa: E402
import generated_pages  # noqa: E402

generated_pages.write_all(DOCS)

project = "drake_quad"
author = "the drake_quad authors"
copyright = "2026, the drake_quad authors"
version = release = drake_quad.__version__

extensions = [
    "myst_nb",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "pydrake_system",
    "docstring_text",
]
napoleon_numpy_docstring = False
source_suffix = {".rst": "restructuredtext", ".md": "myst-nb",
                 ".ipynb": "myst-nb"}
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store"]
myst_enable_extensions = ["dollarmath", "colon_fence"]
myst_heading_anchors = 3

# DRAKE_QUAD_DOCS_EXECUTE=off builds the pages without running the notebooks.
nb_execution_mode = os.environ.get("DRAKE_QUAD_DOCS_EXECUTE", "force")
nb_execution_timeout = 1800
nb_execution_raise_on_error = True
nb_execution_show_tb = True

autodoc_member_order = "bysource"
autodoc_typehints = "none"
autodoc_default_options = {"undoc-members": False}

html_theme = "furo"
html_title = f"drake_quad {release}"
html_static_path = ["_static"]
