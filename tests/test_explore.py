"""The explorer without a browser: its views, files, page logic and command.

References by independent routes: the steady law from a direct call of
the library at the slider's value; the age density integrated by the
trapezoidal rule against the closed-form bond fractions; the block's law
dσ̂/dt̂ = −V̂c on the shown relaxation; the fold's V̂_c against the
relaxation's own jump; the full model against the quasi-steady limit.
"""

from __future__ import annotations

import io
import math

import numpy as np
import pytest

import softbond as sb
from softbond.explore import _model as m

from clitools import run_cli

N_SHAPED = 1 / 0.3  # u_ws giving u_s = 0.3: the base set's σ̂0 is N-shaped (docs/model.md)


def _values(**changes):
    return {**{f.name: f.default for f in m.FIELDS}, **changes}


# -- the model layer ---------------------------------------------------------------------------
def test_age_density_integrates_to_the_bond_fractions():
    for vb in (0.05, 1.0, 5.0, 40.0):
        inp = m.build_inputs(_values(u_ws=N_SHAPED, V_bonds=vb))
        v = m.compute_views(inp)
        a = v.curves["age"]
        st = sb.steady_state(vb, inp.params)
        assert np.trapezoid(a["n_weak"], a["a_hat"]) == pytest.approx(float(st.weak_bonds),
                                                                      rel=2e-4)
        assert np.trapezoid(a["n_strong"], a["a_hat"]) == pytest.approx(
            float(st.strong_bonds), rel=2e-4, abs=1e-12)


@pytest.mark.filterwarnings("error")
def test_far_ages_do_not_warn_in_the_server_log():
    """Regression: probing the survival at ages up to 1e6 overflowed exp (a
    RuntimeWarning per update) for t_wsw = inf and for fast sliding."""
    for ch in ({"t_wsw": math.inf}, {"V_bonds": 1e3}):
        inp = m.build_inputs(_values(**ch))
        a = m.compute_views(inp).curves["age"]
        st = sb.steady_state(inp.V_bonds, inp.params)
        total = np.trapezoid(a["n_weak"] + a["n_strong"], a["a_hat"])
        assert total == pytest.approx(float(st.bonds), rel=1e-4)


def test_shown_relaxation_obeys_the_block_law():
    """σ̂0 − σ̂c(t̂) = ∫0^t̂ V̂c dt̂ (Eq 44, dσ̂c/dt̂ = −V̂c), by the trapezoidal rule over
    the shown columns, through a fold's jump too."""
    for u_ws in (1.5, N_SHAPED):
        v = m.compute_views(m.build_inputs(_values(u_ws=u_ws)))
        r = v.curves["relax"]
        t, s, vel = r["t_hat"], r["sigma_hat"], r["V_hat"]
        crept = np.concatenate([[0.0], np.cumsum(0.5 * (vel[1:] + vel[:-1]) * np.diff(t))])
        assert np.max(np.abs(s[0] - s - crept)) < 2e-3 * s[0]


def test_fold_matches_the_relaxation_jump_and_the_steady_law():
    inp = m.build_inputs(_values(u_ws=N_SHAPED))
    v = m.compute_views(inp)
    fb, fc = v.marks["folds"]["V_b"], v.marks["folds"]["V_c"]
    assert fb.size == 1 and fc[0] < fb[0]
    p = inp.params
    assert float(sb.steady_stress(fc[0], p)) == pytest.approx(float(sb.steady_stress(fb[0], p)),
                                                              rel=1e-10)
    assert float(sb.steady_stress_slope(fb[0], p)) == pytest.approx(0.0, abs=1e-7)
    r, jumps = m.relaxation_with_folds(inp.V0_hat, p)
    if m.RELAX_JUMPS:
        assert len(jumps) == 1
        assert jumps[0].V_after == pytest.approx(fc[0], rel=1e-8)
        assert v.marks["jumps"]["t_hat"][0] == pytest.approx(jumps[0].t_hat, rel=1e-12)
    else:
        assert r.event == "impasse"


