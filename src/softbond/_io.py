"""Output files that are never half-written.

:func:`atomic_write` writes to a temporary file beside the target and renames
it into place only when the block finishes without an exception, so an error
or Ctrl-C leaves either the old file untouched or no file at all.

The temporary file is created with the permissions a new file would get
(``0o666`` less the umask), or those of the file it replaces. A symbolic link
is followed (the file it points to is replaced, the link stays), and a target
that exists but is not a regular file (``/dev/stdout``, a named pipe) is
written in place, since it cannot be renamed onto.

A temporary file is named ``.NAME.TAG.tmpSUFFIX`` where TAG holds this
host's and this process's identity (:func:`_tag`); a process killed with
SIGKILL cannot remove its own, so the next write to the same file removes
the temporaries of processes of this host that no longer exist
(:func:`remove_stale_temporaries`), and never another live process's.
"""

from __future__ import annotations

import contextlib
import os
import re
import secrets
import socket
import stat
import zlib
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import IO

__all__ = ["atomic_path", "atomic_write", "check_outputs_distinct",
           "remove_stale_temporaries"]


def _host() -> str:
    """Four hex digits of this host's name (temporaries on a shared file system)."""
    return f"{zlib.crc32(socket.gethostname().encode()) & 0xFFFF:04x}"


def _tag() -> str:
    """HOST-PID-RANDOM: whose temporary file it is, and a unique part."""
    return f"{_host()}-{os.getpid()}-{secrets.token_hex(4)}"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, OSError):  # another user's: alive
        return True
    return True


def remove_stale_temporaries(path: str | os.PathLike[str]) -> list[Path]:
    """Remove the temporary files that writers of *path* killed on this host left.

    Only names of the form :func:`atomic_path` gives (``.NAME.HOST-PID-XXXXXXXX.tmpSUFFIX``)
    with this host's HOST and the PID of no running process are removed; returns them.
    """
    target = Path(path)
    pattern = re.compile(re.escape(f".{target.name}.") + r"([0-9a-f]{4})-(\d{1,10})-[0-9a-f]{8}"
                         + re.escape(f".tmp{target.suffix}") + "$")
    removed = []
    try:
        names = os.listdir(target.parent if str(target.parent) else ".")
    except OSError:
        return removed
    host = _host()
    for name in names:
        m = pattern.match(name)
        if m is None or m.group(1) != host or _alive(int(m.group(2))):
            continue
        stale = target.parent / name
        with contextlib.suppress(OSError):
            if stale.is_symlink() or stale.is_file():
                stale.unlink()
                removed.append(stale)
    return removed


def _create_temp(target: Path, made: list[Path]) -> Path:
    """Create an empty hidden file beside *target*; its path is appended to
    *made* just before it is created, so that an interruption at any point
    leaves the caller a name to remove."""
    try:
        mode: int | None = stat.S_IMODE(target.stat().st_mode)
    except OSError:
        mode = None  # a new file: 0o666 less the umask, as open() gives
    for _ in range(100):
        tmp = target.parent / f".{target.name}.{_tag()}.tmp{target.suffix}"
        made.append(tmp)
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        except FileExistsError:  # not ours: never remove it
            made.pop()
            continue
        except OSError as exc:  # name the file asked for, not the temporary one
            made.pop()
            raise OSError(exc.errno, f"cannot write ({exc.strerror})", str(target)) from None
        try:
            if mode is not None:  # the replaced file's mode, not reduced by the umask
                os.fchmod(fd, mode)
        finally:
            os.close(fd)
        return tmp
    raise FileExistsError(f"cannot create a temporary file beside {target}")


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path beside *path*; rename it onto *path* on success.

    For writers that want a file name (matplotlib's ``savefig``, netCDF).
    The temporary file keeps the target's suffix so format detection works.
    On any exception (also KeyboardInterrupt) the temporary file is removed.
    """
    target = Path(os.path.realpath(path)) if os.path.islink(path) else Path(path)
    try:
        st = target.stat()
    except OSError:
        st = None
    if st is not None and not stat.S_ISREG(st.st_mode) and not stat.S_ISDIR(st.st_mode):
        yield target  # a device or pipe: nothing to rename onto
        return
    made: list[Path] = []
    remove_stale_temporaries(target)  # of writers of this file killed before their end
    try:
        tmp = _create_temp(target, made)
        yield tmp
        os.replace(tmp, target)
    except BaseException:
        for p in made:
            with contextlib.suppress(OSError):
                p.unlink()
        raise


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike[str], mode: str = "w",
                 encoding: str | None = "utf-8", newline: str | None = "") -> Iterator[IO]:
    """Open a temporary file for writing; rename it onto *path* on success."""
    with atomic_path(path) as tmp:
        kwargs = {} if "b" in mode else {"encoding": encoding, "newline": newline}
        with open(tmp, mode, **kwargs) as fh:
            yield fh


PathLike = str | os.PathLike[str]


def _identity(path: PathLike) -> tuple[str, tuple[int, int] | None, bool]:
    """(resolved path, (device, inode) if it exists, True if not a regular file)."""
    real = os.path.realpath(os.fspath(path))  # follows symbolic links, also in the parents
    try:
        st = os.stat(real)
    except OSError:
        return os.path.normcase(real), None, False
    return os.path.normcase(real), (st.st_dev, st.st_ino), not stat.S_ISREG(st.st_mode)


def check_outputs_distinct(outputs: Iterable[tuple[str, PathLike | None]],
                           inputs: Iterable[tuple[str, PathLike | None]] = ()) -> None:
    """Refuse, before any work, an output that would replace an input or another output.

    The one place where a command's files are compared. Two names are the
    same file when they resolve to the same path (symbolic links followed,
    in the name and its directories) or, for files that exist, when they
    are the same inode (hard links). Outputs that exist and are not regular
    files (``/dev/null``, ``/dev/stdout``, a pipe) are never replaced
    (:func:`atomic_write` writes them in place) and may repeat.

    Parameters
    ----------
    outputs, inputs : iterable of (label, path or None)
        The label names the option or argument in the message (``"--out"``,
        ``"--plot"``, ``"DATA"``); ``None`` paths (an option not given) are
        skipped.

    Raises
    ------
    ParameterError
        Naming both options and the path.
    """
    from .errors import ParameterError

    seen: list[tuple[str, str, str, tuple[int, int] | None, bool]] = []
    for role, items in (("input", inputs), ("output", outputs)):
        for label, path in items:
            if path is None or not os.fspath(path).strip():
                continue
            real, inode, special = _identity(path)
            if role == "output" and special:
                continue
            for other_role, other_label, other_real, other_inode, _ in seen:
                same = real == other_real or (inode is not None and inode == other_inode)
                if not same:
                    continue
                if other_role == "input":
                    raise ParameterError(
                        f"{label} {os.fspath(path)!r} is the input {other_label}: the output "
                        "would replace it; write the output elsewhere")
                raise ParameterError(
                    f"{label} {os.fspath(path)!r} is also the output {other_label}: one would "
                    "replace the other; give each output its own file")
            seen.append((role, label, real, inode, special))
