"""The explorer's update latency: a slider move to new data in the page.

``python benchmarks/run.py explore`` times the server-side callback of a
slider move (compute every quasi-steady view and push the data to the
Bokeh models), against the model layer alone (``compute_views``) in the
same run. ``python benchmarks/bench_explore.py`` prints the distribution
(median, quartiles, 90th percentile, max) of that callback over many
moves, and, with chromium and playwright available, the browser's own
timing (``performance.now()``) from the key press on a slider to the
new data arriving in its ColumnDataSource and to the next painted frame,
through a real server on 127.0.0.1.
"""

from __future__ import annotations

import math
import os
import socket
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.request

from softbond.explore import _model as m

from run import Case  # benchmarks/ is the script's directory

N_SHAPED = 1 / 0.3  # u_ws with u_s = 0.3: the relaxation jumps through a fold


def _explorer(u_ws: float):
    from softbond.explore._app import Explorer

    e = Explorer("base")
    e.boxes["u_ws"].value = f"{u_ws:g}"
    return e


def _distinct(i: int, lo: float, hi: float) -> float:
    """The i-th of a sequence of values in [lo, hi] that never repeats (so the
    explorer's caches never answer)."""
    return lo + (hi - lo) * ((i * 0.6180339887498949) % 1.0)


def _mover(u_ws: float, field: str = "t_wsw", lo: float = 1.8, hi: float = 2.2):
    """A callable moving one slider to a new value (one update per call)."""
    e = _explorer(u_ws)
    s = e.sliders[field]
    f = m.FIELD_BY_NAME[field]
    state = {"i": 0}

    def move():
        state["i"] += 1
        v = _distinct(state["i"], lo, hi)
        s.value = v if not f.log else math.log10(v)
        if e.message.visible:
            raise RuntimeError(e.message.object)
    return move


def _model_only(u_ws: float):
    vals = {f.name: f.default for f in m.FIELDS}
    vals["u_ws"] = u_ws
    state = {"i": 0}

    def compute():
        state["i"] += 1
        vals["t_wsw"] = _distinct(state["i"] + 10_000, 1.8, 2.2)
        m.compute_views(m.build_inputs(vals))
    return compute


CASES = [
    Case("explore slider update, base set", _mover(1.5), reference=_model_only(1.5),
         reference_name="compute_views alone", repeat=41,
         note="(server-side callback: all views + data push)"),
    Case("explore slider update, fold jump (u_s = 0.3)", _mover(N_SHAPED),
         reference=_model_only(N_SHAPED), reference_name="compute_views alone", repeat=41),
    Case("explore V0_hat slider update (steady part cached)", _mover(1.5, "V0_hat", 2.0, 8.0),
         repeat=41),
]


def _spread(ms: list[float]) -> str:
    q = statistics.quantiles(ms, n=10)
    q1, _, q3 = statistics.quantiles(ms, n=4)
    return (f"median {statistics.median(ms):7.2f} ms  quartiles {q1:6.2f}-{q3:6.2f}  "
            f"p90 {q[8]:6.2f}  max {max(ms):6.2f}  (n = {len(ms)})")


def server_side(n: int = 200) -> None:
    for label, u_ws, field, lo, hi in (
            ("t_wsw, base set", 1.5, "t_wsw", 1.8, 2.2),
            ("t_wsw, fold jump, u_s = 0.3", N_SHAPED, "t_wsw", 1.8, 2.2),
            ("V0_hat (steady cached)", 1.5, "V0_hat", 2.0, 8.0)):
        move = _mover(u_ws, field, lo, hi)
        move()
        ms, cpu = [], []
        for _ in range(n):
            t0, c0 = time.perf_counter(), time.process_time()
            move()
            ms.append((time.perf_counter() - t0) * 1e3)
            cpu.append((time.process_time() - c0) * 1e3)
        print(f"server callback, {label:30s} wall {_spread(ms)}")
        print(f"{'':47s} CPU  {_spread(cpu)}")


_HOOK = """() => {
  const src = Bokeh.documents[0].get_model_by_name('steady_curve');
  window._sb = {t0: 0, data: [], paint: []};
  document.addEventListener('keydown', () => { window._sb.t0 = performance.now(); }, true);
  src.change.connect(() => {
    const t0 = window._sb.t0;
    window._sb.data.push(performance.now() - t0);
    requestAnimationFrame(() => requestAnimationFrame(
      () => window._sb.paint.push(performance.now() - t0)));
  });
}"""


def browser(n: int = 60) -> None:
    """Key presses alternating right/left on the u_ws slider (every view changes)."""
    chromium = "/usr/bin/chromium"
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        print("browser timing skipped: playwright is not installed")
        return
    if not os.path.exists(chromium):
        print("browser timing skipped: no /usr/bin/chromium")
        return
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    proc = subprocess.Popen([sys.executable, "-m", "softbond", "explore", "--port", str(port),
                             "--no-browser"], stderr=subprocess.DEVNULL)
    url = f"http://127.0.0.1:{port}/explore"
    try:
        for _ in range(120):
            try:
                urllib.request.urlopen(url, timeout=5).close()
                break
            except OSError:
                time.sleep(0.5)
        args = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                "--disable-background-networking", "--disable-component-update",
                "--disable-sync"]
        with sync_playwright() as p, tempfile.TemporaryDirectory() as profile:
            ctx = p.chromium.launch_persistent_context(profile, executable_path=chromium,
                                                       headless=True, args=args,
                                                       viewport={"width": 1600, "height": 1000})
            pg = ctx.new_page()
            pg.goto(url)
            pg.wait_for_function("() => window.Bokeh && Bokeh.documents.length && Bokeh."
                                 "documents[0].get_model_by_name('steady_curve')?.data.V_hat"
                                 ".length > 0", timeout=60_000)
            pg.evaluate(_HOOK)
            pg.locator(".sb-slider-u_ws .noUi-handle").focus()
            for i in range(n):
                pg.keyboard.press("ArrowRight" if i % 2 == 0 else "ArrowLeft")
                pg.wait_for_function(f"() => window._sb.paint.length > {i}", timeout=20_000)
                time.sleep(0.05)
            data = pg.evaluate("() => window._sb.data")
            paint = pg.evaluate("() => window._sb.paint")
            ctx.close()
    finally:
        proc.terminate()
        proc.wait(timeout=15)
    print(f"browser, key press to new data    {_spread(data)}")
    print(f"browser, key press to next frame  {_spread(paint)}")


if __name__ == "__main__":
    print(f"load: {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} {os.getloadavg()[2]:.2f} "
          f"on {os.cpu_count()} cores; {time.strftime('%Y-%m-%d %H:%M:%S')}")
    server_side()
    browser()
