"""Sphinx configuration of the API reference (docs/api): built from the package's docstrings.

    .venv/bin/sphinx-build -W -b html docs/api build/docs

``-W`` makes every warning an error, so a docstring that is not valid reStructuredText, or a reference
that resolves to two objects, fails the build (tests/harness/test_api_docs.py builds it so).
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # ledloc_sphinx, the plugin and CLI directives

project = "ledloc"
extensions = ["sphinx.ext.autodoc", "sphinx.ext.napoleon", "ledloc_sphinx"]
# The docstrings are reStructuredText with a few Google-style sections; the source order reads best.
autodoc_member_order = "bysource"
autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_typehints = "signature"
# `x` in a docstring is a name in the code, shown as literal text (the docstrings' own convention).
default_role = "code"
smartquotes = False  # "--port" stays two hyphens, as typed
html_theme = "alabaster"  # Sphinx's own: nothing fetched at build or view time
html_theme_options = {"nosidebar": False}
exclude_patterns = ["_build"]
# Names a module imports only for type checking (a signature autodoc cannot evaluate otherwise, so
# its other names would stay unqualified and could resolve to two objects).
autodoc_type_aliases = {"FaultPlan": "ledloc.faults.plan.FaultPlan"}
