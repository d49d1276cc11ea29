"""Sphinx configuration of the vfc_pin documentation.

Build (offline, warnings as errors): ``python -m sphinx -W --keep-going -b html docs docs/_build/html``.
"""

import os
import sys
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # document this checkout, not whatever vfc_pin is installed

import sphinx_autodoc_typehints  # noqa: E402

import vfc_pin  # noqa: E402

# sphinx-autodoc-typehints 3.6 calls an API that Sphinx 9 deprecates (a Python warning per docstring, not a
# Sphinx warning): keep the build log readable.
warnings.filterwarnings("ignore", message=".*set_application.*", module="sphinx_autodoc_typehints")

# The notebooks run while the docs build; matplotlib must not open windows, and the replays stay embedded.
os.environ.setdefault("MPLBACKEND", "Agg")

project = "vfc_pin"
author = "the vfc_pin developers"
copyright = "the vfc_pin developers"
release = vfc_pin.__version__
version = ".".join(release.split(".")[:2])

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",  # before sphinx_autodoc_typehints, which reads what napoleon produced
    "sphinx_autodoc_typehints",
    "sphinx.ext.viewcode",
    "myst_nb",  # Markdown pages (it loads myst-parser) and the notebooks
]

# Pages: Markdown (MyST) and reST; notebooks: the jupytext percent sources in notebooks/ (docs/notebooks is a
# symbolic link to it), read by jupytext. Every other .py under docs/ is not a page.
source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".py": "myst-nb"}
nb_custom_formats = {".py": ["jupytext.reads", {"fmt": "py:percent"}]}
exclude_patterns = [
    "_build",
    "conf.py",
    "_generate.py",  # the script that writes the generated blocks, not a page
    "notebooks/.gitignore",
    "notebooks/*.ipynb",
    "notebooks/replay_*",
]

# Notebook execution: see docs/developer-notes.md ("The notebooks in the docs").
nb_execution_mode = os.environ.get("VFC_DOCS_EXECUTE", "force")
nb_execution_timeout = 300  # [s] per cell
nb_execution_raise_on_error = True  # a failing cell (an assert of a conclusion included) fails the build
nb_execution_show_tb = True
nb_merge_streams = True

myst_enable_extensions = ["colon_fence", "deflist"]
myst_heading_anchors = 3

# API reference.
autodoc_default_options = {"members": True, "show-inheritance": True, "member-order": "bysource"}
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autoclass_content = "class"
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_rtype = False
napoleon_use_ivar = True  # "Attributes:" as fields: properties documented as members are not listed twice
typehints_use_rtype = False
typehints_document_rtype = True
always_document_param_types = False

# Offline: no intersphinx, no MathJax (pages write maths in Unicode, as the docstrings do).
html_theme = "furo"
html_title = f"vfc_pin {release}"
html_static_path: list[str] = []
html_theme_options = {"navigation_with_keys": True}
html_show_sourcelink = False


def _escape_bars(app, what, name, obj, options, lines):
    """Escape ``|`` in docstrings: they write maths in Unicode, where |x| is a norm, not a reST substitution.

    Text inside double backquotes (inline literals) is left alone.
    """
    for i, line in enumerate(lines):
        parts = line.split("``")
        parts[::2] = [p.replace("|", "\\|") for p in parts[::2]]
        lines[i] = "``".join(parts)


def _guarded_imports(app, obj, bound_method):
    """Run the ``if TYPE_CHECKING:`` imports of ``obj``'s module before Sphinx reads its signature.

    sphinx-autodoc-typehints runs them too, but only once it reaches the object, after Sphinx has read the
    signature: the first documented function of a module whose annotations name a guarded import (``sweep``
    and its ``pd.DataFrame``) would keep the annotation as a string.
    """
    resolve = getattr(sphinx_autodoc_typehints, "_resolve_type_guarded_imports", None)
    if resolve is not None:
        resolve(app.config.autodoc_mock_imports, obj)


def setup(app):
    """Connect the docstring filter (before napoleon and the type hints, so both see the escaped text)."""
    app.connect("autodoc-process-docstring", _escape_bars, priority=400)
    app.connect("autodoc-before-process-signature", _guarded_imports)
