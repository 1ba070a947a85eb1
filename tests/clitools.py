"""Run the installed ``softbond`` console script in a subprocess."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path


def script() -> str:
    cand = Path(sys.executable).parent / "softbond"
    if cand.exists():
        return str(cand)
    found = shutil.which("softbond")
    if not found:
        raise RuntimeError("the softbond console script is not installed (pip install -e .)")
    return found


def run_cli(*args: str, cwd=None, timeout: float = 300, input: str | None = None):
    env = dict(os.environ, MPLBACKEND="Agg")
    return subprocess.run([script(), *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=timeout, env=env, input=input)


def _terminal_signals() -> None:
    """In the child: SIGINT, SIGTERM and SIGHUP as a terminal session gives them
    (the default action), whatever the test run inherited (under ``nohup``
    SIGHUP is ignored, and the program rightly keeps it ignored)."""
    for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(s, signal.SIG_DFL)


def start_cli(args, cwd: Path, *, inherit_signals: bool = False, **kw) -> subprocess.Popen:
    """Start the console script (unbuffered, pipes for stdout and stderr), with the
    signal dispositions of a terminal unless *inherit_signals*."""
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONUNBUFFERED="1")
    if not inherit_signals:
        kw.setdefault("preexec_fn", _terminal_signals)
    return subprocess.Popen([script(), *map(str, args)], cwd=cwd, env=env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, **kw)


def cpu_seconds(pid: int) -> float:
    """User + system CPU time of *pid* so far (Linux /proc)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rpartition(")")[2].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def wait_for(proc: subprocess.Popen, ready, what: str, timeout: float = 120) -> None:
    """Poll *ready()* until true; fail if *proc* ends first or *timeout* s pass."""
    import pytest

    deadline = time.monotonic() + timeout
    while not ready():
        if proc.poll() is not None:
            _, err = proc.communicate()
            pytest.fail(f"ended (status {proc.returncode}) before {what}:\n{err}")
        if time.monotonic() > deadline:
            proc.kill()
            pytest.fail(f"no {what} after {timeout} s")
        time.sleep(0.01)
