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

from ..errors import ConfigError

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
        return raw.decode("utf-8-sig")  # a byte-order mark (Windows editors) is no text
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{source}: not a UTF-8 text file ({exc.reason} at byte "
                          f"{exc.start})") from None


def loads(text: str, source: str) -> dict[str, Any]:
    """Parse TOML *text*; a syntax error names *source*.

    Besides TOML syntax errors, :mod:`tomllib` raises ``ValueError`` for an
    integer of more than 4300 digits (Python's limit on converting strings
    to int) and ``RecursionError`` for arrays or inline tables nested
    about a thousand deep; both are "not valid TOML" here too.
    """
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{source}: not valid TOML: {exc}") from None
    except RecursionError:
        raise ConfigError(f"{source}: not valid TOML: arrays or tables nested too "
                          "deeply") from None
    except ValueError as exc:  # int("1" * 5000): Python's 4300-digit limit
        reason = str(exc).split(";")[0]
        raise ConfigError(f"{source}: not valid TOML: a number is too long ({reason})") \
            from None
