"""The documentation site builds with warnings as errors, its gallery runs,
and no internal link of the built HTML is broken.

The build is the README's command (``python -m sphinx -W -b html docs
OUT``) into a temporary directory; it is skipped when the documentation
tools (``pip install '.[docs]'``) are not installed.
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
TOOLS = ("sphinx", "pydata_sphinx_theme", "numpydoc", "sphinx_gallery", "sphinxarg",
         "myst_parser")
GALLERY = sorted((ROOT / "examples" / "gallery").glob("plot_*.py"))

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(any(importlib.util.find_spec(m) is None for m in TOOLS),
                       reason="documentation tools not installed (pip install '.[docs]')"),
]


class _Links(HTMLParser):
    """The href/src values and the ids (anchors) of one HTML page."""

    def __init__(self) -> None:
        super().__init__()
        self.links: list[str] = []
        self.ids: set[str] = set()

    def handle_starttag(self, tag, attrs) -> None:
        for name, value in attrs:
            if value is None:
                continue
            if name in ("id", "name"):
                self.ids.add(value)
            elif (name == "href" and tag in ("a", "link")) or \
                    (name == "src" and tag in ("img", "script")):
                self.links.append(value)


def _parse(path: Path) -> _Links:
    p = _Links()
    p.feed(path.read_text(encoding="utf-8", errors="replace"))
    return p


def broken_links(html_dir: Path) -> list[str]:
    """Every internal link (relative path, optional #anchor) of every page
    that names a missing file or a missing anchor, as 'page: link'."""
    # the pages (not the theme's templates that sit in _static as *.html)
    pages = {p.resolve(): _parse(p) for p in html_dir.rglob("*.html")
             if "_static" not in p.relative_to(html_dir).parts}
    broken = []
    for page, parsed in pages.items():
        for link in parsed.links:
            parts = urlsplit(link)
            if parts.scheme or parts.netloc or link.startswith(("mailto:", "javascript:")):
                continue  # external: not checked (no network in CI)
            target = page if not parts.path else (page.parent / unquote(parts.path)).resolve()
            if target.is_dir():
                target = target / "index.html"
            where = f"{page.relative_to(html_dir.resolve())}: {link}"
            if not target.exists():
                broken.append(where)
                continue
            frag = unquote(parts.fragment)
            if frag and target.suffix == ".html":
                ids = pages[target].ids if target in pages else _parse(target).ids
                if frag not in ids:
                    broken.append(where + " (no such anchor)")
    return broken


@pytest.fixture(scope="module")
def built_site(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("docs")
    html, doctrees = out / "html", out / "doctrees"
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.run(
        [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html",
         "-d", str(doctrees), str(DOCS), str(html)],
        capture_output=True, text=True, env=env, cwd=ROOT, timeout=900)
    assert proc.returncode == 0, f"sphinx -W failed:\n{proc.stderr[-6000:]}"
    return html


def test_build_has_every_page(built_site):
    import softbond as sb

    for page in ("index", "guide", "api", "cli", "changelog", "citing",
                 "auto_examples/index"):
        assert (built_site / f"{page}.html").exists(), page
    if (DOCS / "model.md").exists():
        assert (built_site / "model.html").exists()
    # the API reference covers softbond.__all__ (one page per documented name)
    missing = [n for n in sb.__all__ if not n.startswith("__") and callable(getattr(sb, n))
               and not (built_site / "generated" / f"softbond.{n}.html").exists()]
    assert not missing, missing
    # the CLI reference is generated from the parser: every subcommand is there
    from softbond.cli import SUBCOMMANDS

    cli = (built_site / "cli.html").read_text(encoding="utf-8")
    for name in SUBCOMMANDS:
        assert f'id="softbond-{name}"' in cli, name


def test_gallery_examples_ran(built_site):
    # each example's page has the figures it drew (sphinx-gallery runs them)
    assert GALLERY
    for script in GALLERY:
        page = built_site / "auto_examples" / f"{script.stem}.html"
        assert page.exists(), script.name
        text = page.read_text(encoding="utf-8")
        assert f"sphx_glr_{script.stem}_001.png" in text, f"{script.name} drew no figure"


def test_no_broken_internal_link(built_site):
    assert not broken_links(built_site)


def test_link_checker_finds_broken_links(tmp_path):
    # the checker itself: a missing page and a missing anchor are reported
    (tmp_path / "a.html").write_text('<a href="b.html#here">x</a><a href="#top">t</a>'
                                     '<a href="c.html">c</a><p id="top"></p>'
                                     '<a href="https://example.org/x">ext</a>')
    (tmp_path / "b.html").write_text('<h1 id="there">b</h1>')
    found = broken_links(tmp_path)
    assert found == ["a.html: b.html#here (no such anchor)", "a.html: c.html"]
