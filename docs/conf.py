"""Sphinx configuration of the beaconpursuit documentation.

Build (warnings are errors)::

    sphinx-build -W --keep-going -b html docs docs/_build/html

The user guide is the Markdown pages of docs/ (MyST), the API reference is docs/api/ (autodoc
over the public modules, numpydoc docstrings), and the gallery is built by sphinx-gallery from
examples/plot_*.py, with the image scraper of docs/_gallery_scraper.py (the library never
draws through pyplot, so the figures are collected from the examples' variables).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT / "src"))
os.environ.setdefault("MPLBACKEND", "Agg")

import beaconpursuit  # noqa: E402

project = "beaconpursuit"
author = "beaconpursuit developers"
copyright = "beaconpursuit developers"
release = beaconpursuit.__version__
version = release

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "numpydoc",
    "sphinx_gallery.gen_gallery",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store", "gallery/*.ipynb", "gallery/*.py"]
templates_path: list[str] = []

# -- MyST (the Markdown pages) ---------------------------------------------------------------
myst_enable_extensions = ["dollarmath", "colon_fence"]
# The pages link to each other's sections (errata.md#pure-shape-manifolds): make the anchors.
myst_heading_anchors = 3

# -- autodoc / numpydoc ----------------------------------------------------------------------
autodoc_default_options = {"members": True, "member-order": "bysource"}
autodoc_typehints = "none"  # the numpydoc sections give the types, with their shapes
autodoc_mock_imports: list[str] = []
autosummary_generate = False  # the API pages are written by hand: nothing generated in docs/
# The summary of a module is its docstring's first sentence, cut at the first ". ": the paper's
# "Sec. 3" would end it there ("The beacon-referenced CB pursuit law (Sec."). autosummary
# reads this tuple of abbreviations at each cut.
import sphinx.ext.autosummary as _autosummary  # noqa: E402

_autosummary.WELL_KNOWN_ABBREVIATIONS = (*_autosummary.WELL_KNOWN_ABBREVIATIONS, "Sec.", "Secs.")
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

# -- HTML --------------------------------------------------------------------------------------
html_theme = "pydata_sphinx_theme"
html_title = f"beaconpursuit {release}"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "secondary_sidebar_items": ["page-toc"],
    # One row at 1280 px: the top bar names the pages by the short titles of index.md's
    # toctree, the first five of them, and a "More" menu holds the rest (docs/check_nav.py
    # checks it in a browser).
    "header_links_before_dropdown": 5,
}
# The user-guide pages have no sub-pages, so the left sidebar would hold only its heading:
# drop it there (the API reference and the gallery keep their section navigation). Exact page
# names, not a pattern: Sphinx warns when a page matches two patterns.
html_sidebars = {page.stem: [] for page in HERE.glob("*.md")}
html_static_path = ["_static"]
html_css_files = ["custom.css"]
html_show_sourcelink = False

# -- sphinx-gallery ----------------------------------------------------------------------------
# The scraper for figures made without pyplot lives in docs/_gallery_scraper.py (sphinx-gallery
# imports it by name, so this configuration stays picklable).
sys.path.insert(0, str(HERE))

sphinx_gallery_conf = {
    "examples_dirs": str(ROOT / "examples"),
    "gallery_dirs": "gallery",
    "filename_pattern": r"/plot_",
    "ignore_pattern": r"^(?!.*plot_)",
    "image_scrapers": ("_gallery_scraper",),
    "abort_on_example_error": True,
    "download_all_examples": False,
    "remove_config_comments": True,
    "within_subsection_order": "FileNameSortKey",
    "reset_modules": (),
    "show_memory": False,
    "min_reported_time": 10**6,
    "write_computation_times": False,
}
