"""Run the installed ``softbond`` console script in a subprocess."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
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
