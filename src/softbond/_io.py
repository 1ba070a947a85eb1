"""Output files that are never half-written.

:func:`atomic_write` writes to a temporary file beside the target and renames
it into place only when the block finishes without an exception, so an error
or Ctrl-C leaves either the old file untouched or no file at all.

The temporary file is created with the permissions a new file would get
(``0o666`` less the umask), or those of the file it replaces. A symbolic link
is followed (the file it points to is replaced, the link stays), and a target
that exists but is not a regular file (``/dev/stdout``, a named pipe) is
written in place, since it cannot be renamed onto.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import stat
from collections.abc import Iterator
from pathlib import Path
from typing import IO

__all__ = ["atomic_path", "atomic_write"]


def _create_temp(target: Path, made: list[Path]) -> Path:
    """Create an empty hidden file beside *target*; its path is appended to
    *made* just before it is created, so that an interruption at any point
    leaves the caller a name to remove."""
    try:
        mode: int | None = stat.S_IMODE(target.stat().st_mode)
    except OSError:
        mode = None  # a new file: 0o666 less the umask, as open() gives
    for _ in range(100):
        tmp = target.parent / f".{target.name}.{secrets.token_hex(4)}.tmp{target.suffix}"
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
