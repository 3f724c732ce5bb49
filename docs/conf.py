"""Sphinx configuration (RTD theme, MyST Markdown, autodoc), as in the SB3 family."""

from __future__ import annotations

import sb3_latent_bonus

project = "sb3-latent-bonus"
author = "sb3-latent-bonus developers"
copyright = "2026, sb3-latent-bonus developers"
release = sb3_latent_bonus.__version__
version = release

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
myst_enable_extensions = ["dollarmath", "colon_fence"]
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_default_options = {"members": True, "show-inheritance": True}
exclude_patterns = ["_build", "results"]  # results/: raw benchmark outputs, shown from the pages
html_static_path = ["_static"]
html_theme = "sphinx_rtd_theme"
html_title = f"sb3-latent-bonus {release}"
