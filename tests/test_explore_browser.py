"""``softbond explore`` in a real headless browser (Debian's chromium via playwright).

The server runs as ``python -m softbond explore`` on 127.0.0.1 and a free
port; the page's data are read from its Bokeh ColumnDataSources (named
``steady_curve`` etc.) and compared with direct library calls at the
values shown in the page. Skipped, saying why, without chromium,
playwright or panel.
"""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request

import numpy as np
import pytest

import softbond as sb

CHROMIUM = shutil.which("chromium") or ("/usr/bin/chromium" if os.path.exists(
    "/usr/bin/chromium") else None)
pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(CHROMIUM is None, reason="no chromium on this machine (CI installs "
                       "Debian's chromium and chromium-driver in .ci/run)"),
]
playwright_api = pytest.importorskip("playwright.sync_api",
                                     reason="playwright is not installed")
pytest.importorskip("panel", reason="panel (the [explore] extra) is not installed")

ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]
READY = ("() => window.Bokeh && Bokeh.documents.length > 0 && "
         "Bokeh.documents[0].get_model_by_name('steady_curve') && "
         "Bokeh.documents[0].get_model_by_name('steady_curve').data.V_hat.length > 0")
DATA = ("([name, col]) => Array.from("
        "Bokeh.documents[0].get_model_by_name(name).data[col])")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def server():
    port = _free_port()
    proc = subprocess.Popen([sys.executable, "-m", "softbond", "explore", "--port", str(port),
                             "--no-browser"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    url = f"http://127.0.0.1:{port}/explore"
    try:
        deadline = time.monotonic() + 90
        while True:
            try:
                with urllib.request.urlopen(url, timeout=5) as r:
                    if r.status == 200:
                        break
            except OSError:
                pass
            if proc.poll() is not None or time.monotonic() > deadline:
                _, err = proc.communicate(timeout=5) if proc.poll() is not None else ("", "")
                pytest.fail(f"the explorer server did not come up: {err[-2000:]}")
            time.sleep(0.5)
        yield url
    finally:
        proc.terminate()
        try:
            _, err = proc.communicate(timeout=15)
        except subprocess.TimeoutExpired:
            proc.kill()
            _, err = proc.communicate()
    assert "Traceback" not in err, err[-3000:]  # bad values were messages in the page


@pytest.fixture(scope="module")
def browser():
    with playwright_api.sync_playwright() as p, tempfile.TemporaryDirectory() as profile:
        ctx = p.chromium.launch_persistent_context(
            profile, executable_path=CHROMIUM, headless=True, args=ARGS, accept_downloads=True,
            viewport={"width": 1600, "height": 1000})
        yield ctx
        ctx.close()


@pytest.fixture
def page(server, browser):
    pg = browser.new_page()
    errors = []
    pg.on("pageerror", lambda e: errors.append(str(e)))
    pg.goto(server)
    pg.wait_for_function(READY, timeout=60_000)
    yield pg
    pg.close()
    assert not errors, errors


def _data(pg, name, col):
    return np.array(pg.evaluate(DATA, [name, col]))


def _params(pg) -> sb.StrongBondParams:
    vals = {k: float(pg.locator(f".sb-value-{k} input").input_value())
            for k in ("u_w", "u_ws", "t_wsw", "tau_ws", "lambda_ws", "gamma_hat")}
    return sb.StrongBondParams(**vals)


@pytest.mark.slow
def test_page_loads_with_the_library_curves(page):
    p = _params(page)
    assert p == sb.StrongBondParams()
    v = _data(page, "steady_curve", "V_hat")
    assert np.array_equal(_data(page, "steady_curve", "sigma_hat"), sb.steady_stress(v, p))
    t = _data(page, "relax_curve", "t_hat")
    r = sb.relax(5.0, p, times=t)
    assert np.allclose(_data(page, "relax_curve", "sigma_hat"), r.sigma_hat, rtol=1e-10,
                       atol=1e-300)
    assert "σ̂0(V̂0)" in page.locator(".sb-numbers table").inner_text()  # in a shadow root


@pytest.mark.slow
def test_moving_a_slider_changes_the_plotted_curve(page):
    before = _data(page, "steady_curve", "sigma_hat")
    handle = page.locator(".sb-slider-u_ws .noUi-handle")
    handle.focus()
    for _ in range(20):
        page.keyboard.press("ArrowRight")
    page.wait_for_function(
        "([old]) => Bokeh.documents[0].get_model_by_name('steady_curve').data.sigma_hat[150]"
        " !== old", arg=[float(before[150])], timeout=20_000)
    time.sleep(1.0)  # let the last key's update arrive
    p = _params(page)
    assert p.u_ws > 1.5
    v = _data(page, "steady_curve", "V_hat")
    after = _data(page, "steady_curve", "sigma_hat")
    assert not np.allclose(after, before)
    assert np.array_equal(after, sb.steady_stress(v, p))
    a = _data(page, "age_density", "a_hat")
    n_w, n_s = sb.steady_state([5.0], p).age_density(a)
    assert np.allclose(_data(page, "age_density", "n_weak"), n_w[0], rtol=1e-12, atol=1e-300)
    assert np.allclose(_data(page, "age_density", "n_strong"), n_s[0], rtol=1e-12, atol=1e-300)


@pytest.mark.slow
def test_invalid_value_shows_the_message(page):
    before = _data(page, "steady_curve", "sigma_hat")
    box = page.locator(".sb-value-gamma_hat input")
    box.fill("-1")
    box.press("Enter")
    msg = page.locator(".sb-message")
    msg.get_by_text("gamma_hat").wait_for(timeout=20_000)
    assert msg.get_by_text("must be finite and >= 0").count() == 1
    assert np.array_equal(_data(page, "steady_curve", "sigma_hat"), before)
    _type(page, "gamma_hat", "0.3")
    assert not msg.is_visible()


def _type(pg, field, text, watch=("steady_curve", "sigma_hat")):
    """Type *text* into a value box and wait for the *watch* column to change."""
    old = float(_data(pg, *watch)[150])
    box = pg.locator(f".sb-value-{field} input")
    box.fill(text)
    box.press("Enter")
    pg.wait_for_function(f"() => Bokeh.documents[0].get_model_by_name('{watch[0]}')"
                         f".data['{watch[1]}'][150] !== {old!r}", timeout=20_000)


@pytest.mark.slow
def test_toml_written_reloads_to_the_same_parameters(page, tmp_path):
    _type(page, "t_wsw", "1.25")
    _type(page, "V0_hat", "3.5", watch=("relax_curve", "sigma_hat"))
    with page.expect_download(timeout=30_000) as dl:
        page.locator(".sb-toml button").click()
    path = tmp_path / "explore.toml"
    dl.value.save_as(path)
    exp = sb.load_config(path)
    assert exp.params == sb.StrongBondParams(t_wsw=1.25) == _params(page)
    assert exp.V0_hat == 3.5
    with page.expect_download(timeout=30_000) as dl:
        page.locator(".sb-csv button").click()
    import pandas as pd

    df = pd.read_csv(dl.value.path(), comment="#")
    shown = _data(page, "steady_curve", "sigma_hat")
    got = df[(df.view == "steady") & (df.y_name == "sigma_hat")].y.to_numpy()
    assert np.array_equal(got, shown)


@pytest.mark.parametrize("name", ["127.0.0.1", "localhost"])
@pytest.mark.slow
def test_the_page_opens_by_both_loopback_names(server, browser, name):
    # issue 27 item 8: on the default 127.0.0.1 bind, http://localhost:PORT/explore got
    # its page but not its websocket (403), so no curve ever came
    url = server.replace("127.0.0.1", name, 1)
    pg = browser.new_page()
    errors = []
    pg.on("pageerror", lambda e: errors.append(str(e)))
    try:
        pg.goto(url)
        pg.wait_for_function(READY, timeout=60_000)
        v = _data(pg, "steady_curve", "V_hat")
        assert np.array_equal(_data(pg, "steady_curve", "sigma_hat"),
                              sb.steady_stress(v, sb.StrongBondParams()))
    finally:
        pg.close()
    assert not errors, errors
