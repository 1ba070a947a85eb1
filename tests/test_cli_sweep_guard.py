"""`softbond sweep` refuses, before any work, what would destroy input or never end.

Issue 13: the spec as its own --out (same path, hard link, symbolic link),
sweeps of 1e9-1e10 points, a port beyond 65535, --timeout 1e308; and a
cluster whose every worker is gone stops after a bounded wait, keeping its
chunks.
"""

from __future__ import annotations

import json
import os
import signal
import time
from pathlib import Path

import pytest

from test_cli_sweep import _start, _stop, _wait_for_chunks, _write_spec, loopback_cluster

from clitools import run_cli, script

SPEC = "[grid]\nu_w = [1.0, 2.0]\n[quantities.steady]\nV_hat = [1.0]\n"


def _files(root: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(root.iterdir()) if p.is_file()}


@pytest.mark.parametrize("link", ["same path", "hard link", "symbolic link", "./ path"])
def test_spec_as_its_own_output_is_refused(tmp_path, link):
    spec = tmp_path / "s.toml"
    spec.write_text(SPEC)
    out = {"same path": "s.toml", "./ path": "./s.toml", "hard link": "h.toml",
           "symbolic link": "l.toml"}[link]
    if link == "hard link":
        os.link(spec, tmp_path / out)
    elif link == "symbolic link":
        os.symlink("s.toml", tmp_path / out)
    before = _files(tmp_path)
    r = run_cli("sweep", "s.toml", "--out", out, cwd=tmp_path, timeout=60)
    assert r.returncode == 2, r.stderr
    assert "an output never replaces an input" in r.stderr and "Traceback" not in r.stderr
    assert _files(tmp_path) == before
    assert not (tmp_path / f"{out}.parts").exists()


def test_plot_onto_the_output_is_refused(tmp_path):
    (tmp_path / "s.toml").write_text(SPEC)
    r = run_cli("sweep", "s.toml", "--out", "x.png", "--plot", "x.png", cwd=tmp_path,
                timeout=60)
    assert r.returncode == 2 and "another output" in r.stderr, r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml"]


@pytest.mark.parametrize("grid, words", [
    # 1e10 points of the cheapest quantity: refused on the point count
    ("u_w = { log = [0.1, 10.0, 100000] }\nt_wsw = { linear = [1.5, 3.0, 100000] }",
     "1e+10 points"),
    # 1e9 points
    ("u_w = { log = [0.1, 10.0, 10000] }\nt_wsw = { linear = [1.5, 3.0, 100000] }",
     "1e+09 points"),
])
@pytest.mark.slow
def test_huge_sweeps_are_refused_naming_the_estimate_and_the_option(tmp_path, grid, words):
    (tmp_path / "s.toml").write_text(f"[grid]\n{grid}\n[quantities.steady]\nV_hat = [1.0]\n")
    t0 = time.monotonic()
    r = run_cli("sweep", "s.toml", "--out", "o.nc", cwd=tmp_path, timeout=120)
    assert r.returncode == 2, r.stderr
    assert words in r.stderr and "--allow-long" in r.stderr and " h of CPU time" in r.stderr
    assert "Traceback" not in r.stderr
    assert time.monotonic() - t0 < 60
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml"]


def test_an_hour_of_relaxations_is_refused(tmp_path):
    """4e6 relaxation paths: under the 1e7 points allowed, but about 1.2 CPU hours
    at the estimate's 1.1 ms each (0.5-1 ms measured)."""
    (tmp_path / "s.toml").write_text(
        "[fixed]\nV0 = 2.0\n[grid]\nu_w = { log = [0.5, 2.0, 2000] }\n"
        "t_wsw = { linear = [1.5, 3.0, 2000] }\n[quantities.relaxation]\ntimes = [1.0]\n")
    r = run_cli("sweep", "s.toml", "--out", "o.nc", cwd=tmp_path, timeout=120)
    assert r.returncode == 2 and "--allow-long" in r.stderr, r.stderr
    assert "4e+06 points" in r.stderr


@pytest.mark.parametrize("extra, words", [
    (["--scheduler", "tcp://127.0.0.1:99999999999999999999"], "not a TCP port"),
    (["--scheduler", "tcp://127.0.0.1:0"], "not a TCP port"),
    (["--scheduler", "tcp://127.0.0.1:9", "--timeout", "1e308"], "--timeout must be at most"),
    (["--worker-wait", "1e308"], "--worker-wait must be at most"),
])
def test_bad_cluster_options_are_refused_at_once(tmp_path, extra, words):
    (tmp_path / "s.toml").write_text(SPEC)
    t0 = time.monotonic()
    r = run_cli("sweep", "s.toml", "--out", "o.nc", *extra, cwd=tmp_path, timeout=60)
    assert r.returncode == 2 and words in r.stderr, r.stderr
    assert "Traceback" not in r.stderr and "sweep" not in r.stderr.split("error")[0]
    assert time.monotonic() - t0 < 30
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml"]


@pytest.mark.slow
def test_every_worker_of_an_external_cluster_gone(tmp_path):
    """Kill both workers mid-sweep: the sweep stops after --worker-wait, chunks kept."""
    spec = _write_spec(tmp_path, nv=12)
    parts = tmp_path / "g.nc.parts"
    with loopback_cluster(tmp_path) as (address, workers):
        cli = _start([script(), "sweep", str(spec), "--out", str(tmp_path / "g.nc"),
                      "--scheduler", address, "--worker-wait", "3", "--no-progress"],
                     tmp_path / "cli.log", tmp_path)
        try:
            _wait_for_chunks(parts, 2, cli)
            for w in workers:
                os.killpg(w.pid, signal.SIGKILL)
            for w in workers:
                w.wait(10)
            t_kill = time.monotonic()
            cli.wait(90)
            waited = time.monotonic() - t_kill
        finally:
            _stop(cli)
    log = (tmp_path / "cli.log").read_text()
    assert cli.returncode == 2, log
    assert "no worker for 3 s" in log and "run the same command again" in log, log
    assert "Traceback" not in log
    assert waited < 60
    saved = list(parts.glob("chunk-*.npz"))
    assert len(saved) >= 2
    man = json.loads((parts / "manifest.json").read_text())
    assert man["runs"][-1]["status"] == "failed"
    assert set(man["chunks"]) == {p.stem.removeprefix("chunk-").lstrip("0") or "0"
                                  for p in saved}
