"""Sphinx configuration of the documentation site (Furo theme, MyST Markdown pages).

Build it with ``python -m sphinx -W --keep-going -b html docs docs/_build/html`` (the ``docs``
extra). The environment pages (``envs/``) and the command-line reference (``cli.md``) are
generated at build time from the environments' spec docstrings and the commands' parsers, by
the local extension ``_ext/mozzie_docs.py``.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent / "_ext"))

import mozzie_envs  # noqa: E402

project = "mozzie"
author = "the mozzie authors"
release = mozzie_envs.__version__
version = release

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "sphinxarg.ext",
    "mozzie_docs",
]
source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
root_doc = "index"
exclude_patterns = ["_build", "benchmark/runs", "benchmark/quick/runs", "benchmark/ceiling/cache",
                    "**/.ipynb_checkpoints"]
myst_enable_extensions = ["dollarmath", "deflist", "colon_fence"]
myst_heading_anchors = 3
autodoc_member_order = "bysource"
autodoc_default_options = {"members": True, "show-inheritance": False}
# The spec docstrings name dataclass fields and classes of other packages (NumPy, Gymnasium)
# that have no page here; their cross-references would only warn.
nitpicky = False

html_theme = "furo"
html_title = f"mozzie {release}"
html_static_path = ["_static"]
