"""Math in the site without a network: MathJax 3 served from the site itself.

sphinx.ext.mathjax loads MathJax from a CDN by default, so a page opened
offline (or from ``file://``) shows raw ``\\(G\\)`` and ``\\tag{M1}``. This
extension points ``mathjax_path`` at ``_static/mathjax/tex-svg-full.js``
and copies that one file from the ``sphinx-mathjax-offline`` package (the
docs extra; MathJax 3.2.2) into the built site. The SVG output component
carries its glyphs in the script, so no font file is fetched (web fonts
from ``file://`` are refused by some browsers) and ``-full`` holds every TeX
extension, so none is loaded on demand.
"""

from __future__ import annotations

import shutil
from importlib.metadata import PackageNotFoundError, distribution
from pathlib import Path

from sphinx.errors import ExtensionError

#: the MathJax component the pages load, relative to the site's _static
MATHJAX_FILE = "mathjax/tex-svg-full.js"
_PACKAGE = "sphinx-mathjax-offline"


def mathjax_source() -> Path:
    """The MathJax component shipped by the ``sphinx-mathjax-offline`` package."""
    try:
        dist = distribution(_PACKAGE)
    except PackageNotFoundError:
        raise ExtensionError(f"offline_math: the {_PACKAGE} package is not installed "
                             "(pip install '.[docs]')") from None
    path = Path(str(dist.locate_file(f"{_PACKAGE}/static/{MATHJAX_FILE}")))
    if not path.is_file():
        raise ExtensionError(f"offline_math: {path} is missing from {_PACKAGE}")
    return path


def _copy(app, exc) -> None:
    if exc is not None or app.builder.format != "html":
        return
    dest = Path(app.outdir) / "_static" / MATHJAX_FILE
    dest.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(mathjax_source(), dest)


def setup(app):
    app.setup_extension("sphinx.ext.mathjax")
    app.config.mathjax_path = MATHJAX_FILE
    # one glyph cache per page (smaller pages); the equations carry their own \tag
    app.config.mathjax3_config = {"svg": {"fontCache": "global"}}
    app.connect("builder-inited", lambda a: mathjax_source())  # fail early, not at the end
    app.connect("build-finished", _copy)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
