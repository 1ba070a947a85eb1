"""SIGTERM and SIGHUP end every command as Ctrl-C does (issue 13, item 7).

A batch scheduler stops a job with SIGTERM, a closed terminal sends SIGHUP:
the command exits 128 + the signal number (143, 129) with one line and no
traceback, outputs are complete or untouched, a sweep's manifest says
"interrupted" (not "running"), and nothing warns of leaked semaphores.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
from pathlib import Path

import pytest

from clitools import cpu_seconds, start_cli, wait_for

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")

SENTINEL = b"earlier results, not to be damaged\n"
BIG_STEADY = ["steady", "--v-range", "1e-3", "1e3", "2000000", "--out", "o.csv"]
SIGNALS = [(signal.SIGTERM, 143, "softbond: terminated by SIGTERM"),
           (signal.SIGHUP, 129, "softbond: terminated by SIGHUP")]




def _signal(proc: subprocess.Popen, sig: int, group: bool = False) -> tuple[str, str]:
    if group:
        os.killpg(proc.pid, sig)
    else:
        proc.send_signal(sig)
    try:
        return proc.communicate(timeout=90)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL) if group else proc.kill()
            proc.wait()


@pytest.mark.parametrize("sig, status, line", SIGNALS)
@pytest.mark.slow
def test_signal_mid_computation_keeps_the_old_output(tmp_path, sig, status, line):
    old = tmp_path / "o.csv"
    old.write_bytes(SENTINEL)
    proc = start_cli(BIG_STEADY, tmp_path)
    wait_for(proc, lambda: cpu_seconds(proc.pid) >= 2.0, "2 s of CPU time")
    out, err = _signal(proc, sig)
    assert proc.returncode == status, err
    assert err == line + "\n" and out == ""
    assert old.read_bytes() == SENTINEL
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o.csv"]  # no temporary file


@pytest.mark.slow
def test_an_ignored_sighup_stays_ignored(tmp_path):
    # under nohup SIGHUP is ignored; the program must not turn it into an interrupt
    # (found when the suite itself ran under nohup: the 129 tests above got 0)
    def nohup():
        signal.signal(signal.SIGHUP, signal.SIG_IGN)

    small = ["steady", "--v-range", "1e-3", "1e3", "400000", "--out", "o.csv"]
    proc = start_cli(small, tmp_path, preexec_fn=nohup)
    # (0.5 s of CPU: past the handlers' installation, well before the end)
    wait_for(proc, lambda: cpu_seconds(proc.pid) >= 0.5, "0.5 s of CPU time")
    proc.send_signal(signal.SIGHUP)
    _out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    assert len((tmp_path / "o.csv").read_text().splitlines()) == 400_001


@pytest.mark.parametrize("sig, status, line", SIGNALS[:1])
def test_signal_during_import(tmp_path, sig, status, line):
    proc = start_cli(BIG_STEADY, tmp_path)
    wait_for(proc, lambda: "_multiarray_umath" in Path(f"/proc/{proc.pid}/maps").read_text(),
              "numpy imported")
    _, err = _signal(proc, sig)
    assert proc.returncode == status and err == line + "\n", err
    assert list(tmp_path.iterdir()) == []


SWEEP = """
preset = "base"
[sweep]
chunk_size = 4
[grid]
V0 = { log = [0.5, 8.0, 40] }
t_wsw = { linear = [1.5, 3.0, 10] }
[quantities.relaxation]
times = [1.0, 5.0]
"""


@pytest.mark.parametrize("sig, status, line", SIGNALS)
@pytest.mark.slow
def test_signal_to_a_sweeps_process_group(tmp_path, sig, status, line):
    """As a batch scheduler does: the signal to the command and its LocalCluster."""
    (tmp_path / "s.toml").write_text(SWEEP)
    parts = tmp_path / "o.nc.parts"
    proc = start_cli(["sweep", "s.toml", "--out", "o.nc", "--workers", "2", "--no-progress"],
                  tmp_path, start_new_session=True)
    wait_for(proc, lambda: (parts / "log.jsonl").exists()
              and len((parts / "log.jsonl").read_text().splitlines()) >= 3, "3 chunks")
    _, err = _signal(proc, sig, group=True)
    assert proc.returncode == status, err
    assert "Traceback" not in err and "leaked" not in err, err
    assert err.splitlines()[-1] == line
    assert "run the same command again to continue" in err
    man = json.loads((parts / "manifest.json").read_text())
    assert man["runs"][-1]["status"] == "interrupted"
    assert not (tmp_path / "o.nc").exists()


def test_a_signal_that_breaks_an_extension_import_is_that_signal(monkeypatch, capsys):
    # seen in a `pytest -n 2` run under load: SIGTERM while numpy's C code imported
    # datetime came back as "ImportError: PyCapsule_Import could not import module
    # datetime" (caused by the handler's KeyboardInterrupt) and a traceback
    import builtins

    import _softbond_cli

    real_import = builtins.__import__

    def broken(name, *args, **kwargs):
        if name == "softbond.cli":
            try:
                raise _softbond_cli.interrupt(signal.SIGTERM)
            except KeyboardInterrupt as exc:
                raise ImportError('PyCapsule_Import could not import module "datetime"') \
                    from exc
        return real_import(name, *args, **kwargs)

    import warnings

    monkeypatch.setattr(warnings, "showwarning", warnings.showwarning)  # run() sets it

    def run_with(importer) -> int:
        """The console script with *importer* as __import__; its exit status."""
        saved = {s: signal.getsignal(s) for s in _softbond_cli.SIGNALS}  # run() ignores them
        monkeypatch.setattr(builtins, "__import__", importer)
        try:
            with pytest.raises(SystemExit) as info:
                _softbond_cli.run()
        finally:
            monkeypatch.setattr(builtins, "__import__", real_import)
            for s, handler in saved.items():
                signal.signal(s, handler)
        return info.value.code

    assert run_with(broken) == 143
    assert capsys.readouterr().err == "softbond: terminated by SIGTERM\n"
    # numpy re-raises it as its own ImportError from one that C code made, with no
    # trace of the interrupt: the handler's record of the signal says what it was
    def replaced(name, *args, **kwargs):
        if name == "softbond.cli":
            _softbond_cli._received = signal.SIGHUP  # what _on_signal records
            raise ImportError('Importing the numpy C-extensions failed. ... "datetime"')
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(_softbond_cli, "_received", 0)
    assert run_with(replaced) == 129
    assert capsys.readouterr().err == "softbond: terminated by SIGHUP\n"
    # an import error of another cause, with no signal received, is not an interrupt
    assert _softbond_cli._interrupt_behind(ImportError("no module named x")) is None


def test_a_signal_while_figures_forks_is_held_and_raised_after():
    """A Ctrl-C that arrived inside the fork of figures' second process (in
    Python's at-fork handlers, whose exceptions are ignored) was lost: the run
    went on to write every figure (exit 0). The fork now runs with the signals
    held; one sent meanwhile reaches the program's handler as soon as the fork
    is done (here, as under pytest-xdist, with other threads in the process)."""
    from softbond.cli.figures import _signals_deferred

    seen = []

    def handler(signum, frame):
        seen.append(signum)
        raise KeyboardInterrupt

    old = signal.signal(signal.SIGINT, handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            with _signals_deferred():
                os.kill(os.getpid(), signal.SIGINT)
                inside = list(seen)   # not delivered while held
        assert inside == [] and seen == [signal.SIGINT]
        assert signal.getsignal(signal.SIGINT) is handler  # restored
    finally:
        signal.signal(signal.SIGINT, old)
