"""The one numba decorator of the package, with an on-disk cache that degrades gracefully.

Every compiled kernel is declared ``@jit(...)`` (numba's ``njit`` with the
given options and ``cache=True``). numba keeps compiled code beside the
source (``__pycache__``) or, where that is read-only, in the user's cache
directory; if neither is writable (a read-only shared or container install
with no writable HOME) ``njit(cache=True)`` raises at import and every
command fails, ``--help`` included. Here the cache falls back, in order:

1. where numba would put it (``NUMBA_CACHE_DIR`` if set, beside the
   source, the user's cache directory);
2. a private directory in the system's temporary directory
   (``softbond-numba-<uid>``, mode 0700, reused by later runs);
3. no cache (each run compiles again, a few seconds).

The first fallback taken warns once (a :class:`~softbond.errors.SoftbondWarning`
saying where the cache went and how to choose: ``NUMBA_CACHE_DIR``).
"""

from __future__ import annotations

import os
import stat
import tempfile
import warnings
from collections.abc import Callable
from typing import Any

import numba
from numba.core import config as _config

from .errors import SoftbondWarning

#: "numba" (its own locators), "temporary" (our directory) or "none"; decided lazily
_mode = "numba"
_warned = False


def _warn(message: str) -> None:
    global _warned
    if not _warned:
        _warned = True
        warnings.warn(message, SoftbondWarning, stacklevel=4)


def temporary_cache_dir() -> str | None:
    """A private, writable cache directory under the temporary directory, or None."""
    uid = os.getuid() if hasattr(os, "getuid") else 0
    path = os.path.join(tempfile.gettempdir(), f"softbond-numba-{uid}")
    try:
        os.makedirs(path, mode=0o700, exist_ok=True)
        st = os.lstat(path)
        if not stat.S_ISDIR(st.st_mode) or (hasattr(os, "getuid") and st.st_uid != uid) \
                or st.st_mode & 0o022:
            return None  # not ours, or writable by others: never load code from it
        tempfile.TemporaryFile(dir=path).close()
    except OSError:
        return None
    return path


def _cannot_cache(exc: RuntimeError) -> bool:
    return "cannot cache" in str(exc)


def _njit_cached(fn: Callable, options: dict[str, Any]) -> Callable | None:
    """``numba.njit(cache=True, **options)(fn)``, or None where numba cannot cache it."""
    try:
        return numba.njit(cache=True, **options)(fn)
    except RuntimeError as exc:
        if not _cannot_cache(exc):
            raise
    return None


def jit(**options: Any) -> Callable[[Callable], Callable]:
    """``numba.njit(**options)`` with an on-disk cache if one can be had.

    Parameters
    ----------
    **options
        numba's ``njit`` options (``nogil``, ``fastmath``, ...); ``cache``
        is decided here.

    Notes
    -----
    Every kernel is compiled on its first call in a process with no cache
    (lazily: never declare signatures, which would compile or load every
    kernel at import). What a first call costs, and the rules that keep it
    low (one option set, ``nogil=True``, for every kernel of a call graph;
    shallow call graphs for large code such as the steady law; small
    helpers merged into their callers; one float64/int64/bool signature
    per kernel) are measured in benchmarks/README.md, "First use".
    """
    def decorate(fn: Callable) -> Callable:
        global _mode
        if _mode == "numba":
            compiled = _njit_cached(fn, options)
            if compiled is not None:
                return compiled
            path = temporary_cache_dir()
            if path is not None:
                _config.CACHE_DIR = path
                os.environ["NUMBA_CACHE_DIR"] = path  # dask workers use it too
                _mode = "temporary"
                _warn(f"numba cannot write its cache beside softbond or in the user cache "
                      f"directory; using {path} (set NUMBA_CACHE_DIR to choose)")
            else:
                _mode = "none"
        if _mode == "temporary":
            compiled = _njit_cached(fn, options)
            if compiled is not None:
                return compiled
            _mode = "none"
        _warn("numba has no writable cache directory (set NUMBA_CACHE_DIR to one); "
              "compiled code is not kept between runs")
        return numba.njit(**options)(fn)

    return decorate
