"""Entry point of the ``softbond`` console script, with Ctrl-C handled from the start.

SIGTERM (what a batch scheduler sends) and SIGHUP (a closed terminal) are
handled like Ctrl-C: the same KeyboardInterrupt, raised at the same safe
places, so that the same cleanup runs (temporary files removed, a sweep's
finished chunks saved and its manifest marked interrupted); it carries the
signal number as ``signum`` and the program exits with 128 + signum (143,
129) instead of 130.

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
import warnings

#: packages in whose frames a KeyboardInterrupt must not be raised
_UNSAFE = ("numba", "llvmlite")

#: outermost numba frame of a deferred interrupt, until it returns
_outer = None

#: the signal of a deferred interrupt
_pending = signal.SIGINT

#: signals turned into KeyboardInterrupt: Ctrl-C, a batch scheduler's stop, a closed terminal
SIGNALS = tuple(s for s in (signal.SIGINT, getattr(signal, "SIGTERM", None),
                            getattr(signal, "SIGHUP", None)) if s is not None)


def interrupt(signum: int) -> KeyboardInterrupt:
    """The KeyboardInterrupt for signal *signum* (its number in ``signum``)."""
    exc = KeyboardInterrupt()
    exc.signum = int(signum)  # type: ignore[attr-defined]
    return exc


def exit_status(exc: BaseException) -> int:
    """128 + the signal number of an interrupt (130 for Ctrl-C)."""
    return 128 + int(getattr(exc, "signum", signal.SIGINT))


def message(exc: BaseException) -> str:
    """What the command says when an interrupt ends it."""
    signum = int(getattr(exc, "signum", signal.SIGINT))
    if signum == signal.SIGINT:
        return "softbond: interrupted"
    return f"softbond: terminated by {signal.Signals(signum).name}"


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
    raise interrupt(_pending)


#: the last signal received (0: none); an import that fails after one is its doing
_received = 0


def _on_signal(signum, frame) -> None:
    global _outer, _pending, _received
    _received = signum
    outer = _outermost_unsafe(frame)
    if outer is None:
        sys.setprofile(None)
        raise interrupt(signum)
    _outer = outer
    _pending = signum
    sys.setprofile(_profile)


def install() -> None:
    """Turn SIGINT, SIGTERM and SIGHUP into KeyboardInterrupt, raised outside numba."""
    for s in SIGNALS:
        if s != signal.SIGINT and signal.getsignal(s) == signal.SIG_IGN:
            continue  # nohup: an ignored SIGHUP stays ignored
        signal.signal(s, _on_signal)


def uninstall() -> None:
    """Ignore further interrupts (the program is finishing)."""
    for s in SIGNALS:
        signal.signal(s, signal.SIG_IGN)
    sys.setprofile(None)


def _say(text: str) -> None:
    """Write one line to stderr; a closed or broken stderr swallows it (nothing else can
    be said then)."""
    try:
        print(text, file=sys.stderr, flush=True)
    except (OSError, ValueError):
        pass


def _interrupted(exc: BaseException) -> int:
    _say(message(exc))
    return exit_status(exc)


def _interrupt_behind(exc: BaseException) -> KeyboardInterrupt | None:
    """The interrupt an import error stands for: a signal during an extension
    module's import (numpy's C code importing ``datetime``) comes back as an
    ImportError, caused by our KeyboardInterrupt or (when C code replaced it)
    with no trace of it; then ``_received`` says which signal it was. None if
    the chain holds no interrupt."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return exc
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return None


def show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """The command's one warning display: softbond's own as ``softbond: warning: ...``,
    others in Python's format (``FILE:LINE: CATEGORY: ...``), from the package's
    import (numba's cache) to the end; a closed or broken stderr drops them."""
    if any(c.__name__ == "SoftbondWarning" for c in category.__mro__):
        _say(f"softbond: warning: {message}")
        return
    try:
        sys.stderr.write(warnings.formatwarning(message, category, filename, lineno, line))
    except (OSError, ValueError):
        pass


class ClosedStream:
    """Stands for a standard stream that was closed when the program started
    (``softbond ... >&-``: Python then has ``sys.stdout = None``): a write raises
    ``OSError(EBADF)`` naming the stream, which the CLI turns into its error line."""

    def __init__(self, name: str) -> None:
        self.name = name

    def write(self, text: str) -> int:
        import errno

        raise OSError(errno.EBADF, f"{self.name} is closed: nowhere to write the result")

    def flush(self) -> None:
        pass

    def isatty(self) -> bool:
        return False

    def fileno(self) -> int:
        import io

        raise io.UnsupportedOperation("closed stream")


def _open_streams() -> None:
    """A closed stdout becomes a :class:`ClosedStream` (an error when written to), a
    closed stderr the null device (the command still runs and exits with its status)."""
    if sys.stdout is None:
        sys.stdout = ClosedStream("standard output")
    if sys.stderr is None:
        import os

        sys.stderr = open(os.devnull, "w")  # for the rest of the process


def _close_streams(status: int) -> int:
    """Flush stdout and stderr before the exit; the exit status.

    A stream that broke (its reader gone) is pointed at the null device, so
    that Python's own flush at exit says nothing; if it was stdout, the
    result did not arrive: a command that had succeeded then says so and
    exits 2.
    """
    import os

    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError, AttributeError):
            if stream is sys.stdout and status == 0:
                status = 2
                _say("softbond: error: broken pipe: the reader of the output has gone")
            try:
                fd = stream.fileno()
                null = os.open(os.devnull, os.O_WRONLY)
                os.dup2(null, fd)
                os.close(null)
            except (OSError, ValueError, AttributeError):
                pass
    return status


def run() -> None:
    """The console script: ``softbond ARGS``.

    The one front end of the program: it installs the signal handlers, the
    warning display (:func:`show_warning`) and the standard streams, runs
    :func:`softbond.cli.main` (which turns softbond's errors into
    ``softbond: error: ...`` and exit status 2) and says how an interrupt
    ended the program (``softbond: interrupted``, 130; 143 and 129 for
    SIGTERM and SIGHUP).
    """
    install()
    _open_streams()
    warnings.showwarning = show_warning
    try:
        try:
            from softbond.cli import main
        except KeyboardInterrupt as exc:
            status = _interrupted(exc)
        except ImportError as exc:
            cause = _interrupt_behind(exc)
            if cause is None and not _received:
                raise
            status = _interrupted(cause or interrupt(_received))
        else:
            status = main()
    except KeyboardInterrupt as exc:  # from the command, or after it
        status = _interrupted(exc)
    finally:
        uninstall()
    sys.exit(_close_streams(status))
