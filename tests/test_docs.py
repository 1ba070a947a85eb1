"""The documentation site builds with warnings as errors, its gallery runs,
no internal link of the built HTML is broken, it loads nothing from the
network, and the tables it documents are the tables the commands write.

The build is the README's command (``python -m sphinx -W -b html docs
OUT``) on a copy of the sources in a temporary directory; it is skipped
when the documentation tools (``pip install '.[docs]'``) are not installed.
"""

from __future__ import annotations

import csv
import importlib.util
import os
import re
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
#: distributions of the docs extra found by their distribution name (no importable module)
DISTS = ("sphinx-mathjax-offline",)
GALLERY = sorted((ROOT / "examples" / "gallery").glob("plot_*.py"))



def _have_tools() -> bool:
    from importlib.metadata import PackageNotFoundError, distribution

    try:
        for d in DISTS:
            distribution(d)
    except PackageNotFoundError:
        return False
    return all(importlib.util.find_spec(m) is not None for m in TOOLS)


#: the site's tests: slow, and only where the docs extra is installed
site_test = pytest.mark.skipif(not _have_tools(), reason="documentation tools not "
                               "installed (pip install '.[docs]')")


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


class _Loads(HTMLParser):
    """What a page makes the browser fetch: scripts, style sheets, icons,
    preloads (fonts), images, frames, and url(...) in inline styles."""

    def __init__(self) -> None:
        super().__init__()
        self.urls: list[str] = []
        self._style = False

    def handle_starttag(self, tag, attrs) -> None:
        a = dict(attrs)
        if tag == "style":
            self._style = True
        if tag == "link" and a.get("href") and (a.get("rel") or "") != "canonical" \
                and not set((a.get("rel") or "").split()) <= {"index", "search", "next",
                                                              "prev", "author", "license"}:
            self.urls.append(a["href"])
        for name in ("src", "srcset", "data-src", "poster"):
            if a.get(name) and tag in ("script", "img", "iframe", "source", "video", "audio",
                                       "embed", "image"):
                self.urls.append(a[name])
        if a.get("style"):
            self.urls += _css_urls(a["style"])

    def handle_endtag(self, tag) -> None:
        if tag == "style":
            self._style = False

    def handle_data(self, data) -> None:
        if self._style:
            self.urls += _css_urls(data)


def _css_urls(css: str) -> list[str]:
    """The url(...) and @import targets of a style sheet."""
    found = re.findall(r"url\(\s*['\"]?([^'\")]+)", css)
    found += re.findall(r"@import\s+['\"]([^'\"]+)", css)
    return found


def network_loads(html_dir: Path) -> list[str]:
    """Every script, style sheet, font or image that a page of the site or
    one of its style sheets would fetch from a network address, as 'file: url'."""
    out = []
    for path in sorted(html_dir.rglob("*")):
        if path.suffix == ".html":
            p = _Loads()
            p.feed(path.read_text(encoding="utf-8", errors="replace"))
            urls = p.urls
        elif path.suffix == ".css":
            urls = _css_urls(path.read_text(encoding="utf-8", errors="replace"))
        else:
            continue
        for u in urls:
            parts = urlsplit(u.strip().split()[0])  # (srcset: "URL 2x")
            if parts.scheme not in ("", "file", "data") or u.strip().startswith("//"):
                out.append(f"{path.relative_to(html_dir)}: {u}")
    return out


def section_links(page: Path) -> int:
    """Links in the theme's "Section Navigation" (the primary sidebar) of *page*."""
    m = re.search(r'<nav class="bd-docs-nav[^>]*>(.*?)</nav>',
                  page.read_text(encoding="utf-8"), re.S)
    return len(re.findall(r"<a ", m.group(1))) if m else 0


CHROMIUM = shutil.which("chromium") or ("/usr/bin/chromium" if os.path.exists(
    "/usr/bin/chromium") else None)
