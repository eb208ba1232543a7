"""Sphinx configuration of the forcechains documentation site (``make docs``).

Builds offline: no intersphinx, no remote images. The API pages are made by
autosummary from the docstrings (``docs/api/generated/``, git-ignored), the
CLI reference by sphinx-argparse from `forcechains.cli.build_parser`, the
tutorials by sphinx-gallery from ``docs/tutorials/`` (executed at build time:
an example that raises fails the build).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# This checkout first, before any installed (or editable) copy of the package.
sys.path.insert(0, str(ROOT))
sys.path.insert(1, str(ROOT / "docs" / "_ext"))  # cli_reference: the CLI page's parser
os.environ.setdefault("MPLBACKEND", "Agg")

# -- Project -----------------------------------------------------------------
project = "forcechains"
author = "The forcechains developers"
copyright = "2026, the forcechains developers (MIT licence)"
try:
    import tomllib

    release = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
except (OSError, KeyError):  # pragma: no cover
    release = "0.1.0"
version = release

# -- Extensions --------------------------------------------------------------
extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "sphinxarg.ext",
    "sphinx_gallery.gen_gallery",
    "sphinx_copybutton",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
templates_path = ["_templates"]

# What is not a page of the site (keep this list short and commented).
exclude_patterns = [
    "_build",
    "build",
    "_ext",                        # conf.py's helpers (cli_reference)
    "Thumbs.db",
    ".DS_Store",
    "tutorials/README.txt",        # sphinx-gallery's source: the pages are auto_tutorials/
    "auto_tutorials/*.ipynb",      # sphinx-gallery's downloads, not pages
    "auto_tutorials/*.py",
    "auto_tutorials/*.zip",
    "**/*.py",                     # scripts kept beside the results (paper-factors, ...)
    # The result folders' own tables (report.md, factors.md, study.md, ...) are pages: each
    # folder's README lists them in its toctree.
]

# -- MyST --------------------------------------------------------------------
myst_enable_extensions = ["colon_fence", "dollarmath", "deflist"]
myst_heading_anchors = 3
myst_ref_domains = ["std", "py"]   # where a bare [text](target) link is looked up (not sphinx-argparse's domain)

# -- autodoc, autosummary, numpydoc ------------------------------------------
autosummary_generate = True
autosummary_imported_members = True
autodoc_typehints = "none"          # the numpydoc sections give types, shapes and units
autodoc_member_order = "bysource"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_validation_checks: set[str] = set()
numpydoc_xref_param_type = False
default_role = "py:obj"             # `name` in a docstring: a link where Sphinx knows the name, else code

# -- sphinx-gallery (the tutorials, helper C's scripts) ----------------------
sphinx_gallery_conf = {
    "examples_dirs": "tutorials",
    "gallery_dirs": "auto_tutorials",
    "filename_pattern": r"/plot_",
    "abort_on_example_error": True,
    "within_subsection_order": "FileNameSortKey",
    "download_all_examples": False,
    "backreferences_dir": None,
    "remove_config_comments": True,
    "show_memory": False,
    "matplotlib_animations": False,
}

# -- HTML --------------------------------------------------------------------
# Quotes and ellipses only: "--option" stays two hyphens (the CLI page, every command line in the text).
smartquotes_action = "qe"

html_theme = "furo"
html_title = f"forcechains {release}"
html_static_path = ["_static"]
html_css_files = ["custom.css"]
html_show_sourcelink = False
html_theme_options = {"navigation_with_keys": True}

# Offline checks of the site's own links (make docs-linkcheck): every external link is skipped.
linkcheck_ignore = [r"https?://.*"]

suppress_warnings = [
    "myst.header",   # result READMEs written before the site may start below level 1
]


# -- One canonical page per class ---------------------------------------------
# `forcechains` re-exports the classes of `analysis` (forcechains.Snapshot is
# analysis.Snapshot). autodoc marks each documented alias ``:canonical:
# analysis.snapshot.Snapshot``, and two pages claiming one canonical name is
# a duplicate-object warning; the re-exports of `forcechains` therefore claim
# none (the `analysis` pages keep it).
def _no_canonical_for_reexports() -> None:
    try:
        from sphinx.ext.autodoc._property_types import _ClassDefProperties
    except ImportError:  # Sphinx < 9: the class-based documenters
        from sphinx.ext.autodoc import ClassDocumenter

        original_method = ClassDocumenter.get_canonical_fullname

        def get_canonical_fullname(self):
            return None if self.modname == "forcechains" else original_method(self)

        ClassDocumenter.get_canonical_fullname = get_canonical_fullname
        return
    original = _ClassDefProperties.canonical_full_name

    def canonical_full_name(self):
        return None if self.module_name == "forcechains" else original.fget(self)

    _ClassDefProperties.canonical_full_name = property(canonical_full_name)


_no_canonical_for_reexports()
