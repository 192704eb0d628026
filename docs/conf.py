"""Sphinx configuration of the dpcopt site (``make docs`` -> docs/_build/html)."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
REPO = DOCS.parent
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(DOCS / "_ext"))

import dpcopt  # noqa: E402

project = "dpcopt"
author = "the dpcopt developers"
copyright = "2026, the dpcopt developers"
release = version = dpcopt.__version__

extensions = [
    "myst_nb",  # Markdown pages (MyST) and notebooks rendered with their stored outputs
    "numpydoc",  # the API reference from numpydoc docstrings
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "dpcopt_docs",  # {dpcopt-run}: CLI examples executed at build time
]

# The notebooks live in notebooks/ at the top of the repository; the site shows
# copies taken at build time (with the outputs committed in them, not re-run).
_TOUR = DOCS / "tour"
_TOUR.mkdir(exist_ok=True)
for nb in sorted((REPO / "notebooks").glob("*.ipynb")):
    shutil.copyfile(nb, _TOUR / nb.name)

# autosummary writes api/generated/ anew on every build; pages of names the API no
# longer lists would otherwise linger and fail the build ("not in any toctree").
shutil.rmtree(DOCS / "api" / "generated", ignore_errors=True)

nb_execution_mode = "off"
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
myst_heading_anchors = 3
source_suffix = {".md": "myst-nb", ".ipynb": "myst-nb"}
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store", "**.ipynb_checkpoints", "_ext"]

autosummary_generate = True
autodoc_default_options = {"members": True, "show-inheritance": False}
autodoc_typehints = "none"  # numpydoc's Parameters sections carry the types
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_validation_checks = set()  # checked by tests/test_docstrings.py instead

html_theme = "pydata_sphinx_theme"
html_title = f"dpcopt {release}"
html_static_path = ["_static"]
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
}
suppress_warnings = ["myst.header"]