#: the browser part: Debian's chromium driven by playwright (no browser download)
browser_test = pytest.mark.skipif(
    CHROMIUM is None or importlib.util.find_spec("playwright") is None,
    reason="no chromium or playwright on this machine (CI installs Debian's chromium "
           "in .ci/run)")
_MATH_STATE = """() => {
  const math = Array.from(document.querySelectorAll('.math'));
  return {math: math.length,
          rendered: math.filter(e => e.querySelector('mjx-container svg')).length,
          errors: document.querySelectorAll('mjx-merror, [data-mjx-error]').length,
          raw: ['\\\\tag{', '\\\\(', '\\\\[', '\\\\frac'].filter(
                 t => document.body.innerText.includes(t))};
}"""


def render_offline(page: Path) -> dict:
    """Open *page* from file:// in headless chromium with every other request
    refused (no network); after MathJax has typeset it, the count of math
    elements, of those rendered as SVG, of TeX errors, the raw TeX left in
    the text, and the refused requests."""
    from playwright.sync_api import sync_playwright

    refused: list[str] = []

    def route(r):
        if r.request.url.startswith(("file:", "data:", "blob:", "about:")):
            r.continue_()
        else:
            refused.append(r.request.url)
            r.abort()

    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, headless=True,
                                     args=["--no-sandbox", "--disable-gpu",
                                           "--disable-background-networking"])
        try:
            ctx = browser.new_context(offline=True)
            ctx.route("**/*", route)
            pg = ctx.new_page()
            errors: list[str] = []
            pg.on("pageerror", lambda e: errors.append(str(e)))
            pg.goto(page.resolve().as_uri())
            pg.wait_for_function("() => window.MathJax && MathJax.startup && "
                                 "MathJax.startup.promise", timeout=30_000)
            pg.evaluate("() => MathJax.startup.promise")
            state = pg.evaluate(_MATH_STATE)
        finally:
            browser.close()
    return dict(state, refused=refused, page_errors=errors)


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


