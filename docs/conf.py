"""Sphinx configuration of the softbond documentation.

Build (warnings are errors, as in CI's tests/test_docs.py)::

    python -m pip install '.[docs]' && python -m sphinx -W -b html docs docs/_build/html

The API reference is generated from ``softbond.__all__`` (autosummary),
the command-line reference from the argparse parser (sphinx-argparse), and
the gallery by running ``examples/gallery/*.py`` (sphinx-gallery). The
site needs no network: its math is typeset by a MathJax shipped in it
(``docs/_ext/offline_math.py``).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(HERE / "_ext"))
os.environ.setdefault("MPLBACKEND", "Agg")

import softbond  # noqa: E402

project = "softbond"
author = "softbond developers"
copyright = "2026, softbond developers"
version = release = softbond.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.intersphinx",
    "offline_math",  # docs/_ext: MathJax from the site itself, no network
    "numpydoc",
    "sphinxarg.ext",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "sg_execution_times.rst", "generated/*.rst.inc",
                    "generated/*.md.inc",
                    "generated/README.md", "_api_names.rst"]
html_static_path = ["_static"]
html_css_files = ["softbond.css"]

# -- API reference -------------------------------------------------------------
# _api_names.rst (written below, included by api.rst) is read for stubs too
autosummary_generate = ["api.rst", "_api_names.rst"]
autosummary_imported_members = True
autodoc_typehints = "none"          # numpydoc's Parameters sections say the types
autodoc_default_options = {"members": True, "inherited-members": False}
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_validation_checks: set[str] = set()
numpydoc_xref_param_type = False
# dataclass fields documented in the class docstring's Attributes section
napoleon_use_ivar = True


def _write_api_list() -> None:
    """docs/_api_names.rst: an autosummary of every name in
    ``softbond.__all__`` (classes, functions, then the rest), so the
    reference cannot fall behind the code."""
    import inspect

    kinds: dict[str, list[str]] = {"Classes": [], "Functions": [], "Errors and warnings": []}
    for name in softbond.__all__:
        obj = getattr(softbond, name)
        if name.startswith("__") or not (inspect.isclass(obj) or callable(obj)):
            continue
        if inspect.isclass(obj) and issubclass(obj, (Exception, Warning)):
            kinds["Errors and warnings"].append(name)
        elif inspect.isclass(obj):
            kinds["Classes"].append(name)
        else:
            kinds["Functions"].append(name)
    lines = []
    for title, names in kinds.items():
        lines += [title, "-" * len(title), "", ".. autosummary::", "   :toctree: generated",
                  "", *(f"   softbond.{n}" for n in sorted(names, key=str.lower)), ""]
    out = HERE / "_api_names.rst"
    text = "\n".join(lines)
    if not out.exists() or out.read_text() != text:
        out.write_text(text)


def _write_optional_pages() -> None:
    """docs/generated/*.rst.inc: the toctree entry of the model document and
    the explorer's screenshot, written only when their files exist
    (docs/model.md, docs/_static/explore.png), so the site has no
    placeholder and picks them up as soon as they are there."""
    model = [".. toctree::", "   :maxdepth: 2", "", "   model", ""] \
        if (HERE / "model.md").exists() else [""]
    shot = [".. figure:: _static/explore.png", "   :width: 90%", "",
            "   The interactive explorer (``softbond explore``).", ""] \
        if (HERE / "_static" / "explore.png").exists() else [""]
    for name, lines in (("model_toc", model), ("explore_figure", shot)):
        out = HERE / "generated" / f"{name}.rst.inc"
        out.parent.mkdir(exist_ok=True)
        text = "\n".join(lines)
        if not out.exists() or out.read_text() != text:
            out.write_text(text)


def _guide_link(m) -> str:
    """One Markdown link or image of the README, for the copy in the user guide."""
    bang, text, target = m.group(1), m.group(2), m.group(3)
    path, _, anchor = target.partition("#")
    if path.startswith("docs/") and (ROOT / path).exists():
        # a page or a picture of this site: a link (or image) to it, from docs/
        return f"{bang}[{text}]({path.removeprefix('docs/')}{'#' + anchor if anchor else ''})"
    if bang:
        return f"*{text}* (``{target}``)"
    return text if text.startswith("`") else f"``{target}``"


def _write_guide() -> None:
    """docs/generated/README.md: the README for the user guide. Its links to
    pages and pictures of the site (``docs/model.md``) stay links; links to
    other repository files (``examples/...``, ``fuzz/README.md``), which are
    not part of the site, become file names in code."""
    import re

    text = (ROOT / "README.md").read_text(encoding="utf-8")
    text = re.sub(r"(!?)\[([^\]]+)\]\((?!https?://|#)([^)]+)\)", _guide_link, text)
    out = HERE / "generated" / "README.md"
    out.parent.mkdir(exist_ok=True)
    if not out.exists() or out.read_text(encoding="utf-8") != text:
        out.write_text(text, encoding="utf-8")


def _write_parameter_table() -> None:
    """docs/generated/parameters.md.inc: the table of model quantities, made from
    the one catalog (softbond.inputs.catalog), so it cannot fall behind the code."""
    from softbond.inputs.catalog import markdown_table

    out = HERE / "generated" / "parameters.md.inc"
    out.parent.mkdir(exist_ok=True)
    text = markdown_table()
    if not out.exists() or out.read_text(encoding="utf-8") != text:
        out.write_text(text, encoding="utf-8")


_write_api_list()
_write_optional_pages()
_write_guide()
_write_parameter_table()

# -- gallery -------------------------------------------------------------------
sphinx_gallery_conf = {
    "examples_dirs": str(ROOT / "examples" / "gallery"),
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/plot_",
    "download_all_examples": False,
    "remove_config_comments": True,
    "within_subsection_order": "FileNameSortKey",
    "matplotlib_animations": False,
    # softbond's Figures first (made without pyplot: see docs/_ext/gallery_scraper.py)
    "image_scrapers": ("gallery_scraper.softbond_figures", "matplotlib"),
    "ignore_repr_types": r"matplotlib\.figure\.Figure",
    "reset_modules": ("matplotlib",),
    "capture_repr": ("_repr_html_", "__repr__"),
    "show_memory": False,
    "write_computation_times": False,
    "run_stale_examples": True,  # every build runs every example
}

# -- MyST (Markdown pages: the model, the changelog) ------------------------------
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence"]
myst_heading_anchors = 3

# -- links to other projects' documentation (offline-safe: no inventories) -----
intersphinx_mapping: dict[str, tuple[str, str | None]] = {}

# -- HTML ----------------------------------------------------------------------
html_theme = "pydata_sphinx_theme"
html_title = f"softbond {release}"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "header_links_before_dropdown": 6,
    "footer_start": ["copyright"],
    "footer_end": [],
    "secondary_sidebar_items": ["page-toc"],
}
html_sidebars = {"**": ["sidebar-nav-bs"]}
html_show_sourcelink = False
html_copy_source = False
