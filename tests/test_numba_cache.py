"""numba's on-disk cache falls back gracefully (issue 13, item 6).

A read-only install (files owned by root, run by another user) with no
writable HOME: numba cannot cache beside the source nor in the user's cache
directory. softbond then caches in a private temporary directory, or not at
all, with one warning, and every command works, ``--help`` included.

The tests need a non-root user: as root they run the interpreter as
``nobody`` through ``setpriv``; as any other user, directly.
"""

from __future__ import annotations

import os
import shutil
import stat
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

from clitools import script

SRC = Path(__file__).resolve().parents[1] / "src"
NOBODY = 65534


def _as_user() -> list[str]:
    if os.geteuid() != 0:
        return []
    setpriv = shutil.which("setpriv")
    if setpriv is None:
        pytest.skip("running as root without setpriv: cannot test as a non-root user")
    return [setpriv, f"--reuid={NOBODY}", f"--regid={NOBODY}", "--clear-groups"]


@pytest.fixture(scope="module")
def install():
    """A read-only copy of the package (root-owned, or mode a-w) in a world-readable place."""
    root = Path(tempfile.mkdtemp(prefix="softbond-ro-"))
    try:
        shutil.copytree(SRC / "softbond", root / "softbond",
                        ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
        shutil.copy(SRC / "_softbond_cli.py", root)
        for p in [root, *root.rglob("*")]:
            mode = 0o555 if p.is_dir() else 0o444
            p.chmod(mode)
        yield root
    finally:
        for p in [root, *root.rglob("*")]:
            if p.is_dir():
                p.chmod(stat.S_IRWXU)
        shutil.rmtree(root, ignore_errors=True)


@pytest.fixture
def tmpdir_for_user():
    d = Path(tempfile.mkdtemp(prefix="softbond-tmp-"))
    d.chmod(0o777)
    yield d
    shutil.rmtree(d, ignore_errors=True)


def _run(install: Path, tmp: Path, code_or_args: list[str], **env_extra):
    env = {k: v for k, v in os.environ.items()
           if k not in ("NUMBA_CACHE_DIR", "XDG_CACHE_HOME", "PYTHONPATH")}
    env.update(HOME="/nonexistent", TMPDIR=str(tmp), PYTHONPATH=str(install),
               PYTHONDONTWRITEBYTECODE="1", MPLBACKEND="Agg", **env_extra)
    return subprocess.run([*_as_user(), *code_or_args], capture_output=True, text=True,
                          env=env, cwd=tmp, timeout=600)


IMPORT = [sys.executable, "-c", "import softbond; print(softbond.steady_state(2.0).sigma_hat)"]


def _warnings(stderr: str) -> list[str]:
    return [ln for ln in stderr.splitlines() if "SoftbondWarning" in ln or "warning:" in ln]


@pytest.mark.slow
def test_read_only_install_and_no_home_caches_in_a_private_temporary_dir(install,
                                                                          tmpdir_for_user):
    r = _run(install, tmpdir_for_user, IMPORT)
    assert r.returncode == 0, r.stderr
    # the same number as this process computes through the ordinary install
    import softbond

    assert float(r.stdout) == softbond.steady_state(2.0).sigma_hat
    assert len(_warnings(r.stderr)) == 1, r.stderr
    assert "NUMBA_CACHE_DIR" in r.stderr and "Traceback" not in r.stderr
    cache = tmpdir_for_user / f"softbond-numba-{NOBODY if os.geteuid() == 0 else os.getuid()}"
    assert stat.S_IMODE(cache.stat().st_mode) == 0o700
    assert any(cache.rglob("*.nbi"))  # the index files of the cached kernels
    assert not any(install.rglob("__pycache__"))
    again = _run(install, tmpdir_for_user, IMPORT)  # reuses the cache: still one warning
    assert again.returncode == 0 and again.stdout == r.stdout
    assert len(_warnings(again.stderr)) == 1, again.stderr


@pytest.mark.slow
def test_no_usable_cache_at_all_still_runs_every_command(install, tmpdir_for_user):
    """The temporary directory belongs to someone else: no cache, one warning."""
    uid = NOBODY if os.geteuid() == 0 else os.getuid()
    squatted = tmpdir_for_user / f"softbond-numba-{uid}"
    squatted.mkdir(mode=0o777)
    squatted.chmod(0o777)  # writable by others: never trusted
    for args in (IMPORT, [script(), "--help"], [script(), "steady", "--v", "1.5"]):
        r = _run(install, tmpdir_for_user, args)
        assert r.returncode == 0, r.stderr
        assert "Traceback" not in r.stderr
        assert len(_warnings(r.stderr)) == 1, r.stderr
        assert "not kept between runs" in r.stderr
    assert list(squatted.iterdir()) == []


@pytest.mark.slow
def test_an_unwritable_numba_cache_dir_falls_back_too(install, tmpdir_for_user):
    r = _run(install, tmpdir_for_user, IMPORT, NUMBA_CACHE_DIR="/proc/no-such-place")
    assert r.returncode == 0, r.stderr
    assert len(_warnings(r.stderr)) == 1, r.stderr