@pytest.mark.slow
@site_test
def test_site_builds_runs_the_gallery_and_has_no_broken_link(tmp_path):
    # one test (not a fixture shared by several): one build per test run, also under xdist
    import softbond as sb
    from softbond.cli import SUBCOMMANDS

    site = build_site(tmp_path)
    for page in ("index", "guide", "formats", "api", "cli", "changelog", "citing",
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
    # offline: no script, style sheet, font or image from a network address; the
    # math is typeset by the site's own MathJax
    assert not network_loads(site)
    assert '<script defer="defer" src="_static/mathjax/tex-svg-full.js">' in \
        (site / "model.html").read_text(encoding="utf-8")
    assert (site / "_static" / "mathjax" / "tex-svg-full.js").stat().st_size > 1e6
    # "Section Navigation" lists the pages of each page's section
    for page in ("guide", "formats", "model", "auto_examples/index", "api", "cli",
                 "changelog", "citing", "generated/softbond.relax"):
        if (site / f"{page}.html").exists():
            assert section_links(site / f"{page}.html") >= 2, page
    # the README's link to the model page is a link in the user guide
    if "](docs/model.md)" in (ROOT / "README.md").read_text(encoding="utf-8"):
        assert 'href="model.html"' in (site / "guide.html").read_text(encoding="utf-8")
    # the model page, from file:// with the network refused, shows typeset equations
    if CHROMIUM is not None and importlib.util.find_spec("playwright") is not None:
        state = render_offline(site / "model.html")
        assert state["math"] > 100 and state["rendered"] == state["math"], state
        assert state["errors"] == 0 and not state["raw"] and not state["refused"], state
        assert not state["page_errors"], state


def test_link_checker_finds_broken_links(tmp_path):
    # the checker itself: a missing page and a missing anchor are reported
    (tmp_path / "a.html").write_text('<a href="b.html#here">x</a><a href="#top">t</a>'
                                     '<a href="c.html">c</a><p id="top"></p>'
                                     '<a href="https://example.org/x">ext</a>')
    (tmp_path / "b.html").write_text('<h1 id="there">b</h1>')
    found = broken_links(tmp_path)
    assert found == ["a.html: b.html#here (no such anchor)", "a.html: c.html"]


def test_network_checker_finds_remote_scripts_styles_and_fonts(tmp_path):
    # the checker itself: the CDN MathJax of a default Sphinx build is reported
    (tmp_path / "a.html").write_text(
        '<script defer src="https://cdn.jsdelivr.net/npm/mathjax@4/tex-mml-chtml.js">'
        '</script><script src="_static/local.js"></script>'
        '<link rel="stylesheet" href="//fonts.example.org/css">'
        '<link rel="next" href="b.html"><a href="https://arxiv.org/abs/1">paper</a>'
        '<style>@import "https://example.org/x.css";</style>'
        '<img src="data:image/png;base64,AAAA">')
    (tmp_path / "s.css").write_text("@font-face { src: url('https://example.org/f.woff2'); }"
                                    " .x { background: url(img/local.png); }")
    assert network_loads(tmp_path) == [
        "a.html: https://cdn.jsdelivr.net/npm/mathjax@4/tex-mml-chtml.js",
        "a.html: //fonts.example.org/css", "a.html: https://example.org/x.css",
        "s.css: https://example.org/f.woff2"]


@pytest.mark.slow
@browser_test
@pytest.mark.skipif(not _have_tools(), reason="sphinx-mathjax-offline not installed "
                    "(pip install '.[docs]')")
def test_the_shipped_mathjax_typesets_a_page_offline(tmp_path):
    # the MathJax component that docs/_ext/offline_math.py ships, on a page of
    # Sphinx's markup for inline math, display math and a \tag (as docs/model.md
    # has them), from file:// with every other request refused
    sys.path.insert(0, str(DOCS / "_ext"))
    try:
        from offline_math import MATHJAX_FILE, mathjax_source
    finally:
        sys.path.remove(str(DOCS / "_ext"))
    (tmp_path / MATHJAX_FILE).parent.mkdir(parents=True)
    shutil.copyfile(mathjax_source(), tmp_path / MATHJAX_FILE)
    page = tmp_path / "page.html"
    page.write_text(
        '<html><head><script>window.MathJax = {"svg": {"fontCache": "global"}}</script>'
        f'<script defer src="{MATHJAX_FILE}"></script></head><body>'
        r'<p>modulus <span class="math notranslate nohighlight">\(G\)</span></p>'
        r'<div class="math notranslate nohighlight">\[\frac{d\sigma}{dt} = -K_b V_c'
        r' \tag{M1; paper Eqs 1-2}\]</div></body></html>')
    state = render_offline(page)
    assert state == {"math": 2, "rendered": 2, "errors": 0, "raw": [], "refused": [],
                     "page_errors": []}


# -- the tables the docs describe are the tables the commands write ---------------------

FORMATS = DOCS / "formats.md"
TINY_PROTOCOL = """\
kappa = 0.01
preset = "base"
[initial]
state = "steady"
V_hat = 5.0
[[segment]]
kind = "hold"
duration = 5.0
"""


def documented_columns(command: str) -> tuple[list[str], list[str]]:
    """(always, conditional) columns of ``softbond COMMAND``'s table, in order,
    from its section of docs/formats.md (rows ``| `name` | quantity | written |``)."""
    text = FORMATS.read_text(encoding="utf-8")
    m = re.search(rf"^## `softbond {command}`.*?$(.*?)(?=^## |\Z)", text, re.M | re.S)
    assert m, f"docs/formats.md has no section for softbond {command}"
    rows = re.findall(r"^\| `(\w+)` \|.*\| ([^|]+) \|$", m.group(1), re.M)
    always = [c for c, when in rows if when.strip() == "always"]
    other = [c for c, when in rows if when.strip() != "always"]
    assert always, command
    return always, other


def _header(path: Path) -> list[str]:
    with open(path, newline="") as fh:
        return next(csv.reader(fh))


def _written(tmp_path: Path, name: str, *args: str) -> list[str]:
    from clitools import run_cli

    out = tmp_path / f"{name}.csv"
    r = run_cli(*args, "--out", out, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    return _header(out)


@pytest.mark.slow
def test_relax_and_steady_tables_are_as_documented(tmp_path):
    relax, relax_si = documented_columns("relax")
    assert _written(tmp_path, "r", "relax", "--v0", "5", "--n", "5") == relax
    assert _written(tmp_path, "r_si", "relax", "--preset", "gelatin-5pct", "--n", "5") \
        == relax + relax_si
    steady, steady_si = documented_columns("steady")
    assert _written(tmp_path, "s", "steady", "--v", "0.5", "5") == steady
    assert _written(tmp_path, "s_si", "steady", "--v", "0.5", "5", "--preset",
                    "gelatin-5pct") == steady + steady_si


@pytest.mark.slow
def test_simulate_table_is_as_documented(tmp_path):
    always, hybrid = documented_columns("simulate")
    proto = tmp_path / "stop.toml"
    proto.write_text(TINY_PROTOCOL)
    assert _written(tmp_path, "d", "simulate", proto, "--method", "direct", "--quiet") \
        == always
    assert _written(tmp_path, "h", "simulate", proto, "--method", "hybrid", "--quiet") \
        == always + hybrid


def _prose_lists(text: str) -> dict[str, list[list[str]]]:
    """Column lists stated in prose: "`softbond relax` writes `a,b,c`"."""
    out: dict[str, list[list[str]]] = {}
    for cmd, cols in re.findall(r"`softbond (\w+)` writes `([\w,\s]+)`", text):
        out.setdefault(cmd, []).append([c.strip() for c in cols.split(",")])
    return out


def test_column_lists_in_the_prose_agree_with_the_tables():
    # what README.md and the pages say a command writes is its documented table
    # (all of it, or its always-written part)
    pages = [ROOT / "README.md", *sorted(DOCS.glob("*.md")), *sorted(DOCS.glob("*.rst"))]
    for page in pages:
        for cmd, lists in _prose_lists(page.read_text(encoding="utf-8")).items():
            always, other = documented_columns(cmd)
            for cols in lists:
                assert cols in (always, always + other), (page.name, cmd, cols)
    assert _prose_lists("`softbond relax` writes `t_hat, sigma_hat`") == {
        "relax": [["t_hat", "sigma_hat"]]}


# -- the Examples sections of the main public functions run as shown ---------------

#: the functions whose docstrings carry an Examples section, run here by doctest
#: (the sweep's needs the [sweep] extra and takes seconds: imports, a netCDF file)
EXAMPLES = ["relax", "steady_state", "steady_stress", "steady_extrema", "simulate", "fit",
            "read_relaxation", "experiment", "stability",
            pytest.param("sweep.run_sweep", marks=pytest.mark.slow)]


@pytest.mark.parametrize("name", EXAMPLES)
def test_examples_section_runs_as_shown(name):
    import doctest
    import inspect

    import softbond as sb

    if name.startswith("sweep."):
        pytest.importorskip("xarray", reason="the [sweep] extra is not installed")
        import softbond.sweep as mod

        obj = getattr(mod, name.split(".")[1])
    else:
        obj = getattr(sb, name)
    doc = inspect.getdoc(obj) or ""
    assert "\nExamples\n--------\n" in doc, f"{name} has no Examples section"
    tests = doctest.DocTestFinder(recurse=False).find(obj, name, globs={})
    examples = sum(len(t.examples) for t in tests)
    assert examples >= 2, (name, examples)
    report: list[str] = []
    runner = doctest.DocTestRunner(
        optionflags=doctest.NORMALIZE_WHITESPACE | doctest.ELLIPSIS)
    for t in tests:
        runner.run(t, out=report.append)
    assert runner.failures == 0, "".join(report)
