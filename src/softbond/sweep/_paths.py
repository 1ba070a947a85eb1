"""An output never replaces an input: the sweep command's file check.

NOTE for the coordinator: the ``cliguard`` branch writes one checker for
every command ("an output never replaces an input or another output, by
the same path, a hard link or a symbolic link"); this is the sweep's
stand-in until it lands, to be replaced by it.
"""

from __future__ import annotations

import os
from collections.abc import Mapping

from ..errors import ParameterError


def _identity(path: str | os.PathLike[str]) -> tuple[str, object]:
    """What a path names: its (device, inode) if it exists, else its resolved path."""
    try:
        st = os.stat(path)  # follows symbolic links
    except OSError:
        return "path", os.path.realpath(path)
    return "inode", (st.st_dev, st.st_ino)


def check_distinct_files(inputs: Mapping[str, str | os.PathLike[str] | None],
                         outputs: Mapping[str, str | os.PathLike[str] | None]) -> None:
    """Refuse outputs that are an input or another output (same path, link or symlink).

    Parameters
    ----------
    inputs, outputs : mapping
        What each path is called in messages (``"SPEC.toml"``, ``"--out"``)
        -> the path (None: not given).

    Raises
    ------
    ParameterError
        Naming both and saying that an output never replaces an input.
    """
    seen: dict[tuple[str, object], str] = {}
    for what, path in inputs.items():
        if path is not None:
            seen.setdefault(_identity(path), what)
            seen.setdefault(("path", os.path.realpath(path)), what)
    for what, path in outputs.items():
        if path is None:
            continue
        keys = {_identity(path), ("path", os.path.realpath(path))}
        for key in keys:
            if key in seen:
                other = seen[key]
                kind = "an input" if other in inputs else "another output"
                raise ParameterError(f"{what}: {os.fspath(path)!r} is the same file as "
                                     f"{other} (an output never replaces {kind})")
        for key in keys:
            seen[key] = what
