"""Sphinx configuration of the biped_slip documentation (build: sphinx-build -W -b html docs docs/_build/html)."""
from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from biped_slip import __version__  # noqa: E402

project = "biped_slip"
author = "the biped_slip developers"
copyright = "2026, the biped_slip developers"
release = version = __version__

extensions = ["myst_nb", "sphinx.ext.autodoc", "sphinx.ext.napoleon", "sphinx.ext.viewcode", "sphinxarg.ext"]
html_theme = "furo"
html_title = f"biped_slip {__version__}"
exclude_patterns = ["_build", "**.ipynb_checkpoints", "results/*.md"]
myst_enable_extensions = ["dollarmath"]
myst_heading_anchors = 3
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_default_options = {"members": True, "undoc-members": False, "show-inheritance": False}
napoleon_numpy_docstring = True
napoleon_google_docstring = False
napoleon_use_ivar = True  # dataclass attributes as fields of their class, not a second description
suppress_warnings = ["myst.header", "myst.xref_missing", "ref.python"]

# the notebooks: copied from notebooks/ and executed at build (shrunk when BIPED_SLIP_TEST is set)
NOTEBOOKS = HERE / "notebooks"
NOTEBOOKS.mkdir(exist_ok=True)
for nb in sorted((HERE.parent / "notebooks").glob("*.ipynb")):
    shutil.copy(nb, NOTEBOOKS / nb.name)
nb_execution_mode = os.environ.get("BIPED_SLIP_NB_EXECUTION", "force")  # "off": a quick look at the text
nb_execution_timeout = 600
nb_execution_raise_on_error = True
os.environ.setdefault("MPLBACKEND", "Agg")
