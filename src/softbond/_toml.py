"""Reading the package's TOML files (parameters, protocols, sweep specs).

One place for the file-level errors, so every reader names the file the
same way: a missing or unreadable file, a file that is not UTF-8 text, and
text that is not valid TOML are each a :class:`~softbond.errors.ConfigError`
that starts with the file's name.
"""

from __future__ import annotations

import os
import tomllib
from pathlib import Path
from typing import Any

from .errors import ConfigError

__all__ = ["loads", "read_text"]


def read_text(path: str | os.PathLike[str], what: str) -> str:
    """The UTF-8 text of *path*; *what* names the kind of file in messages
    ("parameter file", "protocol file", "spec file")."""
    source = os.fspath(path)
    try:
        raw = Path(path).read_bytes()
    except FileNotFoundError:
        raise ConfigError(f"{source}: cannot read {what} (no such {what})") from None
    except OSError as exc:
        raise ConfigError(f"{source}: cannot read {what}: {exc.strerror or exc}") from None
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        raise ConfigError(f"{source}: not a UTF-8 text file") from None


def loads(text: str, source: str) -> dict[str, Any]:
    """Parse TOML *text*; a syntax error names *source*."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{source}: not valid TOML: {exc}") from None
