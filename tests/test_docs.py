"""The documentation site builds with warnings as errors, its gallery runs,
and no internal link of the built HTML is broken.

The build is the README's command (``python -m sphinx -W -b html docs
OUT``) on a copy of the sources in a temporary directory; it is skipped
when the documentation tools (``pip install '.[docs]'``) are not installed.
"""

from __future__ import annotations

import importlib.util
import os
import shutil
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


def build_site(out: Path) -> Path:
    """The README's docs command on a copy of the documentation sources in
    *out* (sphinx-gallery writes its pages next to the sources, so parallel
    builds must not share them); returns the HTML directory."""
    src = out / "src-tree"
    src.mkdir()
    for name in ("docs", "examples"):
        shutil.copytree(ROOT / name, src / name,
                        ignore=shutil.ignore_patterns("_build", "generated", "auto_examples",
                                                      "_api_names.rst"))
    for name in ("README.md", "CHANGELOG.md", "CITATION.cff", "LICENSE"):
        shutil.copy2(ROOT / name, src / name)
    (src / "src").symlink_to(ROOT / "src", target_is_directory=True)
    html = out / "html"
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.run(
        [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html",
         "-d", str(out / "doctrees"), "docs", str(html)],
        capture_output=True, text=True, env=env, cwd=src, timeout=900)
    assert proc.returncode == 0, f"sphinx -W failed:\n{proc.stderr[-6000:]}"
    return html


def test_site_builds_runs_the_gallery_and_has_no_broken_link(tmp_path):
    # one test (not a fixture shared by several): one build per test run, also under xdist
    import softbond as sb
    from softbond.cli import SUBCOMMANDS

    site = build_site(tmp_path)
    for page in ("index", "guide", "api", "cli", "changelog", "citing",
                 "auto_examples/index"):
        assert (site / f"{page}.html").exists(), page
    if (DOCS / "model.md").exists():
        assert (site / "model.html").exists()
    # the API reference covers softbond.__all__ (one page per documented name)
    missing = [n for n in sb.__all__ if not n.startswith("__") and callable(getattr(sb, n))
               and not (site / "generated" / f"softbond.{n}.html").exists()]
    assert not missing, missing
    # the CLI reference is generated from the parser: every subcommand is there
    cli = (site / "cli.html").read_text(encoding="utf-8")
    for module in SUBCOMMANDS:  # a module may name its subcommand (NAME: rate-state)
        name = getattr(importlib.import_module(f"softbond.cli.{module}"), "NAME", module)
        assert f'id="softbond-{name}"' in cli, name
    # each example's page shows the figures it drew: sphinx-gallery ran it
    assert GALLERY
    for script in GALLERY:
        page = site / "auto_examples" / f"{script.stem}.html"
        assert page.exists(), script.name
        text = page.read_text(encoding="utf-8")
        assert f"sphx_glr_{script.stem}_001.png" in text, f"{script.name} drew no figure"
    assert not broken_links(site)


def test_link_checker_finds_broken_links(tmp_path):
    # the checker itself: a missing page and a missing anchor are reported
    (tmp_path / "a.html").write_text('<a href="b.html#here">x</a><a href="#top">t</a>'
                                     '<a href="c.html">c</a><p id="top"></p>'
                                     '<a href="https://example.org/x">ext</a>')
    (tmp_path / "b.html").write_text('<h1 id="there">b</h1>')
    found = broken_links(tmp_path)
    assert found == ["a.html: b.html#here (no such anchor)", "a.html: c.html"]
