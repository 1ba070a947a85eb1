"""``softbond sweep``: the command, a real cluster on loopback, worker loss, resumption.

Every process started here binds to 127.0.0.1 only and is stopped in a
``finally`` block (its whole process group, SIGKILL after a grace period).
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("distributed")

from softbond import sweep as sw

from clitools import run_cli, script

LOOPBACK = "127.0.0.1"

SLOW_SPEC = """
preset = "base"
[sweep]
title = "relaxations, small chunks"
chunk_size = 4

[grid]
V0 = {{ log = [0.5, 8.0, {nv} ] }}
t_wsw = {{ linear = [1.5, 3.0, 10] }}

[quantities.relaxation]
times = [1.0, 5.0]
fractions = [0.5]
"""


def _write_spec(tmp_path: Path, nv: int = 12, name: str = "spec.toml") -> Path:
    p = tmp_path / name
    p.write_text(SLOW_SPEC.format(nv=nv))
    return p


def _bin(name: str) -> str:
    return str(Path(script()).parent / name)


def _env():
    return dict(os.environ, MPLBACKEND="Agg", PYTHONUNBUFFERED="1")


def _start(args, log: Path, cwd: Path) -> subprocess.Popen:
    fh = open(log, "w")  # closed by _stop
    proc = subprocess.Popen(args, stdout=fh, stderr=subprocess.STDOUT, cwd=cwd, env=_env(),
                            start_new_session=True)
    proc._log_fh = fh  # type: ignore[attr-defined]
    return proc


def _stop(proc: subprocess.Popen, grace: float = 5.0) -> None:
    """Stop *proc* and its process group: SIGTERM, then SIGKILL."""
    if proc.poll() is None:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(grace)
        except subprocess.TimeoutExpired:
            pass
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGKILL)  # stragglers in the group
    with contextlib.suppress(subprocess.TimeoutExpired):
        proc.wait(grace)
    proc._log_fh.close()  # type: ignore[attr-defined]


@contextlib.contextmanager
def loopback_cluster(tmp_path: Path, n_workers: int = 2):
    """A ``dask scheduler`` and *n_workers* ``dask worker`` processes on 127.0.0.1."""
    from distributed import Client

    procs: list[subprocess.Popen] = []
    sched_file = tmp_path / "scheduler.json"
    try:
        procs.append(_start([_bin("dask"), "scheduler", "--host", LOOPBACK, "--port", "0",
                             "--no-dashboard", "--scheduler-file", str(sched_file)],
                            tmp_path / "scheduler.log", tmp_path))
        deadline = time.monotonic() + 30
        while not sched_file.exists():
            if time.monotonic() > deadline or procs[0].poll() is not None:
                raise RuntimeError("dask scheduler did not start: "
                                   + (tmp_path / "scheduler.log").read_text())
            time.sleep(0.1)
        time.sleep(0.2)
        address = json.loads(sched_file.read_text())["address"]
        assert address.startswith(f"tcp://{LOOPBACK}:")
        workers = []
        for i in range(n_workers):
            w = _start([_bin("dask"), "worker", address, "--host", LOOPBACK, "--nthreads", "1",
                        "--nworkers", "1", "--no-dashboard", "--death-timeout", "30",
                        "--local-directory", str(tmp_path / f"w{i}")],
                       tmp_path / f"worker{i}.log", tmp_path)
            procs.append(w)
            workers.append(w)
        with Client(address, timeout="30s") as c:
            c.wait_for_workers(n_workers, timeout=60)
            info = c.scheduler_info()["workers"]
            assert all(a.startswith(f"tcp://{LOOPBACK}:") for a in info)
        yield address, workers
    finally:
        for p in reversed(procs):
            _stop(p)


def _reference(spec_path: Path, tmp_path: Path):
    """The same sweep computed in this process, one point after another."""
    return sw.run_sweep(spec_path, tmp_path / "reference.nc")


def _assert_same(a, b):
    assert set(a.data_vars) == set(b.data_vars)
    for name in a.data_vars:
        assert np.array_equal(a[name].values, b[name].values, equal_nan=True), name


def _log_entries(parts: Path) -> list[dict]:
    try:
        lines = (parts / "log.jsonl").read_text().splitlines()
    except FileNotFoundError:
        return []
    out = []
    for line in lines:
        with contextlib.suppress(ValueError):
            out.append(json.loads(line))
    return out


def _wait_for_chunks(parts: Path, n: int, proc: subprocess.Popen, timeout: float = 60):
    deadline = time.monotonic() + timeout
    while len(_log_entries(parts)) < n:
        if proc.poll() is not None:
            raise AssertionError(f"the sweep ended (rc {proc.returncode}) before {n} chunks")
        if time.monotonic() > deadline:
            raise AssertionError(f"fewer than {n} chunks after {timeout} s")
        time.sleep(0.05)


# -- the command -----------------------------------------------------------------
@pytest.mark.slow
def test_local_cluster_sweep_with_plot(tmp_path):
    spec = tmp_path / "s.toml"
    spec.write_text("""
