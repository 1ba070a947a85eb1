"""Entry point of the ``softbond`` console script, with Ctrl-C handled from the start.

This is a top-level module, not part of the :mod:`softbond` package, because
importing anything inside the package first runs ``softbond/__init__.py``,
which imports numpy, scipy and numba (about a second): a Ctrl-C in that time
would end the program with a traceback. Here the handler is installed
first, then the package is imported.

The handler does not raise KeyboardInterrupt while numba (or llvmlite) code
is on the stack. A compiled function that returns arrays calls back into
Python to box them; a KeyboardInterrupt raised in that callback is not
checked for by the compiled code and crashes the process (segmentation
fault) or turns into a SystemError, and numba's compiler is not written to
be interrupted either. The interrupt is then kept, and a profile function
(:func:`sys.setprofile`, main thread only, removed again at once) raises it
at the first call or return outside numba, in softbond's own code, where
``finally`` blocks (temporary output files) and the CLI's exit status 130
take over.
"""

from __future__ import annotations

import signal
import sys

#: packages in whose frames a KeyboardInterrupt must not be raised
_UNSAFE = ("numba", "llvmlite")

#: outermost numba frame of a deferred interrupt, until it returns
_outer = None


def _is_unsafe(frame) -> bool:
    return str(frame.f_globals.get("__name__", "")).partition(".")[0] in _UNSAFE


def _outermost_unsafe(frame):
    """The outermost numba/llvmlite frame on the stack from *frame*, or None."""
    found = None
    while frame is not None:
        if _is_unsafe(frame):
            found = frame
        frame = frame.f_back
    return found


def _profile(frame, event, arg) -> None:
    global _outer
    if _outer is not None:  # still inside numba: wait for its outermost frame to return
        if event == "return" and frame is _outer:
            _outer = None
        return
    outer = _outermost_unsafe(frame)
    if outer is not None:  # called into numba again
        _outer = outer
        return
    sys.setprofile(None)
    raise KeyboardInterrupt


def _on_sigint(signum, frame) -> None:
    global _outer
    outer = _outermost_unsafe(frame)
    if outer is None:
        sys.setprofile(None)
        raise KeyboardInterrupt
    _outer = outer
    sys.setprofile(_profile)


def install() -> None:
    """Turn SIGINT into KeyboardInterrupt, raised only outside numba's frames."""
    signal.signal(signal.SIGINT, _on_sigint)


def uninstall() -> None:
    """Ignore further interrupts (the program is finishing)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    sys.setprofile(None)


def _interrupted() -> int:
    print("softbond: interrupted", file=sys.stderr)
    return 130


def run() -> None:
    """The console script: ``softbond ARGS``."""
    install()
    try:
        try:
            from softbond.cli import main
        except KeyboardInterrupt:
            status = _interrupted()
        else:
            status = main()
    except KeyboardInterrupt:  # between main's own handler and here
        status = _interrupted()
    finally:
        uninstall()
    sys.exit(status)
