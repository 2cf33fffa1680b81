"""Sphinx configuration of the hvff_gym documentation site (``make docs``).

Sphinx with the furo theme and MyST Markdown, as Gymnasium, Minigrid and HighwayEnv build
theirs; the API reference is generated from the package's Google-style docstrings (autodoc,
autosummary, napoleon). ``make docs`` builds with ``-W --keep-going``: a warning fails it.
"""

from __future__ import annotations

import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
# The worktree's package and baselines first, then the local extensions.
sys.path[:0] = [str(ROOT), str(DOCS / "_ext")]

import hvff_gym  # noqa: E402

project = "hvff_gym"
author = "the hvff_gym maintainers"
copyright = "2026, the hvff_gym maintainers"
release = hvff_gym.__version__
version = release

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.napoleon",
    "sphinx.ext.viewcode",
    "md_docstrings",
    "hvff_registry",
]

source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
root_doc = "index"
# docs/results/*.md and docs/images/gallery/index.md are written by commands and included
# where a page shows them; they are not pages of their own.
exclude_patterns = ["_build", "results", "images"]
templates_path = ["_templates"]

# MyST: ```{directive} fences, $ math off, anchors for every heading down to ###, so that
# [text](page.md#a-heading) links are checked by the build.
myst_enable_extensions = ["colon_fence", "deflist"]
myst_heading_anchors = 3

# autodoc + napoleon: the Google-style sections we write (Args, Returns, Raises,
# Attributes). Type hints are shown in the signature, not repeated in the description.
autosummary_generate = True
autosummary_imported_members = False
# Each object is documented once, in the module that defines it: a package's __all__
# re-exports are not documented again (the import path in the package's docstring says
# where to import it from).
autodoc_default_options = {"members": True, "show-inheritance": True, "ignore-module-all": True}
autodoc_member_order = "bysource"
autodoc_typehints = "signature"
autodoc_preserve_defaults = True
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_ivar = True
napoleon_attr_annotations = True


def _deprecated_modules() -> list[str]:
    """Modules whose docstring starts with "Deprecated": the shims of moved modules, left
    out of the API reference (_templates/autosummary/module.rst reads this list)."""
    import ast

    found = []
    for path in sorted((ROOT / "hvff_gym").rglob("*.py")):
        doc = ast.get_docstring(ast.parse(path.read_text())) or ""
        if doc.startswith("Deprecated"):
            parts = path.relative_to(ROOT).with_suffix("").parts
            found.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return found


autosummary_context = {"deprecated_modules": _deprecated_modules()}

html_theme = "furo"
html_title = f"hvff_gym {release}"
html_static_path: list[str] = []
# Drawn by docs/gallery.py (make docs-figures) from HVFF's frame.
html_favicon = "images/favicon.png"
html_show_sourcelink = False