[fixed]
V0 = 5.0
[grid]
u_s = { log = [0.3, 1.0, 6] }
t_wsw = [1.5, 2.0, 3.0]
[quantities.steady]
V_hat = [0.5, 5.0]
outputs = ["sigma_hat", "strong_bonds"]
[quantities.relaxation]
outputs = ["decay_constant", "sigma0_hat"]
[plot]
variable = "strong_bonds"
select = { V_hat = 0.5 }
""")
    r = run_cli("sweep", spec, "--out", tmp_path / "s.nc", "--workers", "2", "--plot",
                tmp_path / "map.png", cwd=tmp_path, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr and "18 points" in r.stderr
    assert "sweep:" in r.stderr  # the progress bar
    assert (tmp_path / "map.png").stat().st_size > 1000
    ds = sw.open_result(tmp_path / "s.nc")
    assert ds.strong_bonds.dims == ("u_s", "t_wsw", "V_hat")
    _assert_same(ds, _reference(spec, tmp_path))


@pytest.mark.slow
def test_reslide_sweep_on_one_worker(tmp_path):
    spec = tmp_path / "r.toml"
    spec.write_text("""
[grid]
kappa = [0.1, 1.0]
[quantities.reslide]
V_hat = 1.0
hold_times_relax = [0.5, 2.0]
reslide_duration = 10.0
dt = 0.2
[plot]
variable = "peak_sigma_hat"
""")
    r = run_cli("sweep", spec, "--out", tmp_path / "r.nc", "--workers", "1", "--plot",
                tmp_path / "map.png", "--no-progress", cwd=tmp_path, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "re-slide: completed 2, solver_error 0" in r.stderr and "Traceback" not in r.stderr
    assert (tmp_path / "map.png").stat().st_size > 1000
    ds = sw.open_result(tmp_path / "r.nc")
    assert ds.peak_sigma_hat.dims == ("kappa", "hold_time")
    _assert_same(ds, _reference(spec, tmp_path))


@pytest.mark.parametrize("spec_text, extra, message", [
    (None, [], "no such spec file"),
    ("[grid]\nu_w = [1.0]\n[quantities.steady]\nV_hat = [0.0]\n", [],
     "quantities.steady.V_hat[0]: must be > 0"),
    ("[grid]\nu_w = {log = [1, 2]}\n[quantities.steady]\nV_hat = [1.0]\n", [],
     "grid.u_w.log: must be [start, stop, num]"),
    ("[grid]\nu_w = [1.0, 2.0]\n[quantities.reslide]\nV_hat = 1.0\nhold_times = [1.0]\n",
     [], "fixed.kappa: missing"),
    ("[grid]\nu_w = [1.0, 2.0]\n[quantities.steady]\nV_hat = [1.0]\n",
     ["--plot", "m.png", "--plot-var", "nope"], "plot.variable: unknown variable"),
    ("[grid]\nu_w = [1.0, 2.0]\n[quantities.steady]\nV_hat = [1.0]\n",
     ["--plot", "m.gif"], "--plot"),
    ("[grid]\nu_w = [1.0, 2.0]\n[quantities.steady]\nV_hat = [1.0]\n",
     ["--scheduler", "nonsense"], "--scheduler"),
    ("[grid]\nu_w = [1.0, 2.0]\n[quantities.steady]\nV_hat = [1.0]\n",
     ["--scheduler", f"tcp://{LOOPBACK}:9", "--workers", "2"], "--workers"),
])
def test_bad_input_exits_2_without_output(tmp_path, spec_text, extra, message):
    spec = tmp_path / "bad.toml"
    if spec_text is not None:
        spec.write_text(spec_text)
    r = run_cli("sweep", spec, "--out", tmp_path / "o.nc", *extra, cwd=tmp_path, timeout=60)
    assert r.returncode == 2, r.stderr
    assert message in r.stderr and "Traceback" not in r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == (["bad.toml"] if spec_text else [])


@pytest.mark.slow
def test_unreachable_scheduler_exits_2(tmp_path):
    spec = tmp_path / "s.toml"
    spec.write_text("[grid]\nu_w = [1.0, 2.0]\n[quantities.steady]\nV_hat = [1.0]\n")
    r = run_cli("sweep", spec, "--out", tmp_path / "o.nc", "--scheduler",
                f"tcp://{LOOPBACK}:9", "--timeout", "2", cwd=tmp_path, timeout=90)
    assert r.returncode == 2 and "cannot connect" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "o.nc").exists()


# -- a real cluster ----------------------------------------------------------------
@pytest.mark.slow
def test_sweep_through_external_scheduler_survives_killing_a_worker(tmp_path):
    """`dask scheduler` + two `dask worker` processes; one is SIGKILLed mid-sweep.

    Both workers are stopped (SIGSTOP) while the chunks saved so far are
    counted and one is killed, so that on a loaded machine (pytest -n 2)
    the sweep cannot run on, or even finish, between the count and the kill.
    """
    spec = _write_spec(tmp_path, nv=40)
    out = tmp_path / "k.nc"
    parts = tmp_path / "k.nc.parts"
    with loopback_cluster(tmp_path) as (address, workers):
        cli = _start([script(), "sweep", str(spec), "--out", str(out), "--scheduler", address,
                      "--keep-parts", "--no-progress"], tmp_path / "cli.log", tmp_path)
        try:
            _wait_for_chunks(parts, 4, cli, timeout=180)
            for w in workers:
                os.killpg(w.pid, signal.SIGSTOP)
            time.sleep(0.5)  # results already on their way to the client are saved
            at_kill = len(_log_entries(parts))
            os.killpg(workers[0].pid, signal.SIGKILL)  # worker and its nanny, mid-sweep
            os.killpg(workers[1].pid, signal.SIGCONT)
            workers[0].wait(10)
            cli.wait(300)
        finally:
            _stop(cli)
        log = (tmp_path / "cli.log").read_text()
        assert cli.returncode == 0, log
    n_chunks = sw.load_spec(spec).n_chunks
    entries = _log_entries(parts)
    chunks = [e["chunk"] for e in entries]
    assert at_kill < n_chunks // 2  # the kill came early: most chunks ran after it
    assert sorted(chunks) == list(range(n_chunks))  # every chunk saved exactly once
    ds = sw.open_result(out)
    _assert_same(ds, _reference(spec, tmp_path))  # every point present, once, correct


@pytest.mark.slow
def test_interrupted_sweep_recomputes_at_most_the_chunks_in_flight(tmp_path):
    # 100 chunks: enough that the sweep is still running when Ctrl-C arrives
    # (with 30 it once finished first on a loaded machine)
    spec = _write_spec(tmp_path, nv=40)
    n_chunks = sw.load_spec(spec).n_chunks
    out = tmp_path / "i.nc"
    parts = tmp_path / "i.nc.parts"
    args = [script(), "sweep", str(spec), "--out", str(out), "--workers", "2", "--keep-parts",
            "--no-progress"]
    cli = _start(args, tmp_path / "cli1.log", tmp_path)
    try:
        _wait_for_chunks(parts, 5, cli)
        os.killpg(cli.pid, signal.SIGINT)  # Ctrl-C as a terminal sends it: the whole group
        cli.wait(60)
    finally:
        _stop(cli)
    log1 = (tmp_path / "cli1.log").read_text()
    assert cli.returncode == 130, log1
    assert "run the same command again" in log1 and "Traceback" not in log1
    assert not out.exists()
    man = json.loads((parts / "manifest.json").read_text())
    first = man["runs"][0]
    assert first["status"] == "interrupted"
    saved_first = {e["chunk"] for e in _log_entries(parts)}
    in_flight = set(first["in_flight"])
    assert len(in_flight) <= 2  # one task per worker thread
    assert not in_flight & saved_first

    r = subprocess.run(args, capture_output=True, text=True, cwd=tmp_path, env=_env(),
                       timeout=120)
    assert r.returncode == 0, r.stderr
    entries = _log_entries(parts)
    run2 = json.loads((parts / "manifest.json").read_text())["runs"][1]["run"]
    second = [e["chunk"] for e in entries if e["run"] == run2]
    recomputed = set(second) & (saved_first | in_flight)
    print(f"interrupt: {len(saved_first)} of {n_chunks} chunks saved, {len(in_flight)} in "
          f"flight; rerun computed {len(second)}, of which recomputed {len(recomputed)}",
          file=sys.stderr)
    assert not set(second) & saved_first  # nothing finished is computed again
    assert recomputed == in_flight  # what was running is computed again, nothing else
    assert sorted(saved_first | set(second)) == list(range(n_chunks))
    assert len(second) == len(set(second))
    _assert_same(sw.open_result(out), _reference(spec, tmp_path))


@pytest.mark.slow
def test_hard_killed_sweep_resumes_without_recomputing_saved_chunks(tmp_path):
    """SIGKILL to the command and its LocalCluster (a killed batch job), then rerun."""
    spec = _write_spec(tmp_path, nv=8)
    n_chunks = sw.load_spec(spec).n_chunks
    out = tmp_path / "h.nc"
    parts = tmp_path / "h.nc.parts"
    args = [script(), "sweep", str(spec), "--out", str(out), "--workers", "2", "--keep-parts",
            "--no-progress"]
    cli = _start(args, tmp_path / "cli1.log", tmp_path)
    try:
        _wait_for_chunks(parts, 4, cli)
        os.killpg(cli.pid, signal.SIGKILL)
        cli.wait(30)
    finally:
        _stop(cli)
    assert not out.exists()
    saved = {int(p.stem.removeprefix("chunk-")) for p in parts.glob("chunk-*.npz")}
    assert 4 <= len(saved) < n_chunks
    # a chunk being written at the kill is a hidden temporary file, never chunk-*.npz
    r = subprocess.run(args, capture_output=True, text=True, cwd=tmp_path, env=_env(),
                       timeout=120)
    assert r.returncode == 0, r.stderr
    runs = json.loads((parts / "manifest.json").read_text())["runs"]
    assert runs[0]["status"] == "running" and runs[1]["status"] == "complete"
    assert runs[1]["reused"] == len(saved)
    second = [e["chunk"] for e in _log_entries(parts) if e["run"] == runs[1]["run"]]
    assert sorted(second) == sorted(set(range(n_chunks)) - saved)
    _assert_same(sw.open_result(out), _reference(spec, tmp_path))