def test_views_csv_holds_the_shown_curves_exactly():
    v = m.compute_views(m.build_inputs(_values(u_ws=3.0)))
    text = m.views_csv(v)
    import pandas as pd

    df = pd.read_csv(io.StringIO(text), comment="#")
    got = df[(df.view == "steady") & (df.y_name == "sigma_hat")]
    assert np.array_equal(got.x.to_numpy(), v.curves["steady"]["V_hat"])
    assert np.array_equal(got.y.to_numpy(), v.curves["steady"]["sigma_hat"])
    got = df[(df.view == "relax") & (df.y_name == "V_hat")]
    assert np.array_equal(got.y.to_numpy(), v.curves["relax"]["V_hat"])


@pytest.mark.filterwarnings("ignore::softbond.errors.SoftbondWarning")  # molecular estimates
@pytest.mark.parametrize("name", ["base", "gelatin-5pct", "weak"])
def test_toml_reloads_to_the_same_parameters(tmp_path, name):
    e = sb.experiment(name)
    vals = _values(**{**e.params.to_dict(), "u_ws": 2.25}, V0_hat=e.V0_hat or 5.0)
    inp = m.build_inputs(vals, system=e.system, name=name)
    f = tmp_path / "p.toml"
    f.write_text(m.inputs_toml(inp))
    back = sb.load_config(f)
    assert back.params == inp.params
    assert back.V0_hat == pytest.approx(inp.V0_hat, rel=4e-16)
    if e.system is not None:
        assert (back.system.sigma_star, back.system.V_star, back.system.K_b) == (
            e.system.sigma_star, e.system.V_star, e.system.K_b)


@pytest.mark.parametrize(("field", "value", "word"), [
    ("u_ws", -1.0, "u_ws"), ("gamma_hat", -0.5, "gamma_hat"), ("t_wsw", math.nan, "t_wsw"),
    ("V0_hat", 0.0, "V0_hat"), ("kappa", math.inf, "kappa"), ("tau_ws", True, "tau_ws")])
def test_bad_inputs_name_the_field(field, value, word):
    with pytest.raises(sb.ParameterError, match=word):
        m.build_inputs(_values(**{field: value}))


def test_bad_lists():
    with pytest.raises(sb.ParameterError, match="quoted times"):
        m.parse_list("1, x", "quoted times")
    with pytest.raises(sb.ParameterError, match="fractions"):
        m.build_inputs(_values(), fractions=(0.5, 1.5))


# -- the page, without a server -----------------------------------------------------------------
@pytest.fixture
def page():
    pytest.importorskip("panel")
    from softbond.explore._app import Explorer

    return Explorer("base")


def test_moving_a_slider_changes_the_curve_to_the_library_call(page):
    before = page.src["steady"].data["sigma_hat"].copy()
    page.sliders["u_ws"].value = math.log10(4.0)
    assert page.boxes["u_ws"].value == "4"
    d = page.src["steady"].data
    assert not np.array_equal(before, d["sigma_hat"])
    ref = sb.steady_stress(d["V_hat"], sb.StrongBondParams(u_ws=4.0))
    assert np.array_equal(d["sigma_hat"], ref)
    r = sb.relax(5.0, sb.StrongBondParams(u_ws=4.0), n=400)
    assert np.allclose(page.src["relax"].data["sigma_hat"], r.sigma_hat, rtol=1e-12, atol=0)


def test_bad_value_shows_a_message_and_keeps_the_last_curve(page):
    before = page.src["steady"].data["sigma_hat"].copy()
    page.boxes["gamma_hat"].value = "-1"
    assert page.message.visible and "gamma_hat" in page.message.object
    assert np.array_equal(page.src["steady"].data["sigma_hat"], before)
    page.boxes["gamma_hat"].value = "abc"
    assert "not a number" in page.message.object
    page.boxes["gamma_hat"].value = "0.2"
    assert not page.message.visible
    assert page.views.inputs.params.gamma_hat == 0.2
    page.times.value = "1, two"
    assert page.message.visible and "quoted times" in page.message.object


def test_box_beyond_the_slider_is_used_as_typed(page):
    page.boxes["u_ws"].value = "5000"          # the slider ends at 1000; the library accepts it
    assert not page.message.visible
    assert page.views.inputs.params.u_ws == 5000.0
    assert page.sliders["u_ws"].value == page.sliders["u_ws"].end


