"""Progress bars on stderr for long computations (tqdm, imported lazily).

The library shows a bar only when asked (``progress=True``); the command
line shows one unless ``--quiet``. The estimate of the remaining time is the
average rate since the start (``smoothing=0``), not tqdm's default moving
average of the last updates, so the first estimate is not thrown off by a
slow start (numba compiling, a cluster starting) or one fast step; the bar
appears only after half a second, so quick runs print nothing.
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Callable, Iterator
from typing import Any

__all__ = ["counted_lines", "progress_bar", "progress_callback"]

#: lines of a text file between two updates of its reading bar
_LINES = 50_000


def progress_bar(total: float, *, unit: str, desc: str | None = None, enabled: bool = True,
                 leave: bool = False, **kwargs: Any):
    """A tqdm bar on stderr (disabled when *enabled* is false).

    Parameters
    ----------
    total : float
        Amount of work (in *unit*).
    unit : str
        What is counted (``"tau_w"``, ``"pt"``, ``"fit"``).
    desc : str, optional
        Label in front of the bar.
    enabled : bool
        False: a disabled bar that prints nothing.
    leave : bool
        Keep the finished bar on the screen.
    """
    from tqdm import tqdm

    opts: dict[str, Any] = dict(total=total, unit=unit, desc=desc, file=sys.stderr,
                                disable=not enabled, leave=leave, dynamic_ncols=True,
                                mininterval=0.5, delay=0.5, smoothing=0.0)
    opts.update(kwargs)
    return tqdm(**opts)


@contextlib.contextmanager
def progress_callback(total: float | None, *, unit: str, desc: str | None = None,
                      enabled: bool = True,
                      chain: Callable[[float, float], None] | None = None
                      ) -> Iterator[Callable[[float, float], None]]:
    """A ``callback(done, total)`` that moves a bar, for solvers that report
    progress that way (:func:`softbond.simulate`); *chain* is called too.

    The clock of the estimate starts at the first report (what came before,
    such as compiling, says nothing about the rate), and the remaining time
    is shown once 1 % of the work is done.
    """
    head = "{l_bar}{bar}| {n:.4g}/{total:.4g} " + unit
    early, later = head + " [{elapsed}]", head + " [{elapsed}<{remaining}]"
    with progress_bar(total, unit=unit, desc=desc, enabled=enabled, bar_format=early) as bar:
        started = False

        def update(done: float, tot: float) -> None:
            nonlocal started
            if bar.disable:
                if chain is not None:
                    chain(done, tot)
                return
            if bar.total != tot:
                bar.total = tot
            if not started:
                started = True
                bar.start_t = bar.last_print_t = bar._time()
                bar.initial = bar.n = done
            elif bar.bar_format is early and tot and done - bar.initial >= 0.01 * tot:
                bar.bar_format = later
            bar.update(done - bar.n)
            if chain is not None:
                chain(done, tot)

        update.bar = bar  # type: ignore[attr-defined]
        yield update


def counted_lines(text: str, desc: str, enabled: bool) -> Iterator[tuple[int, str]]:
    """``enumerate(text.splitlines(), start=1)``, with a bar on stderr counting the
    lines when *enabled* and the text is long (over 50 000 lines; shown after half a
    second, as every bar)."""
    lines = text.splitlines()
    with progress_bar(len(lines), unit="line", desc=desc,
                      enabled=enabled and len(lines) > _LINES) as bar:
        for i, line in enumerate(lines, start=1):
            if not i % _LINES:
                bar.update(_LINES)
            yield i, line
