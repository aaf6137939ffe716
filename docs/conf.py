"""Sphinx configuration of the sb3-hmfp documentation (MyST markdown + autodoc, as SB3 and sb3-contrib)."""

import os
import sys

sys.path.insert(0, os.path.abspath(".."))

project = "sb3-hmfp"
author = "sb3-hmfp developers"
copyright = "2026, sb3-hmfp developers"
extensions = ["myst_parser", "sphinx.ext.autodoc", "sphinx.ext.napoleon", "sphinx.ext.viewcode"]
myst_enable_extensions = ["dollarmath"]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build"]
html_theme = "sphinx_rtd_theme"
autodoc_member_order = "bysource"
autodoc_typehints = "none"  # types are in the signature; SB3's own type aliases do not resolve as references
suppress_warnings = ["myst.header"]