def test_physical_preset_shows_scales(page):
    page.preset.value = "gelatin-5pct"
    assert "σ* = 1.77 kPa" in page.units.object
    e = sb.experiment("gelatin-5pct")
    assert page.views.inputs.params == e.params
    labels = {lab: (val, unit) for lab, val, unit in page.views.numbers}
    assert labels["σ0 = σ̂0 σ*"][1] == "Pa"
    assert labels["σ0 = σ̂0 σ*"][0] == pytest.approx(
        float(sb.steady_stress(e.V0_hat, e.params)) * 1770.0, rel=1e-9)


@pytest.mark.slow
def test_full_model_stop_approaches_the_quasi_steady_curve(page):
    page.sliders["kappa"].value = -3.0          # κ = 1e-3: within ~1 % of σ̂0 (README)
    th = page.run_full_model()
    th.join(120)
    assert not th.is_alive()
    t, sig = page.src["full"].data["t"], page.src["full"].data["sigma_hat"]
    assert t.size > 10, page.full_status.object
    r, _ = m.relaxation_with_folds(5.0, sb.StrongBondParams())
    ref = r.sigma_at(t)
    assert np.max(np.abs(sig - ref)) < 0.02 * r.sigma0_hat


@pytest.mark.slow
def test_full_model_slide_hold_slide_shows_aging(page):
    """Static friction after a hold exceeds the steady stress and grows with the hold
    (bonds age and turn strong); the page shows the library's series."""
    page.boxes["kappa"].value = "0.1"
    page.boxes["V0_hat"].value = "1"
    page.full_kind.value = "slide-hold-slide"
    th = page.run_full_model()
    th.join(120)
    d, ref = page.src["full"].data, page.src["full_ref"].data
    assert d["t"].size == 4, page.full_status.object
    sigma0 = float(sb.steady_stress(1.0, sb.StrongBondParams()))
    assert np.all(ref["sigma_hat"] == sigma0)
    assert np.all(d["sigma_hat"] > sigma0) and np.all(np.diff(d["sigma_hat"]) >= 0)


def test_moving_a_slider_cancels_the_full_model(page):
    page.sliders["kappa"].value = -4.0          # κ = 1e-4: a long run
    th = page.run_full_model()
    page.sliders["u_w"].value = 0.1
    th.join(30)
    assert not th.is_alive()
    assert page.full_status.object.startswith("Cancelled")
    assert page.src["full"].data["t"].size == 0


# -- the command -------------------------------------------------------------------------------
@pytest.mark.parametrize(("args", "word"), [
    (("--host", "0.0.0.0"), "--allow-remote"), (("--port", "70000"), "port"),
    (("--preset", "nope"), "nope")])
@pytest.mark.slow
def test_cli_refuses(args, word):
    pytest.importorskip("panel")
    r = run_cli("explore", "--no-browser", *args, timeout=60)
    assert r.returncode == 2
    assert r.stderr.startswith("softbond: error:") and word in r.stderr
    assert "Traceback" not in r.stderr


def test_app_is_a_panel_layout_for_notebooks():
    pn = pytest.importorskip("panel")
    import softbond.explore

    layout = softbond.explore.app("weak")
    assert isinstance(layout, pn.layout.Panel) and callable(layout.servable)
    root = layout.get_root()  # the Bokeh model a notebook cell (or an HTML export) shows
    src = root.select_one({"name": "steady_curve"})
    p = sb.preset("weak")
    assert np.array_equal(src.data["sigma_hat"], sb.steady_stress(src.data["V_hat"], p))


# -- issue 27, item 8: who may talk to the server, malformed requests, Ctrl-C ------------------
def test_allowed_origins_are_the_served_hosts_with_its_port():
    from softbond.explore._server import _origin_ok, allowed_hosts

    for bind in ("127.0.0.1", "localhost"):
        ok = allowed_hosts(bind, 5006, False)
        for origin in ("http://127.0.0.1:5006", "http://localhost:5006",
                       "http://LOCALHOST:5006"):
            assert _origin_ok(origin, ok, 5006), (bind, origin)
        # port 80 (no port), another port, another host, junk: refused
        for origin in ("http://127.0.0.1", "http://localhost", "http://127.0.0.1:80",
                       "http://localhost:5007", "http://evil.com:5006", "null", "",
                       "http://127.0.0.1:99999", "file://", "http://[::1"):
            assert not _origin_ok(origin, ok, 5006), (bind, origin)
    assert _origin_ok("http://[::1]:5006", allowed_hosts("::1", 5006, False), 5006)
    remote = allowed_hosts("0.0.0.0", 5006, True)
    assert _origin_ok("http://lab-pc.example.org:5006", remote, 5006)
    assert not _origin_ok("http://lab-pc.example.org:8080", remote, 5006)


def _upgrade(port: int, origin: str | None, protocol: str | None = "bokeh, x",
             key: str = "dGhlIHNhbXBsZSBub25jZQ==", path: str = "/explore/ws") -> int:
    import http.client

    c = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
    headers = {"Connection": "Upgrade", "Upgrade": "websocket", "Sec-WebSocket-Key": key,
               "Sec-WebSocket-Version": "13"}
    if origin is not None:
        headers["Origin"] = origin
    if protocol is not None:
        headers["Sec-WebSocket-Protocol"] = protocol
    c.request("GET", path, headers=headers)
    status = c.getresponse().status
    c.close()
    return status


@pytest.mark.slow
def test_the_server_takes_both_loopback_origins_quietly_refuses_and_exits_130(tmp_path):
    # on the default 127.0.0.1 bind http://localhost:PORT got 403 on its websocket, an
    # Origin of port 80 was accepted, malformed upgrades and ?bokeh-session-id=%00
    # dumped tracebacks (the latter answering 500), and SIGINT exited 0 with no word
    pytest.importorskip("panel")
    import signal
    import socket
    import time
    import urllib.error
    import urllib.request

    from clitools import start_cli

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    proc = start_cli(["explore", "--port", str(port), "--no-browser"], tmp_path)
    try:
        deadline = time.monotonic() + 120
        while True:
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/explore", timeout=5):
                    break
            except OSError:
                assert proc.poll() is None and time.monotonic() < deadline, "no server"
                time.sleep(0.5)
        base = f"http://127.0.0.1:{port}"
        assert _upgrade(port, f"http://127.0.0.1:{port}") == 101
        assert _upgrade(port, f"http://localhost:{port}") == 101
        assert _upgrade(port, "http://127.0.0.1") == 403          # port 80
        assert _upgrade(port, f"http://localhost:{port + 1}") == 403
        assert _upgrade(port, f"http://evil.example:{port}") == 403
        # malformed upgrades: accepted by the websocket handshake, then refused by Bokeh
        # (no subprotocol; a token that is not base64; none at all)
        assert _upgrade(port, base, protocol=None) in (101, 400)
        assert _upgrade(port, base, protocol="bokeh, %%%") in (101, 400)
        assert _upgrade(port, base, protocol="bokeh") in (101, 400)
        for query in ("bokeh-session-id=%00", "bokeh-session-id=%00%00%00%00"):
            with pytest.raises(urllib.error.HTTPError) as info:
                urllib.request.urlopen(f"{base}/explore?{query}", timeout=30)
            assert info.value.code == 400
        req = urllib.request.Request(f"{base}/explore", headers={"Host": f"evil.example:{port}"})
        with pytest.raises(urllib.error.HTTPError) as info:  # a DNS rebinding
            urllib.request.urlopen(req, timeout=30)
        assert info.value.code == 403
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 130, err
    assert "Traceback" not in err, err
    lines = err.splitlines()
    assert lines[-1] == "softbond: interrupted"
    refused = [s for s in lines if s.startswith("softbond explore: refused")]
    # one line for each request but the first two (whose token "x" is then refused too)
    assert len(refused) == 11, err
    assert lines[0].startswith("softbond explore: http://127.0.0.1:")
    assert set(lines) == {lines[0], *refused, lines[-1]}, err
